"""What SFT and GRPO share: trainer arguments from a recipe, run reports, dry runs.

Every trl/transformers default that differs from the recipe is passed
explicitly (max length, learning rate, warm-up, generations, KL beta ...), so a
library upgrade cannot silently change an experiment.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any

from robosr.errors import ConfigError, DataError
from robosr.training.config import BatchPlan, DataSpec, Recipe, batch_plan, recipe_to_dict, resolve_world_size
from robosr.training.models import resolve_local

REPORT_FORMAT = "robosr.train_report"
REPORT_VERSION = 1


class RunKind(StrEnum):
    TRAINED = "trained"
    DRY_RUN = "dry_run"


@dataclass(frozen=True, slots=True)
class TrainReport:
    """What a stage did; ``losses`` are the logged training losses in order."""

    stage: str
    kind: RunKind
    output_dir: str
    final_dir: str
    batch: BatchPlan
    rows: int
    steps: int = 0
    seconds: float = 0.0
    losses: tuple[float, ...] = ()
    rewards: tuple[float, ...] = ()
    notes: tuple[str, ...] = field(default_factory=tuple)

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d["kind"] = self.kind.value
        d["losses"], d["rewards"], d["notes"] = list(self.losses), list(self.rewards), list(self.notes)
        return {"format": REPORT_FORMAT, "version": REPORT_VERSION, **d}


def common_args(recipe: Recipe, plan: BatchPlan, *, use_cpu: bool | None = None) -> dict[str, Any]:
    """TrainingArguments fields shared by SFTConfig and GRPOConfig (transformers 5 names)."""
    t = recipe.train
    report_to = list(t.report_to) or "none"
    return {
        "output_dir": t.output_dir,
        "num_train_epochs": t.epochs,
        "max_steps": t.max_steps,
        "learning_rate": t.learning_rate,
        "lr_scheduler_type": t.lr_scheduler,
        "warmup_steps": t.warmup_ratio,  # transformers 5: a float < 1 is a ratio (warmup_ratio is gone)
        "optim": t.optimizer,
        "weight_decay": t.weight_decay,
        "max_grad_norm": t.max_grad_norm,
        "per_device_train_batch_size": plan.per_device,
        "gradient_accumulation_steps": plan.grad_accum,
        "bf16": t.bf16,
        _checkpointing_field(): t.gradient_checkpointing,
        "seed": t.seed,
        "logging_steps": t.logging_steps,
        "save_strategy": "steps",
        "save_steps": t.save_steps,
        "save_total_limit": t.save_total_limit,
        "report_to": report_to,
        "use_cpu": t.use_cpu if use_cpu is None else use_cpu,
        "dataloader_num_workers": 0,
        "remove_unused_columns": False,
    }


def _checkpointing_field() -> str:
    """transformers 5 renames gradient_checkpointing to activation_checkpointing (old name deprecated)."""
    import dataclasses

    from transformers import TrainingArguments

    names = {f.name for f in dataclasses.fields(TrainingArguments)}
    return "activation_checkpointing" if "activation_checkpointing" in names else "gradient_checkpointing"


def plan_for(recipe: Recipe, world_size: int | None) -> BatchPlan:
    return batch_plan(recipe.train, resolve_world_size(recipe.train, world_size))


def accelerator_available() -> bool:
    import torch

    return bool(torch.cuda.is_available())


def dry_run_cpu(recipe: Recipe) -> bool:
    """Dry runs on a GPU-less machine build the arguments as if on CPU (bf16 checks need a GPU)."""
    return recipe.train.use_cpu or not accelerator_available()


def check_model_source(recipe: Recipe) -> list[str]:
    notes = [f"report_to: {name} is not installed here" for name in missing_loggers(recipe)]
    m = recipe.model
    if m.path:
        local = Path(resolve_local(m.path))
        if not local.exists():
            raise ConfigError(f"model.path {m.path!r} does not exist")
        if m.gguf_file and not (local / m.gguf_file).is_file():
            raise ConfigError(f"model.gguf_file {m.gguf_file!r} is not in {local}")
        notes.append(f"model: local {local}")
    else:
        notes.append(f"model: hub id {m.id!r} (needs hub access; set model.path for local weights)")
    return notes


_LOGGER_MODULES = {"tensorboard": ("tensorboard", "tensorboardX"), "wandb": ("wandb",)}


def missing_loggers(recipe: Recipe) -> list[str]:
    """Loggers in ``train.report_to`` whose package is not installed (the Trainer would fail late)."""
    import importlib.util

    return [name for name in recipe.train.report_to
            if not any(importlib.util.find_spec(m) is not None for m in _LOGGER_MODULES[name])]


def require_loggers(recipe: Recipe) -> None:
    missing = missing_loggers(recipe)
    if missing:
        raise ConfigError(f"train.report_to names {missing} but the package is not installed "
                          f"(pip install {' '.join(missing)}, or remove it from report_to)")


def parquet_columns(path: str, needed: Sequence[str], spec: DataSpec | None = None, *,
                    only_type: str | None = None) -> int:
    """Check the Parquet schema and count the rows the real run would train on: those of the split and
    task types of ``spec`` (and ``only_type``), reading only those two columns.  No rows is an error
    here, as it is for the run."""
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    from robosr.training.data import resolve_files

    want_split = spec.split if spec is not None else None
    types = set(spec.task_types) if spec is not None and spec.task_types else set()
    if only_type is not None:
        types = types & {only_type} if types else {only_type}
    rows = 0
    for f in resolve_files(path):
        meta = pq.ParquetFile(f)
        names = meta.schema_arrow.names
        missing = [c for c in needed if c not in names]
        if missing:
            raise DataError(f"{f}: missing column(s) {missing}; has {names}")
        if types and "task_type" not in names:
            raise DataError(f"{f}: no task_type column to select task types {sorted(types)}")
        cols = (["split"] if want_split and "split" in names else []) + (["task_type"] if types else [])
        if not cols:
            rows += meta.metadata.num_rows
            continue
        table = pq.read_table(f, columns=cols)
        keep: Any = None
        if "split" in cols:
            keep = pc.equal(table["split"], want_split)
        if "task_type" in cols:
            t = pc.is_in(table["task_type"], value_set=pa.array(sorted(types), type=pa.string()))
            keep = t if keep is None else pc.and_(keep, t)
        rows += int(pc.sum(keep).as_py() or 0)
    if spec is not None and spec.max_rows is not None:
        rows = min(rows, spec.max_rows)
    if spec is not None and rows == 0:
        raise DataError(f"{path}: no rows left for split {want_split!r} and task types {sorted(types) or 'all'} "
                        "(the run would find nothing to train on)")
    return rows


def resume_arg(recipe: Recipe) -> str | bool | None:
    r = recipe.train.resume_from_checkpoint
    if r is None:
        return None
    if r == "latest":
        out = Path(recipe.train.output_dir)
        if not any(out.glob("checkpoint-*")):
            return None  # first launch of a resumable job: nothing to resume yet
        return True
    if not Path(r).is_dir():
        raise ConfigError(f"train.resume_from_checkpoint {r!r} is not a checkpoint directory")
    return r


def logged(history: Sequence[dict[str, Any]], key: str) -> tuple[float, ...]:
    return tuple(float(h[key]) for h in history if key in h and isinstance(h[key], int | float))


def write_run_files(recipe: Recipe, report: TrainReport) -> None:
    from robosr.fsio import atomic_write_json

    out = Path(recipe.train.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "robosr_recipe.json", recipe_to_dict(recipe))
    atomic_write_json(out / "robosr_train_report.json", report.to_json())


def quiet_libraries() -> None:
    """Offline: no hub look-ups (weights are local paths); freed tensor memory stays in the process
    (:func:`robosr.lm.memory.keep_freed_memory`, about 30 % off a CPU step)."""
    from robosr.lm.memory import keep_freed_memory

    keep_freed_memory()
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    os.environ.setdefault("HF_DATASETS_OFFLINE", "1")
    os.environ.setdefault("TOKENIZERS_PARALLELISM", "false")


class Timer:
    def __enter__(self) -> Timer:
        self.t0 = time.perf_counter()
        self.seconds = 0.0
        return self

    def __exit__(self, *exc: object) -> None:
        self.seconds = time.perf_counter() - self.t0


def dumps_report(report: TrainReport) -> str:
    return json.dumps(report.to_json(), indent=2)
