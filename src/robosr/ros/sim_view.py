"""What a perceiving simulator node shows: ``robosr ros sim --perceive [--noise L] [--perturb-p P]``.

The world runs on the true state (commands execute on it, the evaluator scores it); ``/scene_graph``
carries the *belief graph* of the perception front end (:class:`robosr.sim.observer.Perception`:
the true scene laid out, rendered, corrupted at the noise level, perceived and merged into a
belief) in the benchmark's JSON form.  Perception runs once per agent turn, exactly as in the
in-process runner's ``--observe perception`` path, so a run over ROS gives its records:

* turn 0 is the frame of the task's initial scene;
* an executed command starts the next turn at once: the world may displace something
  (``perturb_p``: :func:`robosr.bench.perturb.perturb`, seeded by ``(seed, task_id, turn)``), then
  the settled scene is perceived with the command as the belief's prediction, then the trigger;
* a turn whose command never reached the world as an executed one (refused before sending, repeated,
  unreadable, not confirmed) starts on ``/robosr/frame_request`` ``{"turn": N}`` from the evaluator;
  an agent that never asks keeps seeing the last frame, as from a camera whose scene did not change.

Commands arrive in perceived names and are grounded by place (the perceived object at each name's
position), as a robot does.  ``/robosr/ground_truth`` carries, with the same timestamp as each
``/scene_graph`` message, the true graph, the turn, the grounding and the turn's displacement: the
evaluator's channel for checking commands and scoring on the truth (the agent never reads it).
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

from robosr.bench.env import Outcome, StepOutcome
from robosr.errors import ConfigError
from robosr.ros import protocol as P
from robosr.schema.wire import to_wire

if TYPE_CHECKING:
    from robosr.bench.env import Environment
    from robosr.tasks.task import Task


class SimView:
    """One simulator's observation model: ``perception`` (a :class:`~robosr.sim.observer.Perception`, or
    ``None``: the true graph) and ``perturb_p`` (displacements per executed command, seeded by ``seed``)."""

    def __init__(self, env: Environment, *, perception: Any = None, perturb_p: float = 0.0, seed: int = 0) -> None:
        if not 0.0 <= perturb_p <= 1.0:
            raise ConfigError(f"perturb probability must be in [0, 1], got {perturb_p}")
        if perturb_p > 0 and not (hasattr(type(env), "world") and callable(getattr(type(env), "set_state", None))):
            raise ConfigError(f"--perturb-p needs a world-model environment (world, set_state); "
                              f"{type(env).__name__} has none")
        self.env = env
        self.perception = perception
        self.perturb_p = perturb_p
        self.seed = seed
        self._task: Task | None = None
        self._session: Any = None
        self.turn = 0
        self._shown: tuple[tuple[str, ...], tuple[str, ...]] | None = None  # perceived wire graph of this turn
        self._perturbation: tuple[str, str] | None = None
        self.perturbations = 0
        self._last: list[tuple[str, str]] = []  # the last tick's payloads (republished while perceiving)

    @property
    def active(self) -> bool:
        """Whether the simulator publishes more than the true graph (perception or displacements)."""
        return self.perception is not None or self.perturb_p > 0

    def start(self, task: Task) -> None:
        """A new episode on ``task`` (after ``env.reset(task)``): turn 0, perceived from the initial scene."""
        self._task = task
        self._last = []
        self.turn = 0
        self._perturbation = None
        if self.perception is not None:
            profile = self.env.profile
            self._session = self.perception.start(task, getattr(profile, "value", profile), self.seed)
            self._shown = self._wire(self._session.first)
        else:
            self._shown = None

    @staticmethod
    def _wire(graph: Any) -> tuple[tuple[str, ...], tuple[str, ...]]:
        n, e = to_wire(graph)
        return tuple(n), tuple(e)

    def ground(self, command: str) -> str:
        """The command in true names (the perceived object at each name's place)."""
        return command if self._session is None else self._session.ground(command)

    def step(self, command: str) -> StepOutcome:
        """Execute the agent's ``command`` (perceived names) on the true world; an executed one starts the
        next turn (displacement, then a new frame) before the caller shows it."""
        grounded = self.ground(command)
        out = self.env.step(grounded)
        if out.status is Outcome.EXECUTED:
            self._next_turn(command)
        return out

    def request(self, turn: int) -> bool:
        """A frame request for ``turn``: starts it if it is the next one (duplicates and stale ones are
        ignored, a jump ahead is a protocol error).  Returns whether a new turn started."""
        if turn <= self.turn:
            return False
        if turn != self.turn + 1:
            raise ConfigError(f"{P.FRAME_REQUEST}: turn {turn} requested, but the simulator is at turn {self.turn}")
        self._next_turn(None)
        return True

    def _next_turn(self, executed: str | None) -> None:
        assert self._task is not None, "SimView used before start(task)"
        self.turn += 1
        self._perturbation = None
        if executed is not None and self.perturb_p > 0:
            from robosr.bench.perturb import perturb

            env: Any = self.env
            hit = perturb(env.world, env.state, seed=self.seed, task_id=self._task.id, turn=self.turn,
                          probability=self.perturb_p)
            if hit is not None:
                state, pert = hit
                env.set_state(state)
                self._perturbation = (pert.kind.value, pert.command)
                self.perturbations += 1
        if self._session is not None:
            if executed is not None:
                self._session.executed(executed)
            self._shown = self._wire(self._session.frame(self.env.observe(), fresh=True))

    def payloads(self, timestamp: int, *, stale: bool = False) -> list[tuple[str, str]]:
        """``(topic, data)`` of one tick: the graph shown (and, when active, the truth behind it).  ``stale``:
        the last tick's messages again with a new timestamp (while a turn is being perceived on another
        thread: the simulator keeps publishing, the evaluator sees the turn has not started yet)."""
        if stale:
            out = []
            for topic, data in self._last:
                doc = json.loads(data)
                doc["timestamp"] = timestamp
                out.append((topic, json.dumps(doc, ensure_ascii=False, separators=(",", ":"))))
            return out
        self._last = self._payloads(timestamp)
        return self._last

    def _payloads(self, timestamp: int) -> list[tuple[str, str]]:
        nodes, edges = self._wire(self.env.observe())
        if not self.active:
            return [(P.SCENE_GRAPH, P.graph_payload(nodes, edges, timestamp))]
        grounding: tuple[tuple[str, str], ...] = ()
        if self._session is not None:
            grounding = tuple(sorted(self._session.grounding().items()))
        truth = P.TruthGraph(P.WireGraph(timestamp, nodes, edges), self.turn, grounding, self._perturbation)
        shown = self._shown if self._shown is not None else (nodes, edges)
        return [(P.GROUND_TRUTH, P.truth_payload(truth)), (P.SCENE_GRAPH, P.graph_payload(*shown, timestamp))]


__all__ = ["SimView"]
