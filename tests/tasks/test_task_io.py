"""Tasks travel as strict, versioned JSON lines."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from robosr.errors import SchemaError, UnknownKeyError, VersionError
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.tasks.task import Task, iter_tasks, load_tasks, save_tasks, task_from_json, task_to_json
from tests.corpus import CORPUS

SAMPLE = load_gsr_tasks(sample_configs_path())


def corpus_task(name: str) -> Task:
    t = CORPUS[name]
    return Task(id=f"corpus-{name}", instruction=t.instruction or t.description, graph=t.graph(), goal=t.goal,
                source="corpus", family=name, phrasings=("one way", "another way"), meta={"rules": [1, 2]})


def test_jsonl_round_trip(tmp_path: Path) -> None:
    tasks = SAMPLE + [corpus_task(n) for n in sorted(CORPUS)]
    path = tmp_path / "tasks.jsonl"
    assert save_tasks(tasks, path) == len(tasks)
    back = load_tasks(path)
    assert back == tasks
    assert [t.meta for t in back] == [json.loads(json.dumps(t.meta)) for t in tasks]
    assert all(b.judge == t.judge for b, t in zip(back, tasks))
    assert len(path.read_text(encoding="utf-8").splitlines()) == len(tasks)


def test_empty_file_and_blank_lines(tmp_path: Path) -> None:
    path = tmp_path / "none.jsonl"
    assert save_tasks([], path) == 0 and load_tasks(path) == []
    line = json.dumps(task_to_json(SAMPLE[0]))
    (tmp_path / "blank.jsonl").write_text(f"\n{line}\n\n{line}\n", encoding="utf-8")
    assert len(list(iter_tasks(tmp_path / "blank.jsonl"))) == 2


@pytest.mark.parametrize(
    ("mutate", "error", "fragment"),
    [
        (lambda d: d.update(extra=1), UnknownKeyError, "unknown key(s) ['extra']"),
        (lambda d: d.pop("goal"), SchemaError, "missing required key(s) ['goal']"),
        (lambda d: d.update(version=2), VersionError, "unsupported task version 2"),
        (lambda d: d.update(version=True), VersionError, "unsupported task version True"),
        (lambda d: d.update(format="robosr.goal"), SchemaError, "expected format 'robosr.task'"),
        (lambda d: d.update(number="7"), SchemaError, "expected an integer or null"),
        (lambda d: d.update(instruction=None), SchemaError, "instruction: expected a string"),
        (lambda d: d.update(phrasings="one"), SchemaError, "phrasings: expected a list of strings"),
        (lambda d: d.update(meta=[]), SchemaError, "meta: expected an object"),
        (lambda d: d["judge"].update(kind="vibes"), SchemaError, "unknown judge kind 'vibes'"),
        (lambda d: d["goal"].update(extra=1), UnknownKeyError, "goal: unknown key(s) ['extra']"),
        (lambda d: d["graph"]["nodes"][0].update(extra=1), UnknownKeyError, "unknown key(s) ['extra']"),
    ],
)
def test_task_json_is_strict(mutate, error: type[Exception], fragment: str) -> None:  # type: ignore[no-untyped-def]
    doc = task_to_json(SAMPLE[0])
    mutate(doc)
    with pytest.raises(error) as info:
        task_from_json(doc)
    assert fragment in str(info.value)


def test_file_errors_name_the_line(tmp_path: Path) -> None:
    good = json.dumps(task_to_json(SAMPLE[0]))
    path = tmp_path / "t.jsonl"
    path.write_text(f"{good}\n{{not json\n", encoding="utf-8")
    with pytest.raises(SchemaError, match=r"t\.jsonl:2:? (is )?not valid JSON"):
        load_tasks(path)
    bad = task_to_json(SAMPLE[0])
    bad["version"] = 9
    path.write_text(f"{good}\n{good}\n{json.dumps(bad)}\n", encoding="utf-8")
    with pytest.raises(VersionError, match=r"t\.jsonl:3\.version"):
        load_tasks(path)
    with pytest.raises(SchemaError, match="task file not found"):
        load_tasks(tmp_path / "missing.jsonl")
