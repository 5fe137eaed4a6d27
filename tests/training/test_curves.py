"""Loss/reward curves from a Trainer's log history, and the note when matplotlib is missing."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from robosr.errors import ConfigError
from robosr.training.curves import CURVES_FILE, NO_MATPLOTLIB, _panels, series, write_curves

# the shape transformers' TrainerState.log_history has (GRPO: reward keys; the last entry: train summary)
HISTORY = [
    *({"epoch": s / 10, "grad_norm": 1.0 / s, "learning_rate": 1e-3 * (1 - s / 20), "loss": 2.0 / s,
       "reward": 0.1 * s, "rewards/step_reward/mean": 0.05 * s, "step": s} for s in range(1, 11)),
    {"epoch": 1.0, "eval_loss": 0.4, "eval_runtime": 0.5, "step": 10},
    {"epoch": 1.0, "step": 10, "total_flos": 1.0, "train_loss": 0.7, "train_runtime": 3.0},
]


def _state(d: Path, history: list) -> Path:
    d.mkdir(parents=True, exist_ok=True)
    (d / "trainer_state.json").write_text(json.dumps({"log_history": history, "global_step": 10}), encoding="utf-8")
    return d


def test_series_and_panels_pick_the_curves() -> None:
    s = series(HISTORY)
    assert s["loss"][0] == list(range(1, 11)) and s["eval_loss"] == ([10], [0.4])
    assert "train_loss" not in s and "eval_runtime" not in s and "epoch" not in s
    names = [name for name, _ in _panels(list(s))]
    assert names == ["loss", "reward", "learning rate", "grad norm"]


def test_write_curves_png(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    out = _state(tmp_path / "run", HISTORY)
    notes = write_curves(out, stage="grpo")
    assert notes == (f"curves: {out / CURVES_FILE}",)
    assert (out / CURVES_FILE).read_bytes()[:4] == b"\x89PNG"
    ck = _state(tmp_path / "ck" / "checkpoint-20", HISTORY)  # an interrupted run: the latest checkpoint's state
    _state(tmp_path / "ck" / "checkpoint-5", HISTORY[:2])
    assert write_curves(tmp_path / "ck") == (f"curves: {tmp_path / 'ck' / CURVES_FILE}",)
    assert ck.is_dir()
    from robosr.cli.main import main

    assert main(["train", "curves", str(out)]) == 0
    assert main(["train", "curves", str(tmp_path / "nothing")]) == 2


def test_missing_matplotlib_is_a_note_and_missing_state_an_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    out = _state(tmp_path / "run", HISTORY)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    assert write_curves(out) == (NO_MATPLOTLIB,)
    assert not (out / CURVES_FILE).exists()
    with pytest.raises(ConfigError, match="no trainer_state"):
        write_curves(tmp_path / "empty")
