"""A short real run: tiny Qwen3 + trained tokenizer, SFT (prompt masked, loss falls), GRPO steps, agent acts."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("torch")
pytest.importorskip("trl")
pytest.importorskip("peft")

pytestmark = pytest.mark.training

from robosr.training.config import recipe_from_dict  # noqa: E402


def _train(**over: Any) -> dict[str, Any]:
    return {"per_device_batch_size": 4, "global_batch_size": 4, "world_size": 1, "bf16": False,
            "gradient_checkpointing": False, "learning_rate": 3e-3, "logging_steps": 5, "save_steps": 1000,
            "use_cpu": True, "max_length": 512, "warmup_ratio": 0.05, **over}


@pytest.fixture(scope="module")
def base(rows: list[dict[str, Any]], tmp_path_factory: pytest.TempPathFactory) -> Path:
    from robosr.training.models import build_tiny_qwen3, train_tiny_tokenizer

    d = tmp_path_factory.mktemp("tiny")
    tok = train_tiny_tokenizer((m["content"] for r in rows for m in r["messages"]), d / "tok", vocab_size=600)
    return build_tiny_qwen3(tok, d / "base", layers=2, hidden=64, intermediate=128)


def _sft_recipe(base: Path, parquet: Path, out: Path, *, lora: bool, steps: int):  # type: ignore[no-untyped-def]
    return recipe_from_dict({
        "stage": "sft", "name": "t", "model": {"path": str(base), "dtype": "float32"},
        "data": {"train": str(parquet)},
        "train": _train(output_dir=str(out), max_steps=steps, learning_rate=5e-3 if not lora else 3e-3),
        "lora": {"enabled": lora, "r": 8, "alpha": 32},
    })


def test_prompt_tokens_are_masked(base: Path, parquet: Path, tmp_path: Path) -> None:
    from trl import SFTTrainer

    from robosr.training.data import SFT_COLUMNS, load_rows, to_prompt_completion
    from robosr.training.models import load_model, load_tokenizer
    from robosr.training.sft import lora_config, sft_config

    r = _sft_recipe(base, parquet, tmp_path, lora=True, steps=1)
    tok = load_tokenizer(r.model)
    ds = to_prompt_completion(load_rows(str(parquet), r.data, SFT_COLUMNS), {"enable_thinking": False})
    trainer = SFTTrainer(model=load_model(r.model), args=sft_config(r), train_dataset=ds, processing_class=tok,
                         peft_config=lora_config(r))
    row = ds[0]
    batch = trainer.data_collator([trainer.train_dataset[0]])
    labels = batch["labels"][0].tolist()
    ids = batch["input_ids"][0].tolist()
    kept = [i for i, lab in zip(ids, labels) if lab != -100]
    prompt_text = tok.apply_chat_template(row["prompt"], add_generation_prompt=True, tokenize=False)
    n_prompt = len(tok(prompt_text, add_special_tokens=False)["input_ids"])
    assert n_prompt > 50 and ids[:n_prompt] == tok(prompt_text, add_special_tokens=False)["input_ids"]
    assert all(lab == -100 for lab in labels[:n_prompt])  # system + user + assistant header: no loss
    assert all(lab != -100 for lab in labels[n_prompt:])
    assert tok.decode(kept).strip().startswith(row["completion"][0]["content"])  # the answer (+ end token) only
    trainable = sum(p.numel() for p in trainer.model.parameters() if p.requires_grad)
    assert 0 < trainable < sum(p.numel() for p in trainer.model.parameters())  # LoRA: the base is frozen


@pytest.fixture(scope="module")
def one_task(rows: list[dict[str, Any]], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One trajectory: enough for a 2-layer model to learn the answer format in a few dozen steps."""
    from robosr.training.data import write_rows

    first = [r for r in rows if r["trajectory_id"] == rows[0]["trajectory_id"]]
    return write_rows(first, tmp_path_factory.mktemp("one") / "train.parquet")


def test_sft_then_grpo_then_agent_acts(base: Path, one_task: Path, tmp_path: Path) -> None:
    parquet = one_task
    from robosr.agents.base import Observation, build_agent
    from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
    from robosr.training.grpo import run_grpo
    from robosr.training.sft import run_sft
    from robosr.world.commands import extract_command

    sft = run_sft(_sft_recipe(base, parquet, tmp_path / "sft", lora=False, steps=40))
    assert len(sft.losses) >= 4 and sft.losses[-1] < 0.6 * sft.losses[0]  # training loss falls
    assert (Path(sft.final_dir) / "config.json").is_file()
    assert (tmp_path / "sft" / "robosr_train_report.json").is_file()
    assert (tmp_path / "sft" / "curves.png").is_file() and f"curves: {tmp_path / 'sft' / 'curves.png'}" in sft.notes

    grpo = run_grpo(recipe_from_dict({
        "stage": "grpo", "name": "g", "model": {"path": sft.final_dir, "dtype": "float32"}, "lora": {"enabled": False},
        "data": {"train": str(parquet)},
        "train": _train(output_dir=str(tmp_path / "grpo"), max_steps=2, logging_steps=1, learning_rate=1e-4,
                        per_device_batch_size=4, global_batch_size=8),
        "grpo": {"num_generations": 4, "max_completion_length": 16, "beta": 0.04},
    }))
    assert grpo.steps == 2 and len(grpo.rewards) == 2
    assert (tmp_path / "grpo" / "curves.png").is_file()

    agent = build_agent("model", model_path=grpo.final_dir, max_new_tokens=24)
    task = load_gsr_tasks(sample_configs_path())[0]
    agent.reset(task.instruction, task.graph)
    reply = agent.act(Observation(task.id, task.instruction, task.graph, 0, "reference"))
    assert reply.startswith("Action: ") and (extract_command(reply) is not None or reply.endswith("END")), reply
    obs = [Observation(t.id, t.instruction, t.graph, 0, "reference") for t in load_gsr_tasks(sample_configs_path())[:3]]
    replies = agent.act_batch(obs, [(), (), ()])  # type: ignore[attr-defined]
    assert len(replies) == 3 and all(r.startswith("Action: ") for r in replies), replies

    # batched closed-loop evaluation gives the same episodes as the bench's one-at-a-time runner
    from robosr.bench.runner import run_benchmark
    from robosr.training.evaluate import run_batched

    tasks = load_gsr_tasks(sample_configs_path())[:3]
    options = {"model_path": grpo.final_dir, "max_new_tokens": 24}
    batched = run_batched(tasks, options, out_dir=tmp_path / "eval_b", batch_size=3)
    single = run_benchmark(tasks, "model", {**options, "batch_size": 3}, mode="reference", seed=0, workers=1,
                           out_dir=tmp_path / "eval_s")
    assert batched["overall"] == single["overall"]
    lines_b = sorted((tmp_path / "eval_b" / "episodes.jsonl").read_text().splitlines())
    assert len(lines_b) == 3 and (tmp_path / "eval_b" / "summary.json").is_file()
