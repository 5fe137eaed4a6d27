"""GRPO learns on the demo data: groups have reward variance and the policy's reward rises (tiny model)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("torch")
pytest.importorskip("trl")

pytestmark = pytest.mark.training

from robosr.training.config import recipe_from_dict  # noqa: E402


def _train(out: Path, steps: int, lr: float, batch: int) -> dict[str, Any]:
    return {"per_device_batch_size": batch, "global_batch_size": batch, "world_size": 1, "bf16": False,
            "gradient_checkpointing": False, "learning_rate": lr, "logging_steps": 1, "save_steps": 1000,
            "use_cpu": True, "max_length": 512, "warmup_ratio": 0.0, "lr_scheduler": "constant",
            "output_dir": str(out), "max_steps": steps, "seed": 0}


def test_grpo_groups_have_reward_variance_and_the_reward_rises(rows: list[dict[str, Any]], parquet: Path,
                                                                tmp_path: Path) -> None:
    import torch

    from robosr.training.grpo import run_grpo
    from robosr.training.models import build_tiny_qwen3, train_tiny_tokenizer
    from robosr.training.sft import run_sft

    torch.set_num_threads(1)
    tok = train_tiny_tokenizer((m["content"] for r in rows for m in r["messages"]), tmp_path / "tok", vocab_size=600)
    base = build_tiny_qwen3(tok, tmp_path / "base", layers=2, hidden=64, intermediate=128)
    sft = run_sft(recipe_from_dict({
        "stage": "sft", "name": "s", "model": {"path": str(base), "dtype": "float32"}, "lora": {"enabled": False},
        "data": {"train": str(parquet)}, "train": _train(tmp_path / "sft", 40, 5e-3, 4)}))
    grpo = run_grpo(recipe_from_dict({
        "stage": "grpo", "name": "g", "model": {"path": sft.final_dir, "dtype": "float32"}, "lora": {"enabled": False},
        "data": {"train": str(parquet)}, "train": _train(tmp_path / "grpo", 20, 2e-3, 8),
        "grpo": {"num_generations": 4, "max_completion_length": 24, "beta": 0.0, "temperature": 1.0},
        "reward": {"lambda_progress": 0.5, "lambda_format": 1.0},
    }))
    curve = json.loads((tmp_path / "grpo" / "reward_curve.json").read_text())["steps"]
    assert [r["step"] for r in curve] == list(range(1, 21))
    # the batches on the demo data have reward variance from the start (the paper's rewards alone give 0 here);
    # it may vanish later, once the policy has converged on one answer
    assert all(r["reward_std"] > 0 and r["frac_reward_zero_std"] < 1.0 for r in curve[:5]), curve[:5]
    first = sum(r["reward"] for r in curve[:5]) / 5
    last = sum(r["reward"] for r in curve[-5:]) / 5
    assert last > first + 0.05, [round(r["reward"], 3) for r in curve]
    assert any(n.startswith("reward curve: ") for n in grpo.notes)
