"""Tiny tasks and a scripted agent shared by the benchmark tests."""

from __future__ import annotations

from collections.abc import Sequence

from robosr.agents.base import Observation
from robosr.schema.graph import SceneGraph
from robosr.schema.wire import from_wire
from robosr.tasks.task import Task
from robosr.world.goals import Goal, Located, Selector

NODES = ("table", "red_box", "blue_box", "red_cube1", "red_cube2", "blue_cube1")
EDGES = ("red_box(on)table", "blue_box(on)table", "red_cube1(on)table", "red_cube2(on)table",
         "blue_cube1(on)table")


def tiny_task(task_id: str = "tiny-1", *, suite: str = "SOD", level: str = "simple", number: int | None = 1,
              nodes: Sequence[str] = NODES, edges: Sequence[str] = EDGES, goal: Goal | None = None,
              instruction: str = "move all red cubes into red_box") -> Task:
    """Two red cubes into red_box (no official judge: official = strict)."""
    g = goal or Goal((Located(Selector(family="red_cube"), "in", "red_box"),))
    return Task(task_id, instruction, from_wire(list(nodes), list(edges)), g, suite=suite, level=level,
                number=number, source="test")


class Scripted:
    """Replies from a fixed list (the last reply repeats); records what it observed."""

    name = "scripted"

    def __init__(self, replies: Sequence[str], *, privileged: bool = False) -> None:
        self.replies = list(replies)
        self.privileged = privileged
        self.seen: list[Observation] = []
        self.reset_args: list[tuple[str, SceneGraph, object]] = []

    def reset(self, instruction: str, graph: SceneGraph, task: Task | None = None) -> None:
        self.seen = []
        self.reset_args.append((instruction, graph, task))

    def act(self, obs: Observation) -> str:
        self.seen.append(obs)
        return self.replies[min(len(self.seen) - 1, len(self.replies) - 1)]
