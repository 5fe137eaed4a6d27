"""``robosr gsr score`` / ``robosr gsr step`` on real inputs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from robosr.cli.main import main
from robosr.planning import plan
from robosr.schema.wire import to_wire
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.world.goals import ground
from robosr.world.model import World


def _jsonl(path: Path, rows: list[dict]) -> Path:  # type: ignore[type-arg]
    path.write_text("".join(json.dumps(r) + "\n" for r in rows), encoding="utf-8")
    return path


def test_score_initial_and_solved_scenes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    task = next(t for t in load_gsr_tasks(sample_configs_path()) if t.number == 1)
    world = World(task.graph, "gsr")
    state = world.initial
    for a in plan(world, ground(task.goal, world)).actions:
        state = world.apply(state, a).state
    start, end = to_wire(task.graph), to_wire(world.to_graph(state))
    states = _jsonl(tmp_path / "final.jsonl", [{"number": 1, "nodes": start[0], "edges": start[1]},
                                                {"number": 1, "nodes": end[0], "edges": end[1]}])
    assert main(["gsr", "score", str(sample_configs_path()), "--states", str(states)]) == 0
    rows = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert set(rows[0]) == {"number", "official_progress", "official_success", "strict_progress", "strict_success"}
    assert rows[0]["official_success"] is False and rows[0]["official_progress"] < 1
    assert rows[1] == {"number": 1, "official_progress": 1.0, "official_success": True, "strict_progress": 1.0,
                       "strict_success": True}


def test_score_rejects_unknown_config_with_the_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    states = _jsonl(tmp_path / "s.jsonl", [{"number": 999, "nodes": ["table"], "edges": []}])
    assert main(["gsr", "score", str(sample_configs_path()), "--states", str(states)]) == 2
    assert "s.jsonl:1" in capsys.readouterr().err


SCENE = {"nodes": ["table", "red_box", "milk", "red_cube1"],
         "edges": ["red_box(on)table", "milk(on)table", "red_cube1(on)table"]}


def test_step_both_profiles(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cases = _jsonl(tmp_path / "c.jsonl", [
        {**SCENE, "command": "move red_cube1 on red_box"},  # gsr: drops inside
        {**SCENE, "command": "move red_cube1 in milk"},  # gsr: silent refusal
        {**SCENE, "command": "move red_cube1 on milk"},  # gsr: unsupported, never completes
        {**SCENE, "reply": "Sure, move red_cube1 into red_box"},  # through the reference reply parser
        {**SCENE, "reply": "Move red_cube1 into red_box"},  # case-sensitive verbs
        {**SCENE, "command": "move red_cube1 in red_cube1"},
    ])
    assert main(["gsr", "step", "--cases", str(cases)]) == 0
    g = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert [r["status"] for r in g] == ["executed", "no_effect", "timeout", "executed", "unparseable", "refused"]
    assert "red_cube1(in)red_box" in g[0]["edges"] and "red_cube1(out)table" in g[2]["edges"]
    assert g[3]["command"] == "move red_cube1 into red_box" and g[5]["reason"] == "target_is_cube_or_mug"
    assert main(["gsr", "step", "--profile", "robosr", "--cases", str(cases)]) == 0
    r = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert "red_cube1(on)red_box" in r[0]["edges"] and r[1]["status"] == "executed"
    assert "red_cube1(on)milk" in r[1]["edges"]
