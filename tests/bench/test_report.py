"""run_benchmark end to end: summary shape, resume, torn lines, config pinning, workers, reports."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from robosr.bench.parallel import EPISODES, load_episodes
from robosr.bench.records import episode_to_json
from robosr.bench.report import PRIVILEGED_MARK, compare, load_summary, markdown_table
from robosr.bench.runner import run_benchmark
from robosr.errors import ConfigError, SchemaError
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path

SAMPLE = load_gsr_tasks(sample_configs_path())
CELLS = ["SOD/simple", "SOD/general", "SOD/complex", "SAS/simple", "SAS/general", "SAS/complex", "GCG/simple",
         "GCG/general", "GCG/complex"]


def test_summary_shape_and_files(tmp_path: Path) -> None:
    s = run_benchmark(SAMPLE, "planner", {}, mode="reference", seed=0, workers=1, out_dir=tmp_path)
    assert s["agent"] == "planner" and s["privileged"] is True and s["mode"] == "reference"
    assert list(s["cells"]) == CELLS
    for cell in s["cells"].values():
        assert {"n", "task_progress", "strict_task_progress", "success_rate", "classes", "failures"} <= set(cell)
        assert cell["n"] == 1 and cell["task_progress"] == 1.0
    assert s["overall"]["n"] == 9 and s["overall"]["classes"]["true_success"] == 9
    assert set(s["suites"]) == {"SOD", "SAS", "GCG"} and set(s["levels"]) == {"simple", "general", "complex"}
    assert json.loads((tmp_path / "summary.json").read_text()) == s
    table = (tmp_path / "table.md").read_text()
    assert f"planner {PRIVILEGED_MARK}" in table and "SOD Easy" in table and "GCG Difficult" in table
    assert len(load_episodes(tmp_path / EPISODES)) == 9


def test_resume_skips_finished_episodes_and_drops_a_torn_last_line(tmp_path: Path) -> None:
    run_benchmark(SAMPLE[:4], "planner", {}, seed=1, workers=1, out_dir=tmp_path)
    path = tmp_path / EPISODES
    lines = path.read_text().splitlines()
    assert len(lines) == 4
    path.write_text("\n".join(lines[:3]) + "\n" + lines[3][:50])  # crash mid-write of the 4th episode
    seen: list[str] = []
    s = run_benchmark(SAMPLE, "planner", {}, seed=1, workers=1, out_dir=tmp_path,
                      on_episode=lambda r: seen.append(r.task_id))
    ids = [json.loads(ln)["task_id"] for ln in path.read_text().splitlines()]
    assert ids == [t.id for t in SAMPLE]  # 3 kept, the torn one redone, 5 new
    assert sorted(seen) == sorted(t.id for t in SAMPLE) and s["overall"]["n"] == 9


def test_a_folder_holding_another_configuration_is_refused(tmp_path: Path) -> None:
    run_benchmark(SAMPLE[:1], "planner", {}, seed=0, out_dir=tmp_path)
    with pytest.raises(ConfigError, match="mode"):
        run_benchmark(SAMPLE[:1], "planner", {}, mode="feedback", seed=0, out_dir=tmp_path)
    with pytest.raises(ConfigError, match="no option"):
        run_benchmark(SAMPLE[:1], "planner", {"depth": 3}, out_dir=tmp_path / "x")
    with pytest.raises(ConfigError, match="unique"):
        run_benchmark(SAMPLE[:1] * 2, "planner", {}, out_dir=tmp_path / "y")


def test_workers_give_the_same_records_as_one_process(tmp_path: Path) -> None:
    one = run_benchmark(SAMPLE, "planner", {}, mode="perturb", seed=4, workers=1, out_dir=tmp_path / "a")
    two = run_benchmark(SAMPLE, "planner", {}, mode="perturb", seed=4, workers=2, out_dir=tmp_path / "b")

    def strip(path: Path) -> list[dict]:
        out = []
        for r in load_episodes(path / EPISODES):
            d = episode_to_json(r)
            for k in ("seconds", "agent_seconds", "scoring_seconds"):
                d.pop(k)
            out.append(d)
        return out

    assert strip(tmp_path / "a") == strip(tmp_path / "b")
    assert one["cells"] == two["cells"] and one["overall"] == two["overall"]


def test_instructions_override_what_the_agent_sees(tmp_path: Path) -> None:
    run_benchmark(SAMPLE[:2], "random", {"seed": 1}, out_dir=tmp_path, instructions={1: "paraphrase one"})
    recs = {r.number: r for r in load_episodes(tmp_path / EPISODES)}
    assert recs[1].instruction == "paraphrase one" and recs[18].instruction == SAMPLE[1].instruction


def test_compare_and_plots(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    run_benchmark(SAMPLE, "planner", {}, out_dir=tmp_path / "p", plots=True)
    run_benchmark(SAMPLE, "random", {"seed": 2}, out_dir=tmp_path / "r")
    for png in ("tp_per_cell.png", "failures_per_suite.png"):
        assert (tmp_path / "p" / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = compare([tmp_path / "p", tmp_path / "r"])
    rows = [ln for ln in text.splitlines() if ln.startswith("| p |") or ln.startswith("| r |")]
    assert rows[0].startswith(f"| p | planner {PRIVILEGED_MARK} | reference (gsr) | 1.00") and rows[1].startswith("| r | random |")
    assert len(rows) == 6  # TP, strict TP and failure tables
    with pytest.raises(SchemaError, match="no benchmark summary"):
        load_summary(tmp_path / "missing")


def test_markdown_table_marks_missing_cells() -> None:
    s = {"agent": "a", "label": "a", "privileged": False, "mode": "reference",
         "cells": {"SOD/simple": {"task_progress": 0.5}},
         "overall": {"task_progress": 0.5, "success_rate": 0.0, "n": 2}}
    row = markdown_table([s]).splitlines()[2]
    assert row.startswith("| a | reference (robosr) | 0.50 | – |") and row.endswith("| 0.50 | 0.00 | 2 |")


def test_an_agent_that_cannot_be_built_fails_fast_with_workers(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="model"):
        run_benchmark(SAMPLE[:2], "llm", {}, workers=2, out_dir=tmp_path)
