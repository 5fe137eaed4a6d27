"""Build configuration and presets (``paper`` mirrors Manip-Cognition-1.6M, ``smoke`` is tiny).

The config travels as strict versioned JSON (it is stored in the manifest and the dataset card);
a resumed build must have exactly the same config.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from robosr.data.augment import AugmentConfig
from robosr.data.decompose import MixConfig
from robosr.data.records import TaskType
from robosr.data.sources.base import source_from_json, source_to_json
from robosr.errors import ConfigError, SchemaError, VersionError
from robosr.schema.jsonio import _check_keys

CONFIG_FORMAT = "robosr.data_build"
CONFIG_VERSION = 1
MAX_SAMPLES = 1_000_000_000  # far above the paper's 1.6M; a typo'd size fails fast instead of running for days

# Manip-Cognition-1.6M: 15k scene abstraction, 1.285M action planning, 0.3M goal interpretation.
PAPER_COUNTS = {TaskType.SCENE_TO_TEXT: 7_500, TaskType.TEXT_TO_SCENE: 7_500, TaskType.NEXT_ACTION: 585_000,
                TaskType.FORWARD: 400_000, TaskType.INVERSE: 300_000, TaskType.GOAL_INTERP: 300_000}


@dataclass(frozen=True, slots=True)
class BuildConfig:
    samples: int
    mix: tuple[tuple[str, float], ...]  # task type -> share of samples
    sources: tuple[tuple[Any, float], ...]  # (source config, share of units)
    seed: int = 0
    preset: str = "custom"
    samples_per_unit: int = 200
    holdout_families: tuple[str, ...] = ("swap_contents", "nested_containers")
    split_ratios: tuple[float, float, float] = (0.9, 0.05, 0.05)
    shard_rows: int = 20_000  # rows per chunk of units; a chunk is one shard per split (train ~90% of it)
    max_units: int = 0  # 0: 4x the expected number of units
    sampling: MixConfig = field(default_factory=MixConfig)

    def targets(self) -> dict[TaskType, int]:
        """Exact per-type sample counts (largest-remainder rounding of the shares)."""
        total = sum(s for _, s in self.mix)
        if total <= 0:
            raise ConfigError("mix shares must sum to a positive number")
        raw = {TaskType(t): self.samples * s / total for t, s in self.mix}
        out = {t: int(v) for t, v in raw.items()}
        rest = self.samples - sum(out.values())
        for t in sorted(raw, key=lambda t: raw[t] - out[t], reverse=True)[:rest]:
            out[t] += 1
        return out

    def validate(self) -> None:
        if not 0 < self.samples <= MAX_SAMPLES:
            raise ConfigError(f"samples must be in 1..{MAX_SAMPLES:_} (one build), got {self.samples}")
        for t, s in self.mix:
            if t not in {x.value for x in TaskType}:
                raise ConfigError(f"mix names unknown task type {t!r}; known: {[x.value for x in TaskType]}")
            if not math.isfinite(s) or s < 0:
                raise ConfigError(f"mix share of {t!r} must be a finite number >= 0, got {s}")
        if sum(s for _, s in self.mix) <= 0:
            raise ConfigError("mix shares must sum to a positive number")
        if len({t for t, _ in self.mix}) != len(self.mix):
            raise ConfigError(f"mix names a task type twice: {[t for t, _ in self.mix]}")
        if not self.sources:
            raise ConfigError("a build needs at least one source")
        for c, w in self.sources:
            if not math.isfinite(w) or w < 0:
                raise ConfigError(f"share of source {type(c).name!r} must be a finite number >= 0, got {w}")
        if sum(w for _, w in self.sources) <= 0:
            raise ConfigError("source shares must sum to a positive number")
        if len(self.split_ratios) != 3 or not all(math.isfinite(r) and r >= 0 for r in self.split_ratios) \
                or abs(sum(self.split_ratios) - 1.0) > 1e-6:
            raise ConfigError(f"split_ratios must be three non-negative shares summing to 1, got {self.split_ratios}")
        if self.shard_rows <= 0 or self.samples_per_unit <= 0:
            raise ConfigError("shard_rows and samples_per_unit must be positive")

    def to_json(self) -> dict[str, Any]:
        return {
            "format": CONFIG_FORMAT, "version": CONFIG_VERSION, "samples": self.samples, "seed": self.seed,
            "preset": self.preset, "mix": [list(m) for m in self.mix],
            "sources": [[source_to_json(c), w] for c, w in self.sources],
            "samples_per_unit": self.samples_per_unit, "holdout_families": list(self.holdout_families),
            "split_ratios": list(self.split_ratios), "shard_rows": self.shard_rows, "max_units": self.max_units,
            "sampling": dataclasses.asdict(self.sampling),
        }

    @classmethod
    def from_json(cls, doc: Any) -> BuildConfig:
        keys = {"format", "version", "samples", "seed", "preset", "mix", "sources", "samples_per_unit",
                "holdout_families", "split_ratios", "shard_rows", "max_units", "sampling"}
        d = _check_keys(doc, "$", keys)
        if d["format"] != CONFIG_FORMAT:
            raise SchemaError(f"expected format {CONFIG_FORMAT!r}, got {d['format']!r}", path="$.format")
        if d["version"] != CONFIG_VERSION:
            raise VersionError(f"unsupported build config version {d['version']!r}", path="$.version")
        samp = dict(d["sampling"])
        aug = AugmentConfig(**samp.pop("augment"))
        return cls(
            samples=int(d["samples"]), seed=int(d["seed"]), preset=str(d["preset"]),
            mix=tuple((str(t), float(s)) for t, s in d["mix"]),
            sources=tuple((source_from_json(c), float(w)) for c, w in d["sources"]),
            samples_per_unit=int(d["samples_per_unit"]), holdout_families=tuple(d["holdout_families"]),
            split_ratios=tuple(float(x) for x in d["split_ratios"]),  # type: ignore[arg-type]
            shard_rows=int(d["shard_rows"]), max_units=int(d["max_units"]),
            sampling=MixConfig(augment=aug, **samp),
        )


FT_SAMPLES_PER_TRAJECTORY = 24
FT_MIX = {TaskType.SCENE_TO_TEXT: 0.05, TaskType.TEXT_TO_SCENE: 0.05, TaskType.NEXT_ACTION: 0.4,
          TaskType.FORWARD: 0.2, TaskType.INVERSE: 0.1, TaskType.GOAL_INTERP: 0.2}


def ft_preset(per_cell: int = 12, *, seed: int = 0, task_seed: int | None = None) -> BuildConfig:
    """In-domain post-training data: ``per_cell`` (k) planner trajectories of procedurally generated
    tasks per GSR cell (never the evaluation configs), each decomposed into every sample type; all
    rows are ``train`` (the evaluation is the benchmark itself)."""
    from robosr.data.sources.gsr_cells import DEFAULT_TASK_SEED, GsrCellsConfig

    units = 9 * per_cell
    src = GsrCellsConfig(per_cell=per_cell, task_seed=DEFAULT_TASK_SEED if task_seed is None else task_seed)
    return BuildConfig(samples=units * FT_SAMPLES_PER_TRAJECTORY, mix=tuple((t.value, s) for t, s in FT_MIX.items()),
                       sources=((src, 1.0),), seed=seed, preset=f"ft{per_cell}",
                       samples_per_unit=FT_SAMPLES_PER_TRAJECTORY, holdout_families=(), split_ratios=(1.0, 0.0, 0.0),
                       shard_rows=5_000, max_units=units)


def preset(name: str, *, samples: int | None = None, seed: int = 0, sources: tuple[tuple[Any, float], ...] = (),
           per_cell: int = 12) -> BuildConfig:
    """``paper``: 1.6M samples in the paper's proportions; ``smoke``: a few hundred rows in seconds;
    ``ft``: k = ``per_cell`` in-domain trajectories per GSR cell (:func:`ft_preset`)."""
    from robosr.data.sources.procedural import ProceduralConfig

    if name == "ft":
        cfg = ft_preset(per_cell, seed=seed)
        if sources:
            raise ConfigError("the ft preset has its own source (gsr_cells); extra sources are not mixed in")
        return cfg if samples is None else dataclasses.replace(cfg, samples=samples)

    srcs = sources or ((ProceduralConfig(), 1.0),)
    if name == "paper":
        return BuildConfig(samples=sum(PAPER_COUNTS.values()) if samples is None else samples,
                           mix=tuple((t.value, float(n)) for t, n in PAPER_COUNTS.items()), sources=srcs, seed=seed,
                           preset="paper")
    if name == "smoke":
        mix = {TaskType.SCENE_TO_TEXT: 0.05, TaskType.TEXT_TO_SCENE: 0.05, TaskType.NEXT_ACTION: 0.35,
               TaskType.FORWARD: 0.2, TaskType.INVERSE: 0.15, TaskType.GOAL_INTERP: 0.2}
        return BuildConfig(samples=400 if samples is None else samples, mix=tuple((t.value, s) for t, s in mix.items()), sources=srcs,
                           seed=seed, preset="smoke", samples_per_unit=16, shard_rows=150,
                           holdout_families=("swap_contents", "nested_containers"))
    raise ConfigError(f"unknown preset {name!r}; expected 'paper', 'smoke' or 'ft'")
