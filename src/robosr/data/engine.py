"""The build pipeline: work units -> rows -> dedup/splits/quotas -> shards, resumable.

Determinism: unit ``i`` draws everything from ``Random(f"{seed}:{i}")`` and the merge consumes
units strictly in index order, so the dataset is byte-identical for a seed whatever the number
of workers or the engine (local processes or Ray tasks).  Memory stays bounded: only the current
shard's rows and the 64-bit dedup keys are held.  A manifest of finished shards (written
atomically after each shard) lets a rerun continue after the last finished shard.
"""

from __future__ import annotations

import hashlib
import json
import random
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

from robosr.data.config import BuildConfig
from robosr.data.decompose import UnitSampler
from robosr.data.records import Row, TaskType
from robosr.data.shards import merge_stats, read_keys, render_card, write_shard
from robosr.errors import ConfigError, DataError
from robosr.fsio import atomic_write_json, atomic_write_text
from robosr.provenance import provenance

MANIFEST_FORMAT = "robosr.dataset_manifest"
MANIFEST_VERSION = 1


class Engine(StrEnum):
    LOCAL = "local"
    RAY = "ray"


@dataclass(frozen=True, slots=True)
class BuildSummary:
    out: Path
    rows: int
    units: int
    shards: int
    seconds: float
    resumed_shards: int
    counts: dict[str, int]
    dropped: dict[str, int]


# -- work units (run in worker processes) ----------------------------------------------------------------
_WORKER: dict[str, Any] = {}


def _init_worker(config_json: dict[str, Any]) -> None:
    cfg = BuildConfig.from_json(config_json)
    _WORKER["cfg"] = cfg
    _WORKER["sources"] = [(c.build(), w) for c, w in cfg.sources]


def _source_for(cfg: BuildConfig, sources: list[tuple[Any, float]], index: int) -> Any:
    total = sum(w for _, w in sources)
    h = int.from_bytes(hashlib.blake2b(f"{cfg.seed}:src:{index}".encode(), digest_size=8).digest(), "little")
    x = (h / 2**64) * total
    for src, w in sources:
        if x < w:
            return src
        x -= w
    return sources[-1][0]


def run_unit(index: int) -> list[Row]:
    """All rows of work unit ``index`` (call :func:`_init_worker` first in this process)."""
    cfg: BuildConfig = _WORKER["cfg"]
    rng = random.Random(f"{cfg.seed}:{index}")
    src = _source_for(cfg, _WORKER["sources"], index)
    eps = src.unit(index, rng)
    if not eps:
        return []
    quotas: dict[TaskType, int] = {}
    total = sum(s for _, s in cfg.mix)
    for t, share in cfg.mix:
        expect = cfg.samples_per_unit * share / total
        quotas[TaskType(t)] = int(expect) + (rng.random() < expect - int(expect))
    allowed = eps[0][0].meta.get("task_types")
    if allowed is not None:  # a source that yields only some sample types (e.g. no goals)
        quotas = {t: n for t, n in quotas.items() if t.value in allowed}
    sampler = UnitSampler(f"{src.name[:4]}{index:07d}", [e for e, _ in eps], [tr for _, tr in eps], rng,
                          cfg.sampling)
    return sampler.fill(quotas)


def _local_results(config_json: dict[str, Any], start: int, stop: int, workers: int) -> Iterator[list[Row]]:
    if workers <= 1:
        _init_worker(config_json)
        for i in range(start, stop):
            yield run_unit(i)
        return
    import multiprocessing as mp

    chunk = 64 * workers  # bounds the results buffered ahead of the merge
    with mp.get_context("fork").Pool(workers, initializer=_init_worker, initargs=(config_json,)) as pool:
        for lo in range(start, stop, chunk):
            yield from pool.imap(run_unit, range(lo, min(stop, lo + chunk)), chunksize=4)


def _ray_results(config_json: dict[str, Any], start: int, stop: int, workers: int) -> Iterator[list[Row]]:
    try:
        import ray
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ConfigError("--engine ray needs the 'ray' extra (pip install 'robosr[ray]')") from exc

    @ray.remote
    def unit_task(cfg: dict[str, Any], lo: int, hi: int) -> list[list[Row]]:
        if _WORKER.get("json") != cfg:
            _init_worker(cfg)
            _WORKER["json"] = cfg
        return [run_unit(i) for i in range(lo, hi)]

    if not ray.is_initialized():
        ray.init(num_cpus=max(1, workers), include_dashboard=False, log_to_driver=False)
    ref = ray.put(config_json)
    step = 16
    window = max(2, 2 * workers)
    pending: list[Any] = []
    lo = start
    while lo < stop or pending:
        while lo < stop and len(pending) < window:
            pending.append(unit_task.remote(ref, lo, min(stop, lo + step)))
            lo += step
        yield from ray.get(pending.pop(0))


# -- the merge -------------------------------------------------------------------------------------------
class _Merger:
    def __init__(self, cfg: BuildConfig, out: Path, jsonl: bool) -> None:
        self.cfg, self.out, self.jsonl = cfg, out, jsonl
        self.targets = {t.value: n for t, n in cfg.targets().items()}
        self.counts = dict.fromkeys(self.targets, 0)
        self.keys: set[int] = set()
        self.scenes: dict[str, str] = {}
        self.shards: list[dict[str, Any]] = []
        self.pending: list[Row] = []
        self.pending_scenes: dict[str, str] = {}
        self.dropped = {"duplicate": 0, "over_quota": 0, "scene_leak": 0}

    @property
    def done(self) -> bool:
        return all(self.counts[t] >= n for t, n in self.targets.items())

    def split_of(self, family: str, key: str) -> str:
        if family in self.cfg.holdout_families:
            return "test"
        h = int.from_bytes(hashlib.blake2b(f"{self.cfg.seed}:split:{key}".encode(), digest_size=8).digest(), "little")
        x = h / 2**64
        tr, va, _ = self.cfg.split_ratios
        return "train" if x < tr else "validation" if x < tr + va else "test"

    def add_unit(self, rows: list[Row]) -> None:
        if not rows:
            return
        meta0 = json.loads(rows[0]["meta"])
        key = meta0["scene_key"]
        split = self.split_of(rows[0]["family"], key)
        prev = self.scenes.get(key) or self.pending_scenes.get(key)
        if prev is not None and prev != split:
            if rows[0]["family"] in self.cfg.holdout_families:
                self.dropped["scene_leak"] += len(rows)
                return
            split = prev  # the scene already lives in that split: keep it there
        self.pending_scenes[key] = split
        for r in rows:
            t = r["task_type"]
            if self.counts[t] >= self.targets[t]:
                self.dropped["over_quota"] += 1
                continue
            if r["_key"] in self.keys:
                self.dropped["duplicate"] += 1
                continue
            self.keys.add(r["_key"])
            self.counts[t] += 1
            r["split"] = split
            self.pending.append(r)

    def flush(self, next_unit: int, complete: bool) -> None:
        if self.pending:
            entry = write_shard(self.out, len(self.shards), self.pending, jsonl=self.jsonl)
            entry["next_unit"] = next_unit
            entry["scenes"] = self.pending_scenes
            self.shards.append(entry)
            self.scenes.update(self.pending_scenes)
        self.pending, self.pending_scenes = [], {}
        self.write_manifest(next_unit, complete)

    def write_manifest(self, next_unit: int, complete: bool) -> None:
        atomic_write_json(self.out / "manifest.json", {
            "format": MANIFEST_FORMAT, "version": MANIFEST_VERSION, "config": self.cfg.to_json(),
            "shards": self.shards, "next_unit": next_unit, "complete": complete, "counts": self.counts,
            "dropped": self.dropped, "provenance": provenance(),
        }, indent=None)

    def resume(self, manifest: dict[str, Any]) -> int:
        self.shards = list(manifest["shards"])
        for e in self.shards:
            self.keys.update(read_keys(self.out, e))
            self.scenes.update(e["scenes"])
            for t, n in e["stats"]["counts"]["task_type"].items():
                self.counts[t] += n
        self.dropped = dict(manifest.get("dropped", self.dropped))
        return int(self.shards[-1]["next_unit"]) if self.shards else 0


def load_manifest(out: Path) -> dict[str, Any] | None:
    p = out / "manifest.json"
    if not p.exists():
        return None
    doc = json.loads(p.read_text(encoding="utf-8"))
    if not isinstance(doc, dict) or doc.get("format") != MANIFEST_FORMAT or doc.get("version") != MANIFEST_VERSION:
        raise DataError(f"{p} is not a robosr dataset manifest (version {MANIFEST_VERSION})")
    return doc


def build(cfg: BuildConfig, out: str | Path, *, workers: int = 1, engine: Engine | str = Engine.LOCAL,
          jsonl: bool = False, progress: Callable[[int, int], None] | None = None) -> BuildSummary:
    """Build (or resume) the dataset of ``cfg`` under ``out``."""
    from robosr.extras import require

    require("data", "building a dataset", ("pyarrow",))
    cfg.validate()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    merger = _Merger(cfg, out, jsonl)
    start = 0
    resumed = 0
    manifest = load_manifest(out)
    if manifest is not None:
        if manifest["config"] != json.loads(json.dumps(cfg.to_json())):
            raise ConfigError(f"{out} holds a build with a different config; use a new --out directory")
        start = merger.resume(manifest)
        resumed = len(merger.shards)
        if manifest["complete"]:
            return BuildSummary(out, sum(merger.counts.values()), start, resumed, 0.0, resumed, merger.counts,
                                merger.dropped)
    max_units = cfg.max_units or 4 * max(1, cfg.samples // cfg.samples_per_unit) + 64
    engine = Engine(engine)
    unit = start
    runner = _ray_results if engine is Engine.RAY else _local_results
    results = runner(cfg.to_json(), start, max_units, workers)
    try:
        for rows in results:
            if merger.done:
                break
            merger.add_unit(rows)
            unit += 1
            if len(merger.pending) >= cfg.shard_rows:
                merger.flush(unit, False)
            if progress is not None:
                progress(sum(merger.counts.values()), cfg.samples)
    finally:
        close = getattr(results, "close", None)
        if close is not None:
            close()
    merger.flush(unit, True)
    if not merger.done:
        short = {t: merger.targets[t] - n for t, n in merger.counts.items() if n < merger.targets[t]}
        merger.dropped["unfilled"] = sum(short.values())
        merger.write_manifest(unit, True)
    secs = time.perf_counter() - t0
    extra = {"rows": sum(merger.counts.values()), "units": unit, "shards": len(merger.shards),
             "dropped": merger.dropped, "seconds_last_run": round(secs, 1), "workers": workers, "engine": engine.value}
    atomic_write_text(out / "README.md", render_card(cfg.to_json(), merge_stats(merger.shards), extra))
    return BuildSummary(out, sum(merger.counts.values()), unit, len(merger.shards), secs, resumed, merger.counts,
                        merger.dropped)
