"""Declarative-domain samples in the data engine: the standard rows and shards, labels from the domain's
rules, and ``verify`` re-checking them with the domain each row names (and catching wrong labels)."""

from __future__ import annotations

import json
import random
from functools import cache
from pathlib import Path
from typing import Any

import pytest

from robosr.data.checker import Problem, verify_rows
from robosr.data.decompose import MixConfig
from robosr.data.domain import DomainUnitSampler
from robosr.data.engine import build
from robosr.data.records import COLUMNS, TaskType
from robosr.data.sources.domain import DomainSourceConfig, domain_build_config
from robosr.data.verify import verify_dataset

ALL = {TaskType.NEXT_ACTION: 6, TaskType.FORWARD: 6, TaskType.INVERSE: 4, TaskType.GOAL_INTERP: 2}


@cache
def unit_rows(index: int) -> list[dict[str, Any]]:
    src = DomainSourceConfig().build()
    eps = src.unit(index, random.Random(index))
    assert eps is not None
    rows = DomainUnitSampler(f"t{index}", [e for e, _ in eps], [t for _, t in eps], random.Random(index),
                             MixConfig()).fill(dict(ALL))
    for r in rows:
        r["split"] = "train"
    return rows


@pytest.mark.parametrize("index", range(12))  # every household task, from its initial scene and after a walk
def test_rows_have_the_standard_schema_and_verify(index: int) -> None:
    rows = unit_rows(index)
    assert {r["task_type"] for r in rows} == {t.value for t in ALL}
    for r in rows:
        assert set(COLUMNS) <= set(r) and json.loads(r["meta"])["domain"] == "household"
        assert json.loads(r["goal"])["format"] == "robosr.domain_goal"
    report, _ = verify_rows([{k: v for k, v in r.items() if k != "_key"} for r in rows])
    assert report.ok, report.bad[:3]


def _tampered(kind: TaskType, change: Any) -> list[Problem]:
    rows = [dict(r) for i in range(6) for r in unit_rows(i) if r["task_type"] == kind.value]
    for r in rows:
        ref = change(r)
        r["reference"] = ref
        r["messages"] = [*r["messages"][:-1], {"role": "assistant", "content": ref}]
    report, _ = verify_rows(rows)
    return [b.problem for b in report.bad]


def test_verify_catches_wrong_labels() -> None:
    assert set(_tampered(TaskType.FORWARD, lambda r: r["reference"] + "\n+ open(table)")) == {Problem.FORWARD_MISMATCH}
    assert set(_tampered(TaskType.GOAL_INTERP, lambda r: "on(table, table)")) == {Problem.GOAL_TARGET_FALSE}
    bad = _tampered(TaskType.NEXT_ACTION, lambda r: "Action: END" if r["reference"] != "Action: END"
                    else "Action: fly to the moon")
    assert set(bad) == {Problem.END_TOO_EARLY, Problem.ACTION_UNPARSABLE}
    inv = _tampered(TaskType.INVERSE, lambda r: "open lid_box" if "lid_box" in r["scene_graph"] else "press x")
    assert inv and set(inv) <= {Problem.INVERSE_INVALID, Problem.INVERSE_MISMATCH}


def test_a_valid_but_not_optimal_action_is_caught() -> None:
    from robosr.domains import load_domain
    from robosr.domains.search import plan
    from robosr.domains.world import DomainWorld
    from robosr.schema.jsonio import loads

    row = next(r for r in unit_rows(1) if r["task_type"] == "next_action" and r["reference"] != "Action: END")
    world = DomainWorld(load_domain("household"), loads(row["scene_graph"]))
    from robosr.data.domain import ground_text

    g = ground_text(json.loads(row["goal"])["goal"], world)
    best = len(plan(world, g).actions)
    detour = next(a for a in world.ground_actions() if (o := world.apply(world.initial, a)).ok
                  and len(plan(world, g, o.state).actions) >= best)
    wrong = {**row, "reference": f"Action: {world.text(detour)}"}
    wrong["messages"] = [*row["messages"][:-1], {"role": "assistant", "content": wrong["reference"]}]
    report, _ = verify_rows([wrong])
    assert [b.problem for b in report.bad] == [Problem.ACTION_NOT_OPTIMAL]


def test_household_build_through_the_engine_verifies(tmp_path: Path) -> None:
    pytest.importorskip("pyarrow")
    cfg = domain_build_config("household", samples=120, seed=3)
    summary = build(cfg, tmp_path)
    assert summary.rows == 120 and set(summary.counts) == {"next_action", "forward", "inverse", "goal_interp"}
    assert all(n > 0 for n in summary.counts.values())
    report = verify_dataset(tmp_path)
    assert report.ok and report.checked == 120, report.bad[:3]
    again = build(cfg, tmp_path)  # resumable like every build
    assert again.rows_built == 0 and again.resumed_chunks >= 1
