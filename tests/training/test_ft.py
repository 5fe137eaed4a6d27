"""In-domain post-training continues the base adapter (tiny model with LoRA)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("torch")
pytest.importorskip("peft")

pytestmark = pytest.mark.training

from robosr.training.config import bundled_recipe, load_recipe, recipe_from_dict  # noqa: E402


def _recipe(base: Path, data: Path, out: Path, adapter: str | None) -> Any:
    return recipe_from_dict({
        "stage": "sft", "name": "ft" if adapter else "base", "adapter": adapter,
        "model": {"path": str(base), "dtype": "float32"}, "lora": {"enabled": True, "r": 4, "alpha": 8},
        "data": {"train": str(data)},
        "train": {"per_device_batch_size": 2, "global_batch_size": 2, "world_size": 1, "bf16": False,
                  "gradient_checkpointing": False, "learning_rate": 5e-3, "logging_steps": 1, "save_steps": 1000,
                  "use_cpu": True, "max_length": 512, "warmup_ratio": 0.0, "output_dir": str(out), "max_steps": 3}})


def test_ft_recipe_continues_the_base_adapter(rows: list[dict[str, Any]], parquet: Path, tmp_path: Path) -> None:
    import torch
    from safetensors.torch import load_file

    from robosr.training.models import build_tiny_qwen3, train_tiny_tokenizer
    from robosr.training.sft import dry_run, run_sft

    torch.set_num_threads(1)
    tok = train_tiny_tokenizer((m["content"] for r in rows for m in r["messages"]), tmp_path / "tok", vocab_size=600)
    base = build_tiny_qwen3(tok, tmp_path / "base", layers=1, hidden=32, intermediate=64)
    first = run_sft(_recipe(base, parquet, tmp_path / "sft", None))
    ft_recipe = _recipe(base, parquet, tmp_path / "ft", first.final_dir)
    assert any(n.startswith("continues adapter: ") for n in dry_run(ft_recipe).notes)
    ft = run_sft(ft_recipe)
    a = load_file(str(Path(first.final_dir) / "adapter_model.safetensors"))
    b = load_file(str(Path(ft.final_dir) / "adapter_model.safetensors"))
    assert a.keys() == b.keys()  # the same LoRA (shape and modules): continued, not a fresh one
    assert any(not torch.equal(a[k], b[k]) for k in a)
    assert ft.steps == 3


def test_bundled_ft_recipes_name_a_base_to_continue() -> None:
    assert load_recipe(bundled_recipe("qwen3_8b_ft")).adapter == "runs/qwen3_8b_sft/final"
    assert load_recipe(bundled_recipe("smollm2_135m_ft")).adapter == "runs/smollm2/sft/final"
    assert load_recipe(bundled_recipe("tiny_ft")).model.path == "runs/tiny/sft/final"
