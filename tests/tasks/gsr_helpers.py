"""Build GSR tasks from inline wire scenes, the way ``load_gsr_tasks`` builds them from YAML."""

from __future__ import annotations

from collections.abc import Sequence

from robosr.schema.graph import SceneGraph
from robosr.schema.wire import from_wire, to_wire
from robosr.tasks.gsr.configs import config_to_task, parse_config
from robosr.tasks.task import Task

CAB = "short_cabinet"
LOW, MID, HIGH = f"{CAB}/drawer_low", f"{CAB}/drawer_middle", f"{CAB}/drawer_high"
DRAWERS = (LOW, MID, HIGH)


def gsr_task(nodes: Sequence[str], edges: Sequence[str], query: str, number: int = 1) -> Task:
    cfg = parse_config({"number": number, "task_query": query,
                        "scene_graph": {"nodes": list(nodes), "edges": list(edges)}})
    return config_to_task(cfg)


def cabinet(low: str = "closed", mid: str = "closed", high: str = "closed") -> list[str]:
    return [CAB, f"{LOW}({low})", f"{MID}({mid})", f"{HIGH}({high})"]


def final(task: Task, moves: dict[str, str]) -> SceneGraph:
    """The task's scene with some location edges replaced: ``{"milk": "in short_cabinet/drawer_low"}``."""
    nodes, edges = to_wire(task.graph)
    out = []
    for e in edges:
        subject = e.split("(", 1)[0]
        if subject in moves:
            rel, target = moves[subject].split(" ", 1)
            out.append(f"{subject}({rel}){target}")
        else:
            out.append(e)
    return from_wire(nodes, out)
