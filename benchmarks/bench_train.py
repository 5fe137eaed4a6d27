"""Training and model-agent throughput on this machine (CPU unless a GPU is visible).

Prints one JSON line per figure:
  * SFT step time (s) and tokens/s for the tiny Qwen3 model (trained BPE tokenizer, and optionally the real
    151k-token Qwen3 tokenizer),
  * GRPO step time and tokens/s (prompt + completion tokens),
  * ``model`` agent episodes per minute on the procedural suites (reference protocol).

    python benchmarks/bench_train.py [--sft-steps 30] [--grpo-steps 4] [--qwen3-tokenizer] [--per-cell 1]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path
from typing import Any


def emit(**fields: Any) -> None:
    print(json.dumps(fields), flush=True)


def rows_dir(tmp: Path) -> Path:
    """Data-engine smoke rows when the engine is installed, else planner trajectories."""
    try:
        from robosr.cli.main import main as cli

        out = tmp / "data"
        if cli(["data", "build", "--preset", "smoke", "--out", str(out)]) == 0:
            return out
    except ModuleNotFoundError:
        pass
    from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
    from robosr.training.data import trajectory_rows, write_rows

    write_rows(trajectory_rows(load_gsr_tasks(sample_configs_path())), tmp / "data" / "train.parquet")
    return tmp / "data"


def tiny_base(tmp: Path, data: Path, *, qwen3: bool) -> Path:
    from robosr.training import models
    from robosr.training.demo import _texts

    if qwen3:
        from transformers import AutoTokenizer

        tok = AutoTokenizer.from_pretrained(models.qwen3_tokenizer_dir())
        models.ensure_pad(tok)
    else:
        tok = models.train_tiny_tokenizer(_texts(data), tmp / "tok", vocab_size=1024)
    return models.build_tiny_qwen3(tok, tmp / ("base_qwen3" if qwen3 else "base"))


def train_common(out: Path, steps: int, **over: Any) -> dict[str, Any]:
    return {"output_dir": str(out), "max_steps": steps, "per_device_batch_size": 8, "global_batch_size": 8,
            "world_size": 1, "bf16": False, "gradient_checkpointing": False, "learning_rate": 3e-3,
            "logging_steps": 1, "save_steps": 100000, "use_cpu": False, "max_length": 1024, "warmup_ratio": 0.0,
            **over}


def figures(history: list[dict[str, Any]], steps: int) -> tuple[float, float]:
    runtime = next(float(h["train_runtime"]) for h in history if "train_runtime" in h)
    tokens = max(float(h.get("num_tokens", 0)) for h in history)
    return runtime / max(steps, 1), tokens / runtime if runtime else 0.0


def bench_sft(base: Path, data: Path, out: Path, steps: int, label: str) -> Path:
    from robosr.training.config import recipe_from_dict
    from robosr.training.sft import run_sft

    recipe = recipe_from_dict({"stage": "sft", "name": "bench", "model": {"path": str(base), "dtype": "float32"},
                               "lora": {"enabled": False}, "data": {"train": str(data), "task_types": ["next_action"]},
                               "train": train_common(out, steps)})
    rep = run_sft(recipe)
    step_s, tok_s = figures(_history(out), rep.steps)
    emit(figure="sft_step", model=label, batch=8, steps=rep.steps, seconds_per_step=round(step_s, 3),
         tokens_per_second=round(tok_s, 1), loss_first=round(rep.losses[0], 3), loss_last=round(rep.losses[-1], 3))
    return Path(rep.final_dir)


def _history(out: Path) -> list[dict[str, Any]]:
    """The trainer's log history (robosr writes trainer_state.json into the output dir after training)."""
    return list(json.loads((out / "trainer_state.json").read_text())["log_history"])


def bench_grpo(model: Path, data: Path, out: Path, steps: int) -> Path:
    from robosr.training.config import recipe_from_dict
    from robosr.training.grpo import run_grpo

    recipe = recipe_from_dict({
        "stage": "grpo", "name": "bench", "model": {"path": str(model), "dtype": "float32"},
        "lora": {"enabled": False}, "data": {"train": str(data), "task_types": ["next_action"]},
        "train": train_common(out, steps, learning_rate=1e-4, global_batch_size=16),
        "grpo": {"num_generations": 4, "max_completion_length": 48, "beta": 0.04},
        "reward": {"lambda_progress": 0.5, "lambda_format": 1.0},  # graded shaping: groups have reward variance
    })
    rep = run_grpo(recipe)
    step_s, tok_s = figures(_history(out), rep.steps)
    emit(figure="grpo_step", model="tiny-qwen3", completions_per_step=16, generations=4, steps=rep.steps,
         seconds_per_step=round(step_s, 3), tokens_per_second=round(tok_s, 1),
         mean_reward=[round(r, 3) for r in rep.rewards],
         reward_std=[round(float(r.get("reward_std", 0.0)), 3)
                     for r in json.loads((out / "reward_curve.json").read_text())["steps"]])
    return Path(rep.final_dir)


def bench_agent(model: Path, per_cell: int, out: Path) -> None:
    from robosr.bench.runner import run_benchmark
    from robosr.tasks.generate import generate_tasks

    tasks = generate_tasks(per_cell, 0)
    t0 = time.perf_counter()
    summary = run_benchmark(tasks, "model", {"model_path": str(model), "max_new_tokens": 64}, mode="reference",
                            seed=0, workers=1, out_dir=out)
    seconds = time.perf_counter() - t0
    emit(figure="model_agent", model="tiny-qwen3", episodes=len(tasks), seconds=round(seconds, 1),
         episodes_per_minute=round(60 * len(tasks) / seconds, 1),
         task_progress=round(summary["overall"]["task_progress"], 3))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sft-steps", type=int, default=30)
    ap.add_argument("--grpo-steps", type=int, default=4)
    ap.add_argument("--per-cell", type=int, default=1)
    ap.add_argument("--qwen3-tokenizer", action="store_true", help="also time the tiny model with Qwen3's tokenizer")
    args = ap.parse_args()

    import torch

    from robosr.training.run import quiet_libraries

    quiet_libraries()
    emit(figure="machine", device="cuda" if torch.cuda.is_available() else "cpu", threads=torch.get_num_threads())
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        data = rows_dir(tmp)
        base = tiny_base(tmp, data, qwen3=False)
        sft = bench_sft(base, data, tmp / "sft", args.sft_steps, "tiny-qwen3 (BPE 1k)")
        if args.qwen3_tokenizer:
            bench_sft(tiny_base(tmp, data, qwen3=True), data, tmp / "sft_q", args.sft_steps, "tiny-qwen3 (Qwen3 151k)")
        grpo = bench_grpo(sft, data, tmp / "grpo", args.grpo_steps)
        bench_agent(grpo, args.per_cell, tmp / "eval")


if __name__ == "__main__":
    main()
