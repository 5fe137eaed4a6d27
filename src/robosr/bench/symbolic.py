"""The symbolic environment: robosr's world model as the :class:`~robosr.bench.env.Environment`.

It owns one episode's true :class:`~robosr.world.model.State`; a command is read
by the profile's text reader (``gsr``: the benchmark's validator, quirks
included; ``robosr``: robosr's lenient parser), checked and applied by the
profile's rules, and answered with the one outcome taxonomy:

* refused by a precondition → ``refused`` (nothing changes);
* accepted, nothing moved, no completion signal (the simulator's silent
  refusals) → ``no_effect``;
* accepted, the state changed but the simulator never signals completion
  (something left ``(out)table``) → ``timeout``;
* otherwise ``executed``.

Compiling a task (world, renderer, ground goal) is memoised per process by
task identity and profile, so a step costs a rule check and a few look-ups.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from robosr.bench.env import Outcome as StepKind
from robosr.bench.env import StepOutcome
from robosr.bench.render import StateRenderer
from robosr.errors import CommandParseError, ConfigError
from robosr.schema.graph import SceneGraph
from robosr.schema.wire import to_wire
from robosr.world import gsr
from robosr.world.commands import parse_command
from robosr.world.goals import GroundGoal, ground
from robosr.world.model import Action, Note, Outcome, State, World
from robosr.world.profiles import Profile, profile_of

if TYPE_CHECKING:
    from robosr.tasks.task import Task

_MEMO_LIMIT = 4096
_MEMO: dict[tuple[str, Profile], tuple[SceneGraph, object, Compiled]] = {}


@dataclass(frozen=True, slots=True)
class Compiled:
    world: World
    renderer: StateRenderer
    nodes0: tuple[str, ...]
    edges0: tuple[str, ...]
    goal: GroundGoal


def compiled(task: Task, profile: Profile) -> Compiled:
    key = (task.id, profile)
    hit = _MEMO.get(key)
    if hit is not None and hit[0] is task.graph and hit[1] is task.goal:
        return hit[2]
    world = World(task.graph, profile)
    nodes, edges = to_wire(task.graph)
    c = Compiled(world, StateRenderer(world), tuple(nodes), tuple(edges), ground(task.goal, world))
    if len(_MEMO) >= _MEMO_LIMIT:
        _MEMO.clear()
    _MEMO[key] = (task.graph, task.goal, c)
    return c


def clear_cache() -> None:
    _MEMO.clear()


_NOTE_STATUS = {Note.NO_EFFECT: StepKind.NO_EFFECT, Note.NO_COMPLETION: StepKind.TIMEOUT}


class SymbolicEnvironment:
    """The world model as an environment (``profile`` ``gsr`` or ``robosr``)."""

    def __init__(self, profile: Profile | str = Profile.GSR) -> None:
        self.profile = profile_of(profile)
        self._comp: Compiled | None = None
        self.state: State | None = None
        self._view: tuple[State | None, SceneGraph, tuple[str, ...], tuple[str, ...]] | None = None
        self.last_action: Action | None = None  # the resolved action of the last accepted command

    @property
    def comp(self) -> Compiled:
        if self._comp is None:
            raise ConfigError("environment used before reset()")
        return self._comp

    @property
    def world(self) -> World:
        return self.comp.world

    def reset(self, task: Task) -> SceneGraph:
        self._comp = c = compiled(task, self.profile)
        self.state = c.world.initial
        self._view = (self.state, task.graph, c.nodes0, c.edges0)
        self.last_action = None
        return task.graph

    def set_state(self, state: State) -> None:
        """Put the world in ``state`` (perturbations: the environment displacing things itself)."""
        self.state = state

    def view(self) -> tuple[SceneGraph, tuple[str, ...], tuple[str, ...]]:
        """The current graph and its wire form (rendered once per state)."""
        v = self._view
        if v is None or v[0] is not self.state:
            assert self.state is not None
            g, nodes, edges = self.comp.renderer.render(self.state)
            v = self._view = (self.state, g, nodes, edges)
        return v[1], v[2], v[3]

    def observe(self) -> SceneGraph:
        return self.view()[0]

    def read(self, command: str) -> Action | Outcome | None:
        """The profile's reading of ``command``: an action, a refusing outcome (unknown names), or
        ``None`` when the text is not a command at all."""
        try:
            cmd = gsr.parse_validator_command(command) if self.profile is Profile.GSR else parse_command(command)
        except CommandParseError:
            return None
        return self.world.resolve(cmd, state=self.state)

    def step(self, command: str) -> StepOutcome:
        act = self.read(command)
        if act is None:
            return StepOutcome(StepKind.UNPARSEABLE, command, self.observe(), None,
                               f"cannot read {command!r} as a command")
        return self.step_action(act, command)

    def step_action(self, act: Action | Outcome, command: str) -> StepOutcome:
        assert self.state is not None
        out = act if isinstance(act, Outcome) else self.world.apply(self.state, act)
        if not out.ok:
            return StepOutcome(StepKind.REFUSED, command, self.observe(), out.reason, out.message)
        assert isinstance(act, Action)
        self.last_action = act
        self.state = out.state
        status = _NOTE_STATUS.get(out.note, StepKind.EXECUTED) if out.note is not None else StepKind.EXECUTED
        return StepOutcome(status, command, self.observe(), None, out.message)

    def close(self) -> None:
        self._comp = None


__all__ = ["Compiled", "SymbolicEnvironment", "clear_cache", "compiled"]
