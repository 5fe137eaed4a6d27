"""Recipes load strictly; batch math keeps the global batch; the paper's recipes validate by dry run."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pytest
import yaml

from robosr.errors import ConfigError, DataError
from robosr.training.config import (
    Stage,
    TrainSpec,
    batch_plan,
    bundled_recipe,
    bundled_recipes_dir,
    load_recipe,
    recipe_from_dict,
    recipe_to_dict,
)

BASE: dict[str, Any] = {"stage": "sft", "model": {"id": "x/y"}, "data": {"train": "d.parquet"}, "train": {}}


def with_(**sections: Any) -> dict[str, Any]:
    doc = {k: dict(v) if isinstance(v, dict) else v for k, v in BASE.items()}
    for k, v in sections.items():
        doc[k] = {**doc.get(k, {}), **v} if isinstance(v, dict) else v
    return doc


def test_bundled_recipes_load_and_round_trip() -> None:
    names = sorted(p.stem for p in bundled_recipes_dir().glob("*.yaml"))
    assert {"qwen3_8b_sft", "qwen3_8b_grpo", "smollm2_135m_sft", "smollm2_135m_grpo", "tiny_sft"} <= set(names)
    for name in names:
        r = load_recipe(bundled_recipe(name))
        assert recipe_from_dict(recipe_to_dict(r), name) == r


def test_paper_sft_recipe_values() -> None:
    r = load_recipe(bundled_recipe("qwen3_8b_sft"))
    assert r.stage is Stage.SFT and r.model.id == "Qwen/Qwen3-8B"
    assert (r.lora.r, r.lora.alpha, r.lora.target_modules) == (8, 32, "all-linear")
    t = r.train
    assert (t.learning_rate, t.lr_scheduler, t.warmup_ratio, t.epochs, t.max_length, t.bf16) == \
        (1e-4, "cosine", 0.05, 20, 2048, True)
    assert batch_plan(t, 2).grad_accum == 16 and batch_plan(t, 2).per_device == 4


@pytest.mark.parametrize(("doc", "match"), [
    (with_(train={"learning_rat": 1e-4}), r"train\.learning_rat: unknown key"),
    (with_(lora={"rank": 8}), r"lora\.rank: unknown key"),
    (with_(extra=1), "unknown key 'extra'"),
    (with_(train={"epochs": "many"}), r"train\.epochs: expected a number"),
    (with_(train={"bf16": "yes"}), r"train\.bf16: expected true/false"),
    (with_(train={"report_to": ["mlflow"]}), "unknown logger"),
    (with_(train={"warmup_ratio": 5}), "warmup_ratio"),
    (with_(stage="ppo"), "stage"),
    (with_(version=7), "version 7"),
    (with_(model={"dtype": "int4"}), "model.dtype"),
    ({"stage": "sft", "model": {"id": "a"}, "train": {}}, "missing section 'data'"),
    (with_(stage="grpo", grpo={"num_generations": 6}, train={"global_batch_size": 128}), "multiple of grpo"),
])
def test_strict_loading_names_the_key(doc: dict[str, Any], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        recipe_from_dict(doc, "r.yaml")


def test_global_batch_is_kept_across_gpu_counts() -> None:
    t = TrainSpec(per_device_batch_size=4, global_batch_size=128)
    assert [batch_plan(t, n).grad_accum for n in (1, 2, 4, 8)] == [32, 16, 8, 4]
    assert all(batch_plan(t, n).global_batch == 128 for n in (1, 2, 4, 8))
    with pytest.raises(ConfigError, match="not divisible"):
        batch_plan(t, 3)


def test_load_recipe_file_errors(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="does not exist"):
        load_recipe(tmp_path / "nope.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("stage: [unclosed", encoding="utf-8")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_recipe(bad)
    ok = tmp_path / "ok.yaml"
    ok.write_text(yaml.safe_dump(with_()), encoding="utf-8")
    assert load_recipe(ok).model.id == "x/y"


# -- dry runs: build the trl arguments and check the data without loading weights ----------------------------
def _pointed(name: str, data: Path, out: Path):  # type: ignore[no-untyped-def]
    r = load_recipe(bundled_recipe(name))
    return dataclasses.replace(r, data=dataclasses.replace(r.data, train=str(data)),
                               train=dataclasses.replace(r.train, output_dir=str(out)))


@pytest.mark.training
@pytest.mark.parametrize("world", [1, 2, 8])
def test_paper_sft_recipe_dry_run(world: int, parquet: Path, tmp_path: Path) -> None:
    pytest.importorskip("trl")
    from robosr.training.sft import dry_run, sft_config

    rep = dry_run(_pointed("qwen3_8b_sft", parquet, tmp_path), world_size=world)
    assert rep.kind.value == "dry_run" and rep.rows > 0
    assert rep.batch.global_batch == 128 and rep.batch.grad_accum == 128 // (4 * world)
    args = sft_config(_pointed("qwen3_8b_sft", parquet, tmp_path), world_size=world, use_cpu=True)
    assert (args.max_length, args.learning_rate, args.warmup_steps, args.lr_scheduler_type.value) == \
        (2048, 1e-4, 0.05, "cosine")
    assert args.completion_only_loss is True and args.num_train_epochs == 20 and args.bf16
    assert not (tmp_path / "robosr_train_report.json").exists()  # a dry run writes nothing


@pytest.mark.training
def test_paper_grpo_recipe_dry_run(parquet: Path, tmp_path: Path) -> None:
    pytest.importorskip("trl")
    from robosr.training.grpo import dry_run, grpo_config

    r = _pointed("qwen3_8b_grpo", parquet, tmp_path)
    rep = dry_run(r, world_size=2)
    assert rep.batch.grad_accum == 8
    args = grpo_config(r, world_size=2, use_cpu=True)
    assert (args.num_generations, args.beta, args.learning_rate, args.max_completion_length) == (8, 0.04, 5e-6, 128)
    assert args.reward_weights == [1.0, 0.5, 1.0]
    assert args.chat_template_kwargs == {"enable_thinking": False}


@pytest.mark.training
def test_dry_run_rejects_data_without_reward_columns(rows: list[dict[str, Any]], tmp_path: Path) -> None:
    pytest.importorskip("trl")
    import pyarrow as pa
    import pyarrow.parquet as pq

    from robosr.training.grpo import dry_run

    thin = tmp_path / "thin.parquet"
    pq.write_table(pa.Table.from_pylist([{"messages": r["messages"]} for r in rows]), thin)
    with pytest.raises(DataError, match="scene_graph"):
        dry_run(_pointed("qwen3_8b_grpo", thin, tmp_path), world_size=2)
    with pytest.raises(DataError, match="no Parquet"):
        dry_run(_pointed("qwen3_8b_grpo", tmp_path / "missing", tmp_path), world_size=2)


@pytest.mark.training
def test_cli_dry_run(parquet: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("trl")
    from robosr.cli.main import main

    rc = main(["train", "sft", "--config", "qwen3_8b_sft", "--dry-run", "--world-size", "4", "--data", str(parquet),
               "--output-dir", str(tmp_path)])
    assert rc == 0
    assert '"grad_accum": 8' in capsys.readouterr().out
    assert main(["train", "sft", "--config", "qwen3_8b_sft", "--dry-run", "--world-size", "3",
                 "--data", str(parquet)]) == 2
