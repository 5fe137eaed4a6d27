"""The simulator side's environment: robosr's symbolic world model behind the Environment seam.

The simulator node (:mod:`robosr.ros.sim`) only talks to an
:class:`~robosr.bench.env.Environment`; this one applies
:class:`~robosr.world.model.World` rules.  Whether the node raises
``/agent_trigger`` is decided by the step's :class:`~robosr.bench.env.Outcome`
alone (only ``executed`` triggers), so a ``gsr``-profile environment whose
accepted-but-unconfirmed commands come back as ``no_effect``/``timeout`` plugs
in unchanged and the agent's wait times out exactly as on GSR-bench.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from robosr.bench.env import Outcome, StepOutcome
from robosr.bench.render import StateRenderer
from robosr.errors import CommandParseError, ConfigError
from robosr.schema.graph import SceneGraph
from robosr.world.commands import parse_command
from robosr.world.model import Outcome as WorldOutcome
from robosr.world.model import State, World

if TYPE_CHECKING:
    from robosr.tasks.task import Task


class WorldEnvironment:
    """Applies the world model to one task at a time (``profile`` ``robosr``)."""

    profile = "robosr"

    def __init__(self) -> None:
        self._task: Task | None = None
        self._world: World | None = None
        self._renderer: StateRenderer | None = None
        self._state: State | None = None
        self._graph: SceneGraph | None = None

    def reset(self, task: Task) -> SceneGraph:
        self._task = task
        self._world = World(task.graph)
        self._renderer = StateRenderer(self._world)
        self._state = self._world.initial
        self._graph = task.graph
        return task.graph

    def _ready(self) -> tuple[World, StateRenderer, State, SceneGraph]:
        if self._world is None or self._renderer is None or self._state is None or self._graph is None:
            raise ConfigError("the environment has no task: call reset(task) first")
        return self._world, self._renderer, self._state, self._graph

    def observe(self) -> SceneGraph:
        return self._ready()[3]

    def step(self, command: str) -> StepOutcome:
        world, renderer, state, graph = self._ready()
        try:
            cmd = parse_command(command)
        except CommandParseError as exc:
            return StepOutcome(Outcome.UNPARSEABLE, None, graph, message=str(exc))
        act = world.resolve(cmd)
        out = act if isinstance(act, WorldOutcome) else world.apply(state, act)
        if not out.ok:
            return StepOutcome(Outcome.REFUSED, command, graph, out.reason, out.message)
        self._state = out.state
        self._graph = renderer.render(out.state)[0]
        return StepOutcome(Outcome.EXECUTED, command, self._graph, None, out.message)

    def close(self) -> None:
        self._task = self._world = self._renderer = self._state = self._graph = None


__all__ = ["WorldEnvironment"]
