"""The runner's observation model over ROS, for a perceiving simulator (``robosr ros sim --perceive``).

In-process, ``--observe perception`` (:class:`robosr.sim.observer.Perception`) perceives the true
state once per agent turn and grounds the agent's names back to true objects.  Over ROS the
simulator does both (:mod:`robosr.ros.sim_view`); :class:`RosObservation` is the same seam
(``start`` -> a session with ``first``, ``frame``, ``ground``, ``executed``) read from the topics,
so the runner's loops and records are the in-process ones: the agent is shown the ``/scene_graph``
graph published with the state's ``/robosr/ground_truth`` message, a turn after a command that was
not executed asks the simulator for its frame (``/robosr/frame_request``), and names are grounded by
the grounding the simulator published for the turn.  Displacements the world made are kept per turn
for the step records.
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING

from robosr.bench.records import Perturbation, PerturbKind
from robosr.errors import ProtocolError

if TYPE_CHECKING:
    from robosr.ros.env import RosEnvironment
    from robosr.schema.graph import SceneGraph
    from robosr.tasks.task import Task

_NAME = re.compile(r"[\w/-]+")  # the name tokens PerceivedEnvironment.ground replaces


class RosObservation:
    """What the agent sees from a perceiving simulator behind ``env`` (in ground-truth mode)."""

    label = "ros-ground-truth"

    def __init__(self, env: RosEnvironment) -> None:
        self.env = env
        self.session: RosObservedSession | None = None

    def start(self, task: Task, profile: str, seed: int) -> RosObservedSession:
        self.session = RosObservedSession(self.env)
        return self.session


class RosObservedSession:
    """One episode's view (the env has been reset: its shown state is the simulator's turn 0)."""

    def __init__(self, env: RosEnvironment) -> None:
        self.env = env
        self.turn = 0
        self._executed = False
        self.perturbations: dict[int, Perturbation] = {}  # turn -> the displacement made as it began
        self.first = env.perceived(env.shown_truth())
        self._shown: SceneGraph = self.first

    def frame(self, truth: SceneGraph, fresh: bool) -> SceneGraph:
        """The graph shown at the next turn (``fresh``) or again (the first turn reuses the reset's frame)."""
        if not fresh:
            return self._shown
        self.turn += 1
        t = self.env.take_turn(self.turn, request=not self._executed)
        self._executed = False
        if t.perturbation is not None:
            kind, command = t.perturbation
            try:
                self.perturbations[self.turn] = Perturbation(PerturbKind(kind), command)
            except ValueError:
                raise ProtocolError(f"perturbation kind {kind!r} is not one of {[k.value for k in PerturbKind]}") from None
        self._shown = self.env.perceived(t)
        return self._shown

    def ground(self, text: str) -> str:
        """The agent's command in true names, by the simulator's grounding of this turn."""
        to_true = dict(self.env.shown_truth().grounding)
        grounded = _NAME.sub(lambda m: to_true.get(m.group(0), m.group(0)), text)
        self.env.spoken(grounded, text)
        return grounded

    def executed(self, text: str) -> None:
        self._executed = True  # the simulator started the next turn itself


__all__ = ["RosObservation", "RosObservedSession"]
