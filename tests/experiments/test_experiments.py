"""robosr experiment: the report of an experiment, and a tiny-scale smoke run of one (q4) from a fresh folder."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from robosr.errors import ConfigError
from robosr.experiments.report import failure_table, write_outputs
from robosr.experiments.workspace import SCALES, Options, Scale, check_scale


def _summary(label: str, tp: float, failures: dict[str, int]) -> dict:  # type: ignore[type-arg]
    cells = {"SOD/simple": {"task_progress": tp, "strict_task_progress": tp, "n": 2}}
    overall = {"task_progress": tp, "success_rate": 0.0, "strict_success_rate": 0.0, "n": 4,
               "failures": failures, "strict_task_progress": tp}
    return {"label": label, "agent": "model", "privileged": False, "mode": "reference", "profile": "gsr",
            "cells": cells, "overall": overall}


def test_outputs_have_the_paper_table_and_failure_shares(tmp_path: Path) -> None:
    fails = {"hallucination": 1, "planning": 0, "common_sense": 1, "goal_understanding": 2, "format": 0}
    a, b = _summary("SFT", 0.25, fails), _summary("SFT + GRPO", 0.5, {**fails, "hallucination": 0})
    files = write_outputs(tmp_path, "Q4", [a, b], ["a note"], plots=False)
    text = (tmp_path / "table.md").read_text()
    assert files == [tmp_path / "table.md"]
    assert "| SFT + GRPO | reference (gsr) | 0.50 |" in text and "SOD Easy" in text and "- a note" in text
    assert "| SFT | 25% | 0% | 25% | 50% | 0% |" in failure_table([a])
    assert "HE (hallucination)" in text and "GUE (goal_understanding)" in text


def test_unknown_scale_and_experiment_are_config_errors(tmp_path: Path) -> None:
    from robosr.experiments import run_experiment

    with pytest.raises(ConfigError, match="unknown scale"):
        check_scale("huge")
    with pytest.raises(ConfigError, match="unknown experiment"):
        run_experiment("q9", Options(out=tmp_path))


@pytest.mark.training
def test_q4_runs_at_tiny_scale_from_a_fresh_folder(tmp_path: Path) -> None:
    pytest.importorskip("torch")
    pytest.importorskip("trl")
    from robosr.cli.main import main

    small = dataclasses.replace(SCALES[Scale.TINY], samples=200, sft_steps=20, grpo_steps=2, eval_per_cell=1,
                                max_new_tokens=16)
    import robosr.experiments.workspace as ws

    old = dict(ws.SCALES)
    ws.SCALES[Scale.TINY] = small
    try:
        assert main(["experiment", "q4", "--scale", "tiny", "--out", str(tmp_path), "--no-plots"]) == 0
    finally:
        ws.SCALES.clear()
        ws.SCALES.update(old)
    doc = json.loads((tmp_path / "q4" / "results.json").read_text())
    assert [a["label"] for a in doc["arms"]] == ["SFT", "SFT + GRPO", "interpreter (symbolic)"]
    assert all(a["n"] == 9 for a in doc["arms"])  # one generated task per GSR cell
    assert doc["arms"][-1]["task_progress"] > 0.9  # the reference row solves the generated tasks
    assert "| SFT + GRPO | reference (gsr) |" in (tmp_path / "q4" / "table.md").read_text()
    assert (tmp_path / "train" / "sft-grpo" / "reward_curve.json").is_file()
