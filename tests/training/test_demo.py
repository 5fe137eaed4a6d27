"""The CPU miniature end to end (slow: run with ``-m slow``)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("trl")


@pytest.mark.slow
@pytest.mark.training
def test_demo_trains_and_evaluates(tmp_path: Path) -> None:
    from robosr.cli.main import main
    from robosr.training.demo import load_demo

    assert main(["train", "demo", "--out", str(tmp_path), "--sft-steps", "20", "--grpo-steps", "1",
                 "--eval-per-cell", "1", "--no-baselines"]) == 0
    doc = load_demo(tmp_path / "demo.json")
    assert doc["sft"]["losses"][-1] < doc["sft"]["losses"][0]
    for suite, paths in doc["summaries"].items():
        summary = json.loads(Path(paths["model"]).read_text())
        assert summary["overall"]["n"] > 0, suite
    assert (tmp_path / "sft" / "trainer_state.json").is_file() and (tmp_path / "grpo" / "trainer_state.json").is_file()
    assert (tmp_path / "task_progress.md").read_text().count("| model |") == len(doc["summaries"])
