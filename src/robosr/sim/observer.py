"""``--observe perception``: the benchmark runner's observation model through render -> perceive -> belief.

The world evolves on the true (symbolic) state and episodes are scored on it; what the agent sees each
turn is :class:`~robosr.sim.env.PerceivedEnvironment`'s belief graph of the true scene at a noise level,
and the names the agent uses are grounded back to true objects by place.  :class:`Perception` is the
picklable model (it travels to worker processes); :meth:`Perception.start` opens one episode's session
(tracker and belief are per episode).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from robosr.schema.graph import SceneGraph
from robosr.sim.env import PerceivedEnvironment
from robosr.sim.noise import noise_level

if TYPE_CHECKING:
    from robosr.bench.env import StepOutcome
    from robosr.tasks.task import Task


class _Given:
    """The inner environment's stand-in: the runner owns the true state and only hands graphs over."""

    def __init__(self, profile: str) -> None:
        self.profile = profile

    def reset(self, task: Task) -> SceneGraph:
        return task.graph

    def observe(self) -> SceneGraph:  # pragma: no cover - the runner passes the truth to see()
        raise NotImplementedError

    def step(self, command: str) -> StepOutcome:  # pragma: no cover - the runner steps the truth itself
        raise NotImplementedError

    def close(self) -> None:
        pass


@dataclass(frozen=True, slots=True)
class Perception:
    """Observation through perception at ``noise`` (``clean`` | ``moderate`` | ``heavy``)."""

    noise: str = "moderate"
    initial: str = "given"  # "given": the agent starts from the task's graph (GSR hands it over)

    def __post_init__(self) -> None:
        noise_level(self.noise)

    @property
    def label(self) -> str:
        return f"perception-{self.noise}"

    def start(self, task: Task, profile: str, seed: int) -> PerceptionSession:
        return PerceptionSession(self, task, profile, seed)


class PerceptionSession:
    """One episode's perception: ``first`` is the initial observation."""

    def __init__(self, spec: Perception, task: Task, profile: str, seed: int) -> None:
        self.env = PerceivedEnvironment(_Given(profile), noise=spec.noise, seed=seed, initial=spec.initial)
        self.first = self.env.reset(task)
        self._shown: SceneGraph | None = self.first
        self._executed: str | None = None

    def frame(self, truth: SceneGraph, fresh: bool) -> SceneGraph:
        """The observation of ``truth`` this turn (the first turn reuses the reset's frame)."""
        if not fresh and self._shown is not None:
            return self._shown
        self._shown = self.env.see(truth, self._executed)
        self._executed = None
        return self._shown

    def ground(self, text: str) -> str:
        """The agent's command with perceived names replaced by the objects at those places."""
        return self.env.ground(text)

    def executed(self, text: str) -> None:
        self._executed = text

    def grounding(self) -> dict[str, str]:
        """Perceived name -> true object, as :meth:`ground` applies it now."""
        return dict(self.env._to_true)


__all__ = ["Perception", "PerceptionSession"]
