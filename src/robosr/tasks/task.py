"""A task: initial scene, instruction, the evaluator's goal and (for GSR tasks) the official judge.

The goal and the judge are the *evaluator's*; agents only ever see the
instruction and observed scene graphs.  Tasks travel as versioned JSON lines.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from robosr.errors import SchemaError, VersionError
from robosr.fsio import atomic_write_text
from robosr.schema.graph import SceneGraph
from robosr.schema.jsonio import _check_keys, from_json_dict, to_json_dict
from robosr.tasks.gsr.judge import JudgeSpec
from robosr.world.goal_io import goal_from_json, goal_to_json
from robosr.world.goals import Goal

TASK_FORMAT = "robosr.task"
TASK_VERSION = 1
SUITES = ("SOD", "SAS", "GCG")
LEVELS = ("simple", "general", "complex")
LEVEL_TITLES = {"simple": "Easy", "general": "Medium", "complex": "Difficult"}


@dataclass(frozen=True, slots=True)
class Task:
    id: str
    instruction: str
    graph: SceneGraph
    goal: Goal
    suite: str = ""
    level: str = ""
    number: int | None = None
    source: str = "gsr"
    judge: JudgeSpec | None = None
    family: str = ""
    phrasings: tuple[str, ...] = ()
    meta: dict[str, Any] = field(default_factory=dict, hash=False, compare=False)

    @property
    def cell(self) -> str:
        return f"{self.suite}/{self.level}"


def task_to_json(task: Task) -> dict[str, Any]:
    out: dict[str, Any] = {
        "format": TASK_FORMAT,
        "version": TASK_VERSION,
        "id": task.id,
        "instruction": task.instruction,
        "graph": to_json_dict(task.graph),
        "goal": goal_to_json(task.goal),
        "suite": task.suite,
        "level": task.level,
        "number": task.number,
        "source": task.source,
        "judge": task.judge.to_json() if task.judge is not None else None,
        "family": task.family,
        "phrasings": list(task.phrasings),
        "meta": task.meta,
    }
    return out


_KEYS = {"format", "version", "id", "instruction", "graph", "goal", "suite", "level", "number", "source", "judge",
         "family", "phrasings", "meta"}


def task_from_json(doc: Any, path: str = "$") -> Task:
    d = _check_keys(doc, path, {"format", "version", "id", "instruction", "graph", "goal"}, _KEYS)
    if d["format"] != TASK_FORMAT:
        raise SchemaError(f"expected format {TASK_FORMAT!r}, got {d['format']!r}", path=f"{path}.format")
    if type(d["version"]) is not int or d["version"] != TASK_VERSION:  # True == 1 and 1.0 == 1 are not versions
        raise VersionError(f"unsupported task version {d['version']!r}", path=f"{path}.version")
    for key in ("id", "instruction"):
        if not isinstance(d[key], str):
            raise SchemaError(f"expected a string, got {d[key]!r}", path=f"{path}.{key}")
    number = d.get("number")
    if number is not None and (not isinstance(number, int) or isinstance(number, bool)):
        raise SchemaError(f"expected an integer or null, got {number!r}", path=f"{path}.number")
    meta = d.get("meta", {})
    if not isinstance(meta, dict):
        raise SchemaError("expected an object", path=f"{path}.meta")
    judge = d.get("judge")
    phrasings = d.get("phrasings", [])
    if not isinstance(phrasings, list) or not all(isinstance(p, str) for p in phrasings):
        raise SchemaError("expected a list of strings", path=f"{path}.phrasings")
    return Task(
        id=d["id"],
        instruction=d["instruction"],
        graph=from_json_dict(d["graph"]),
        goal=goal_from_json(d["goal"], f"{path}.goal"),
        suite=str(d.get("suite", "")),
        level=str(d.get("level", "")),
        number=number,
        source=str(d.get("source", "gsr")),
        judge=JudgeSpec.from_json(judge, f"{path}.judge") if judge is not None else None,
        family=str(d.get("family", "")),
        phrasings=tuple(phrasings),
        meta=meta,
    )


def save_tasks(tasks: Iterable[Task], path: str | Path) -> int:
    lines = [json.dumps(task_to_json(t), ensure_ascii=False) for t in tasks]
    atomic_write_text(path, "\n".join(lines) + ("\n" if lines else ""))
    return len(lines)


def iter_tasks(path: str | Path) -> Iterator[Task]:
    """Tasks of a JSONL file; every scene graph is validated (an invalid one is an error naming its line)."""
    from robosr.schema.validate import validate
    from robosr.textio import os_problem, parse_json

    p = Path(path)
    try:
        fh = p.open("rb")
    except FileNotFoundError:
        raise SchemaError(f"task file not found: {p}") from None
    except OSError as exc:
        raise SchemaError(os_problem(exc, p)) from None
    with fh:
        for i, line in enumerate(fh, 1):
            if not line.strip():
                continue
            task = task_from_json(parse_json(line, f"{p}:{i}", SchemaError), f"{p.name}:{i}")
            report = validate(task.graph)
            if not report.ok:
                raise SchemaError(f"{p}:{i}: task {task.id!r} has an invalid scene graph: "
                                  + "; ".join(str(q) for q in report.problems[:5]))
            yield task


def load_tasks(path: str | Path) -> list[Task]:
    return list(iter_tasks(path))
