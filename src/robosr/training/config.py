"""Training recipes: typed, frozen dataclasses read strictly from YAML.

A recipe is the whole experiment (model, LoRA, data, optimisation, GRPO and
reward settings) so a run is reproduced from one file.  Unknown keys are
rejected with the dotted key path, because a typo in a recipe (``learning_rat``)
silently training with a default is the most expensive bug in this area.

Batch math: the recipe fixes the *global* batch (``global_batch_size``); the
gradient-accumulation steps are derived from the GPU count at launch time,
``global = per_device * world_size * grad_accum``, so moving from two GPUs to
eight keeps the optimisation identical (fewer accumulation steps) and a
non-divisible combination is an error rather than a silent change.
"""

from __future__ import annotations

import dataclasses
import math
import os
import types
import typing
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any

from robosr.errors import ConfigError

RECIPE_VERSION = 1


class Stage(StrEnum):
    SFT = "sft"
    GRPO = "grpo"


@dataclass(frozen=True, slots=True)
class ModelSpec:
    """Where the base model comes from: ``path`` (local dir) wins over the hub ``id``."""

    id: str = ""
    path: str | None = None
    gguf_file: str | None = None  # a GGUF file inside ``path`` (transformers de-quantises it)
    tokenizer: str | None = None  # tokenizer dir if not the model's
    dtype: str = "bfloat16"  # bfloat16 | float16 | float32
    attn_implementation: str | None = None
    chat_template_kwargs: dict[str, Any] = field(default_factory=lambda: {"enable_thinking": False})

    def source(self) -> str:
        if self.path:
            return self.path
        if self.id:
            return self.id
        raise ConfigError("model: set 'path' (local weights) or 'id' (hub model id)")


@dataclass(frozen=True, slots=True)
class LoraSpec:
    """``enabled: false`` trains every weight (only sensible for a tiny randomly initialised base)."""

    enabled: bool = True
    r: int = 8
    alpha: int = 32
    dropout: float = 0.05
    target_modules: str | list[str] = "all-linear"  # peft's shortcut: every linear layer except the head


@dataclass(frozen=True, slots=True)
class DataSpec:
    """Data-engine Parquet (file, directory or glob); ``task_types`` filters rows (empty = all)."""

    train: str = ""
    eval: str | None = None
    task_types: list[str] = field(default_factory=list)
    split: str = "train"
    max_rows: int | None = None


@dataclass(frozen=True, slots=True)
class TrainSpec:
    output_dir: str = "runs/robosr"
    epochs: float = 1.0
    max_steps: int = -1
    learning_rate: float = 1e-4
    lr_scheduler: str = "cosine"
    warmup_ratio: float = 0.05
    optimizer: str = "adamw_torch"
    weight_decay: float = 0.0
    max_grad_norm: float = 1.0
    per_device_batch_size: int = 4
    global_batch_size: int = 128
    world_size: int | None = None  # None: from the launcher (WORLD_SIZE), else 1
    max_length: int = 2048
    bf16: bool = True
    gradient_checkpointing: bool = True
    seed: int = 0
    logging_steps: int = 10
    save_steps: int = 500
    save_total_limit: int | None = 3
    eval_steps: int | None = None
    report_to: list[str] = field(default_factory=list)  # tensorboard | wandb
    resume_from_checkpoint: str | None = None  # a checkpoint dir, or "latest" (newest in output_dir)
    use_cpu: bool = False


@dataclass(frozen=True, slots=True)
class GrpoSpec:
    """GRPO settings; every value trl would otherwise default is set here on purpose."""

    num_generations: int = 8
    beta: float = 0.04
    max_completion_length: int = 128
    temperature: float = 1.0
    top_p: float = 1.0
    num_iterations: int = 1
    epsilon: float = 0.2
    loss_type: str = "dapo"
    scale_rewards: str = "group"
    use_vllm: bool = False
    vllm_mode: str = "colocate"  # colocate | server
    vllm_gpu_memory_utilization: float = 0.3
    log_completions: bool = False


@dataclass(frozen=True, slots=True)
class RewardSpec:
    """``R = λ1·R_S + λ2·R_G + λ3·R_T (+ λ4·R_progress + λ5·R_format)``; see :mod:`robosr.training.rewards`."""

    lambda_step: float = 1.0
    lambda_grounding: float = 0.5
    lambda_termination: float = 1.0
    lambda_progress: float = 0.0
    alpha: float = 1.0  # R_S penalty for more than one executable primitive
    beta: float = 1.0  # R_T penalty for END with the goal unsatisfied
    lambda_format: float = 0.0  # graded format/grounding shaping: reward variance for weak policies


@dataclass(frozen=True, slots=True)
class Recipe:
    stage: Stage
    model: ModelSpec
    data: DataSpec
    train: TrainSpec
    lora: LoraSpec = field(default_factory=LoraSpec)
    adapter: str | None = None  # GRPO: the SFT adapter to start from
    grpo: GrpoSpec = field(default_factory=GrpoSpec)
    reward: RewardSpec = field(default_factory=RewardSpec)
    name: str = ""
    version: int = RECIPE_VERSION


@dataclass(frozen=True, slots=True)
class BatchPlan:
    per_device: int
    world_size: int
    grad_accum: int
    global_batch: int


def resolve_world_size(spec: TrainSpec, override: int | None = None) -> int:
    if override is not None:
        n = override
    elif spec.world_size is not None:
        n = spec.world_size
    else:
        n = int(os.environ.get("WORLD_SIZE", "1"))
    if n < 1:
        raise ConfigError(f"train.world_size: expected a positive GPU count, got {n}")
    return n


def batch_plan(spec: TrainSpec, world_size: int) -> BatchPlan:
    """Derive gradient accumulation so the global batch stays what the recipe says."""
    per = spec.per_device_batch_size
    if per < 1 or spec.global_batch_size < 1:
        raise ConfigError("train.per_device_batch_size and train.global_batch_size must be positive")
    denom = per * world_size
    if spec.global_batch_size % denom:
        raise ConfigError(
            f"train.global_batch_size={spec.global_batch_size} is not divisible by per_device_batch_size={per} x "
            f"world_size={world_size} = {denom}; change per_device_batch_size or global_batch_size")
    return BatchPlan(per, world_size, spec.global_batch_size // denom, spec.global_batch_size)


# -- strict loading -------------------------------------------------------------------
_SECTIONS: dict[str, type] = {"model": ModelSpec, "data": DataSpec, "train": TrainSpec, "lora": LoraSpec,
                              "grpo": GrpoSpec, "reward": RewardSpec}


def _short(value: Any) -> str:
    """A value for an error message: scalars as written, containers by type (a repr can be gigabytes)."""
    if isinstance(value, list | dict | tuple | set):
        return f"a {type(value).__name__} of {len(value)} item(s)"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _check_value(value: Any, tp: Any, path: str) -> Any:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        errors = []
        for arm in typing.get_args(tp):
            if arm is type(None):
                if value is None:
                    return None
                continue
            try:
                return _check_value(value, arm, path)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(errors[0] if len(errors) == 1 else f"{path}: {value!r} matches none of {tp}")
    if origin is list:
        if not isinstance(value, list):
            raise ConfigError(f"{path}: expected a list, got {_short(value)}")
        (arg,) = typing.get_args(tp)
        return [_check_value(v, arg, f"{path}[{i}]") for i, v in enumerate(value)]
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a mapping, got {_short(value)}")
        return dict(value)
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true/false, got {_short(value)}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path}: expected an integer, got {_short(value)}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{path}: expected a number, got {_short(value)}")
        if not math.isfinite(value):
            raise ConfigError(f"{path}: expected a finite number, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {_short(value)}")
        return value
    if isinstance(tp, type) and issubclass(tp, StrEnum):
        try:
            return tp(value)
        except ValueError:
            raise ConfigError(f"{path}: expected one of {[m.value for m in tp]}, got {value!r}") from None
    raise ConfigError(f"{path}: unsupported field type {tp}")  # pragma: no cover - recipe schema bug


def _section(cls: type, doc: Any, path: str) -> Any:
    if doc is None:
        doc = {}
    if not isinstance(doc, dict):
        raise ConfigError(f"{path}: expected a mapping, got {type(doc).__name__}")
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    for key in doc:
        if key not in names:
            raise ConfigError(f"{path}.{key}: unknown key; expected one of {sorted(names)}")
    kwargs = {k: _check_value(v, hints[k], f"{path}.{k}") for k, v in doc.items()}
    return cls(**kwargs)


def recipe_from_dict(doc: Any, source: str = "<recipe>") -> Recipe:
    if not isinstance(doc, dict):
        raise ConfigError(f"{source}: a recipe is a YAML mapping")
    allowed = {"version", "stage", "name", "adapter", *_SECTIONS}
    for key in doc:
        if key not in allowed:
            raise ConfigError(f"{source}: unknown key {key!r}; expected one of {sorted(allowed)}")
    version = doc.get("version", RECIPE_VERSION)
    if version != RECIPE_VERSION:
        raise ConfigError(f"{source}: recipe version {version!r} is not supported (expected {RECIPE_VERSION})")
    if "stage" not in doc:
        raise ConfigError(f"{source}: missing key 'stage' (sft or grpo)")
    stage = _check_value(doc["stage"], Stage, f"{source}:stage")
    for required in ("model", "data", "train"):
        if required not in doc:
            raise ConfigError(f"{source}: missing section {required!r}")
    sections = {k: _section(cls, doc.get(k), f"{source}:{k}") for k, cls in _SECTIONS.items()}
    adapter = _check_value(doc.get("adapter"), str | None, f"{source}:adapter")
    name = _check_value(doc.get("name", ""), str, f"{source}:name")
    recipe = Recipe(stage=stage, adapter=adapter, name=name, version=version, **sections)
    _validate(recipe, source)
    return recipe


# (section, field, test, what is expected): numeric ranges checked on every recipe
_RANGES: tuple[tuple[str, str, Any, str], ...] = (
    ("train", "epochs", lambda v: v > 0, "> 0"),
    ("train", "max_steps", lambda v: v == -1 or v >= 1, "-1 (use epochs) or >= 1"),
    ("train", "learning_rate", lambda v: v > 0, "> 0"),
    ("train", "warmup_ratio", lambda v: 0.0 <= v < 1.0, "a fraction in [0, 1)"),
    ("train", "weight_decay", lambda v: v >= 0, ">= 0"),
    ("train", "max_grad_norm", lambda v: v > 0, "> 0"),
    ("train", "max_length", lambda v: v >= 1, ">= 1 tokens"),
    ("train", "logging_steps", lambda v: v >= 1, ">= 1"),
    ("train", "save_steps", lambda v: v >= 1, ">= 1"),
    ("train", "save_total_limit", lambda v: v is None or v >= 1, ">= 1 or null"),
    ("train", "eval_steps", lambda v: v is None or v >= 1, ">= 1 or null"),
    ("lora", "r", lambda v: v >= 1, ">= 1 (the LoRA rank)"),
    ("lora", "alpha", lambda v: v > 0, "> 0"),
    ("lora", "dropout", lambda v: 0.0 <= v < 1.0, "a fraction in [0, 1)"),
    ("data", "max_rows", lambda v: v is None or v >= 1, ">= 1 or null"),
    ("grpo", "num_generations", lambda v: v >= 2, ">= 2 (GRPO compares completions of one prompt)"),
    ("grpo", "max_completion_length", lambda v: v >= 1, ">= 1 tokens"),
    ("grpo", "temperature", lambda v: v > 0, "> 0"),
    ("grpo", "top_p", lambda v: 0.0 < v <= 1.0, "in (0, 1]"),
    ("grpo", "num_iterations", lambda v: v >= 1, ">= 1"),
    ("grpo", "beta", lambda v: v >= 0, ">= 0"),
    ("grpo", "epsilon", lambda v: v > 0, "> 0"),
    ("grpo", "vllm_gpu_memory_utilization", lambda v: 0.0 < v <= 1.0, "in (0, 1]"),
)


def _validate(r: Recipe, source: str) -> None:
    t = r.train
    for section, name, ok, want in _RANGES:
        value = getattr(getattr(r, section), name)
        if not ok(value):
            raise ConfigError(f"{source}:{section}.{name}: expected {want}, got {value!r}")
    if r.model.dtype not in ("bfloat16", "float16", "float32"):
        raise ConfigError(f"{source}:model.dtype: expected bfloat16, float16 or float32, got {r.model.dtype!r}")
    bad = sorted(set(t.report_to) - {"tensorboard", "wandb"})
    if bad:
        raise ConfigError(f"{source}:train.report_to: unknown logger(s) {bad}; expected tensorboard and/or wandb")
    if r.stage is Stage.GRPO:
        if t.global_batch_size % r.grpo.num_generations:
            raise ConfigError(
                f"{source}:train.global_batch_size={t.global_batch_size} counts completions and must be a multiple "
                f"of grpo.num_generations={r.grpo.num_generations}")
        if r.grpo.vllm_mode not in ("colocate", "server"):
            raise ConfigError(f"{source}:grpo.vllm_mode: expected colocate or server, got {r.grpo.vllm_mode!r}")


def load_recipe(path: str | Path) -> Recipe:
    from robosr.textio import load_yaml

    p = Path(path)
    if not p.exists():
        raise ConfigError(f"recipe {str(p)!r} does not exist")
    return recipe_from_dict(load_yaml(p, ConfigError), str(p))


def recipe_to_dict(r: Recipe) -> dict[str, Any]:
    """Plain-data form (YAML-able), used to store the resolved recipe next to a run."""
    out: dict[str, Any] = {"version": r.version, "stage": r.stage.value, "name": r.name, "adapter": r.adapter}
    for k in _SECTIONS:
        out[k] = dataclasses.asdict(getattr(r, k))
    return out


def bundled_recipes_dir() -> Path:
    return Path(__file__).with_name("configs")


def bundled_recipe(name: str) -> Path:
    p = bundled_recipes_dir() / (name if name.endswith(".yaml") else f"{name}.yaml")
    if not p.is_file():
        known = sorted(q.stem for q in bundled_recipes_dir().glob("*.yaml"))
        raise ConfigError(f"no bundled recipe {name!r}; known: {known}")
    return p
