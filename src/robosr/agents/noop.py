"""``noop``: replies END at once — the do-nothing floor of every table.

Its Task Progress is what the initial scene already scores (a task whose goal
partly holds at the start earns that part), so any agent must beat it to be
doing something.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

from robosr.agents.base import AGENTS, AgentConfig, Observation
from robosr.prompts import END, robosr_action_answer
from robosr.schema.graph import SceneGraph

if TYPE_CHECKING:
    from robosr.tasks.task import Task


@AGENTS.register("noop")
@dataclass(frozen=True, slots=True)
class NoopConfig(AgentConfig):
    name: ClassVar[str] = "noop"
    privileged: ClassVar[bool] = False

    def build(self) -> NoopAgent:
        return NoopAgent()


class NoopAgent:
    name = "noop"
    privileged = False

    def reset(self, instruction: str, graph: SceneGraph, task: Task | None = None) -> None:
        """Nothing to prepare."""

    def act(self, obs: Observation) -> str:
        return robosr_action_answer(END)
