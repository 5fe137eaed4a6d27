"""The build pipeline: work units -> rows -> dedup/splits/quotas -> per-split shards, resumable.

Units are grouped into fixed chunks (``ceil(shard_rows / samples_per_unit)`` units each, so a chunk
never depends on the worker count).  A chunk is generated, *decided* (dedup, quotas and the split of
each unit, in strict unit order, from 64-bit keys only) and written as one shard per split.  With
``--workers N`` each worker process generates its chunk, sends the light per-row keys to the parent,
gets the decisions back and writes its own shards; the parent only decides and merges manifests.

Determinism: unit ``i`` draws everything from ``Random(f"{seed}:{i}")`` and decisions consume units
in index order, so the dataset is byte-identical for a seed whatever the number of workers or the
engine.  The manifest (``.robosr/manifest.json``, written atomically after each chunk) records every
shard's rows and sha256; a rerun checks them, rebuilds damaged chunks and continues after the last.
"""

from __future__ import annotations

import hashlib
import json
import random
import resource
import time
from collections.abc import Callable, Generator
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

from robosr.data.config import BuildConfig
from robosr.data.decompose import UnitSampler
from robosr.data.records import SPLITS, Dynamics, Row, TaskType
from robosr.data.shards import DATA_DIR, STATE_DIR, file_damage, read_keys, write_keys, write_split_shard
from robosr.errors import ConfigError, DataError, RobosrError
from robosr.fsio import atomic_write_json
from robosr.provenance import provenance

MANIFEST_FORMAT = "robosr.dataset_manifest"
MANIFEST_VERSION = 2
MANIFEST = f"{STATE_DIR}/manifest.json"


class Engine(StrEnum):
    LOCAL = "local"
    RAY = "ray"


@dataclass(frozen=True, slots=True)
class BuildSummary:
    out: Path
    rows: int
    rows_built: int  # rows written by this invocation (not the resumed ones)
    units: int
    shards: int
    seconds: float  # wall time of this invocation
    cpu_seconds: float  # this process plus its worker processes (Ray workers are not counted)
    resumed_chunks: int
    repaired_chunks: int
    counts: dict[str, int]
    dropped: dict[str, int]


# -- work units (run in worker processes) ----------------------------------------------------------------
_WORKER: dict[str, Any] = {}


def init_worker(config_json: dict[str, Any]) -> None:
    if _WORKER.get("json") == config_json:
        return
    cfg = BuildConfig.from_json(config_json)
    _WORKER.update(json=config_json, cfg=cfg, sources=[(c.build(), w) for c, w in cfg.sources])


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
    """All rows of work unit ``index`` (call :func:`init_worker` first in this process)."""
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
    make: Any = UnitSampler
    if eps[0][0].dynamics is Dynamics.DOMAIN:  # a declarative domain's rules label (and re-check) its rows
        from robosr.data.domain import DomainUnitSampler

        make = DomainUnitSampler
    sampler = make(f"{src.name[:4]}{index:07d}", [e for e, _ in eps], [tr for _, tr in eps], rng, cfg.sampling)
    rows: list[Row] = sampler.fill(quotas)
    return rows


@dataclass(frozen=True, slots=True)
class UnitMeta:
    """What the decisions need from a unit: no prompts, only keys and types."""

    family: str
    scene_key: str
    heldout: bool
    keys: tuple[int, ...]
    types: tuple[str, ...]


def unit_meta(rows: list[Row], holdout: tuple[str, ...]) -> UnitMeta | None:
    if not rows:
        return None
    fam = rows[0]["family"]
    held = fam in holdout or any(r["heldout"] != "none" for r in rows)
    key = json.loads(rows[0]["meta"])["scene_key"]
    return UnitMeta(fam, key, held, tuple(r["_key"] for r in rows), tuple(r["task_type"] for r in rows))


def check_sources(cfg: BuildConfig) -> None:
    """Build the sources here (before any output is written): a bad path or file is one clear error."""
    try:
        init_worker(cfg.to_json())
    except RobosrError:
        raise
    except (OSError, ValueError, TypeError, KeyError, RecursionError) as exc:
        names = [type(c).name for c, _ in cfg.sources]
        raise ConfigError(f"sources {names}: cannot be opened ({type(exc).__name__}: {exc})") from None


def _unit_rows(i: int) -> list[Row]:
    try:
        return run_unit(i)
    except RobosrError:
        raise
    except (OSError, ValueError, TypeError, KeyError, RecursionError) as exc:  # e.g. a binary file in a source
        src = _source_for(_WORKER["cfg"], _WORKER["sources"], i)
        raise DataError(f"work unit {i} (source {src.name!r}): {type(exc).__name__}: {exc}") from None


def generate_chunk(lo: int, hi: int) -> tuple[list[list[Row]], list[UnitMeta | None]]:
    cfg: BuildConfig = _WORKER["cfg"]
    rows = [_unit_rows(i) for i in range(lo, hi)]
    return rows, [unit_meta(r, cfg.holdout_families) for r in rows]


@dataclass(frozen=True, slots=True)
class ChunkPlan:
    index: int
    lo: int
    stop: int  # units [lo, stop) were consumed
    final: bool
    decisions: tuple[tuple[str, bytes], ...]  # per consumed unit: split, bitmask of the accepted rows (compact)
    counts: dict[str, int]
    dropped: dict[str, int]
    scenes: dict[str, str]


def write_chunk(out: Path, cfg: BuildConfig, plan: ChunkPlan, unit_rows: list[list[Row]], jsonl: bool
                ) -> dict[str, Any]:
    """Write a decided chunk: one shard per split that has rows, and its dedup keys; its manifest entry."""
    by_split: dict[str, list[Row]] = {s: [] for s in SPLITS}
    keys: list[int] = []
    for (split, mask), rows in zip(plan.decisions, unit_rows):
        for i in (i for i in range(len(rows)) if mask[i >> 3] >> (i & 7) & 1):
            r = rows[i]
            r["split"] = split
            if r["family"] in cfg.holdout_families:
                r["heldout"] = "family"
            by_split[split].append(r)
            keys.append(r["_key"])
    files = [write_split_shard(out, s, plan.index, rows, jsonl=jsonl) for s, rows in by_split.items() if rows]
    return {"index": plan.index, "units": [plan.lo, plan.stop], "final": plan.final, "files": files,
            "keys": write_keys(out, plan.index, keys), "counts": plan.counts, "dropped": plan.dropped,
            "scenes": plan.scenes}


# -- the decisions ---------------------------------------------------------------------------------------
class Merger:
    """Dedup keys, per-type counts and scene -> split, advanced one unit at a time in index order."""

    def __init__(self, cfg: BuildConfig) -> None:
        self.cfg = cfg
        self.targets = {t.value: n for t, n in cfg.targets().items()}
        self.counts = dict.fromkeys(self.targets, 0)
        self.keys: set[int] = set()
        self.scenes: dict[str, str] = {}
        self.dropped = {"duplicate": 0, "over_quota": 0, "scene_leak": 0}

    @property
    def done(self) -> bool:
        return all(self.counts[t] >= n for t, n in self.targets.items())

    def split_of(self, key: str, heldout: bool) -> str:
        if heldout:
            return "test"
        h = int.from_bytes(hashlib.blake2b(f"{self.cfg.seed}:split:{key}".encode(), digest_size=8).digest(), "little")
        x = h / 2**64
        tr, va, _ = self.cfg.split_ratios
        return "train" if x < tr else "validation" if x < tr + va else "test"

    def add_unit(self, m: UnitMeta | None) -> tuple[str, bytes]:
        if m is None:
            return "train", b""
        split = self.split_of(m.scene_key, m.heldout)
        prev = self.scenes.get(m.scene_key)
        if prev is not None and prev != split:
            if m.heldout:
                self.dropped["scene_leak"] += len(m.keys)
                return split, bytes((len(m.keys) + 7) // 8)
            split = prev  # the scene already lives in that split: keep it there
        self.scenes[m.scene_key] = split
        taken = bytearray((len(m.keys) + 7) // 8)
        for i, (key, t) in enumerate(zip(m.keys, m.types)):
            if self.counts[t] >= self.targets[t]:
                self.dropped["over_quota"] += 1
                continue
            if key in self.keys:
                self.dropped["duplicate"] += 1
                continue
            self.keys.add(key)
            self.counts[t] += 1
            taken[i >> 3] |= 1 << (i & 7)
        return split, bytes(taken)

    def plan_chunk(self, index: int, lo: int, metas: list[UnitMeta | None], last: bool) -> ChunkPlan:
        counts0, dropped0, scenes0 = dict(self.counts), dict(self.dropped), set(self.scenes)
        decisions = []
        for m in metas:
            if self.done:
                break
            decisions.append(self.add_unit(m))
        return ChunkPlan(index, lo, lo + len(decisions), self.done or last, tuple(decisions),
                         {t: n - counts0[t] for t, n in self.counts.items()},
                         {k: n - dropped0.get(k, 0) for k, n in self.dropped.items()},
                         {k: v for k, v in self.scenes.items() if k not in scenes0})

    def restore(self, entry: dict[str, Any], keys: Any) -> None:
        self.keys.update(keys)
        self.scenes.update(entry["scenes"])
        for t, n in entry["counts"].items():
            self.counts[t] += n
        for k, n in entry["dropped"].items():
            self.dropped[k] = self.dropped.get(k, 0) + n


# -- the build -------------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class BuildPlan:
    cfg: BuildConfig
    config_json: dict[str, Any]
    out: Path
    jsonl: bool
    chunk_units: int
    max_units: int

    @property
    def n_chunks(self) -> int:
        return -(-self.max_units // self.chunk_units)

    def bounds(self, c: int) -> tuple[int, int]:
        return c * self.chunk_units, min(self.max_units, (c + 1) * self.chunk_units)


def build_chunk_here(bp: BuildPlan, merger: Merger, c: int) -> dict[str, Any]:
    """Generate, decide and write chunk ``c`` in this process."""
    init_worker(bp.config_json)
    lo, hi = bp.bounds(c)
    rows, metas = generate_chunk(lo, hi)
    plan = merger.plan_chunk(c, lo, metas, c == bp.n_chunks - 1)
    return write_chunk(bp.out, bp.cfg, plan, rows, bp.jsonl)


def _inline(bp: BuildPlan, merger: Merger, start: int, workers: int) -> Generator[dict[str, Any], None, None]:
    for c in range(start, bp.n_chunks):
        entry = build_chunk_here(bp, merger, c)
        yield entry
        if entry["final"]:
            return


def load_manifest(out: str | Path) -> dict[str, Any] | None:
    """The build manifest, ``None`` if ``out`` has none; :class:`DataError` naming the file if it is bad."""
    out = Path(out)
    if (out / "manifest.json").is_file() and not (out / MANIFEST).exists():
        raise DataError(f"{out} was built by an older robosr (one split column, manifest.json beside the data); "
                        "rebuild it into a new --out directory")
    p = out / MANIFEST
    if not p.exists():
        return None
    try:
        doc = json.loads(p.read_bytes().decode("utf-8"))
    except (OSError, ValueError, RecursionError) as exc:
        raise DataError(f"{p}: not a readable manifest ({type(exc).__name__}: {exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != MANIFEST_FORMAT:
        raise DataError(f"{p}: not a robosr dataset manifest (format {MANIFEST_FORMAT!r} expected)")
    if doc.get("version") != MANIFEST_VERSION:
        raise DataError(f"{p}: manifest version {doc.get('version')!r}; this robosr reads version {MANIFEST_VERSION}")
    need = {"config": dict, "chunks": list, "complete": bool, "counts": dict, "dropped": dict}
    for k, typ in need.items():
        if not isinstance(doc.get(k), typ):
            raise DataError(f"{p}: field {k!r} must be a {typ.__name__}, got {type(doc.get(k)).__name__}")
    for i, e in enumerate(doc["chunks"]):
        ok = isinstance(e, dict) and isinstance(e.get("files"), list) and isinstance(e.get("keys"), dict) and all(
            isinstance(f, dict) and isinstance(f.get("file"), str) and isinstance(f.get("sha256"), str)
            and isinstance(f.get("rows"), int) and isinstance(f.get("stats"), dict) for f in e["files"])
        if not ok or not all(isinstance(e.get(k), t) for k, t in
                             (("units", list), ("counts", dict), ("dropped", dict), ("scenes", dict))):
            raise DataError(f"{p}: chunks[{i}] is malformed (files/keys/units/counts/dropped/scenes expected)")
    return doc


def manifest_files(doc: dict[str, Any]) -> list[dict[str, Any]]:
    return [f for e in doc["chunks"] for f in e["files"]]


def chunk_damage(out: Path, entry: dict[str, Any]) -> list[str]:
    """What no longer matches the manifest in a chunk's shards and keys (empty: intact)."""
    return [d for d in (file_damage(out, f) for f in [*entry["files"], entry["keys"]]) if d]


def _prepare_out(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise DataError(f"--out {out} is a file; give a directory")
    if out.is_dir() and not (out / MANIFEST).exists() and not (out / "manifest.json").exists() \
            and any(out.iterdir()):
        raise DataError(f"--out {out} is not empty and holds no robosr build; use a new or empty directory")
    try:
        (out / STATE_DIR).mkdir(parents=True, exist_ok=True)
        probe = out / STATE_DIR / ".write-probe"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise DataError(f"--out {out} is not writable ({exc.strerror or exc})") from None


def _cpu_seconds() -> float:
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def _cleanup(out: Path, chunks: list[dict[str, Any]]) -> None:
    """Remove shards and temporary files no manifest entry lists (e.g. written ahead by a killed build)."""
    listed = {f["file"] for e in chunks for f in e["files"]} | {e["keys"]["file"] for e in chunks}
    for folder in (out / DATA_DIR, out / STATE_DIR / "keys"):
        for f in folder.glob("*") if folder.is_dir() else ():
            rel = f.relative_to(out).as_posix()
            if f.is_file() and rel not in listed and (f.suffix in (".parquet", ".keys", ".tmp")):
                f.unlink()


def build(cfg: BuildConfig, out: str | Path, *, workers: int = 1, engine: Engine | str = Engine.LOCAL,
          jsonl: bool = False, progress: Callable[[int, int], None] | None = None) -> BuildSummary:
    """Build (or resume, repairing damaged chunks) the dataset of ``cfg`` under ``out``."""
    from robosr.data.card import render_card
    from robosr.data.shards import merge_stats, require_pyarrow
    from robosr.data.workers import local_chunks, ray_chunks

    require_pyarrow()
    cfg.validate()
    if workers < 1:
        raise ConfigError(f"workers must be >= 1, got {workers}")
    try:
        engine = Engine(engine)
    except ValueError:
        raise ConfigError(f"unknown engine {engine!r}; expected one of {[e.value for e in Engine]}") from None
    out = Path(out)
    manifest = load_manifest(out) if out.is_dir() else None
    check_sources(cfg)
    _prepare_out(out)
    t0, cpu0 = time.perf_counter(), _cpu_seconds()
    max_units = cfg.max_units or 4 * max(1, cfg.samples // cfg.samples_per_unit) + 64
    bp = BuildPlan(cfg, cfg.to_json(), out, jsonl, max(1, -(-cfg.shard_rows // cfg.samples_per_unit)), max_units)
    merger = Merger(cfg)
    chunks: list[dict[str, Any]] = []
    repaired = 0
    if manifest is not None:
        if manifest["config"] != json.loads(json.dumps(bp.config_json)) or manifest.get("chunk_units") != bp.chunk_units:
            raise ConfigError(f"{out} holds a build with a different config; use a new --out directory")
        for entry in manifest["chunks"]:
            if chunk_damage(out, entry):
                entry = build_chunk_here(bp, merger, int(entry["index"]))
                repaired += 1
            else:
                merger.restore(entry, read_keys(out, entry["keys"]))
            chunks.append(entry)
    resumed = len(chunks) - repaired
    rows_before = sum(merger.counts.values())

    def write_manifest(complete: bool) -> None:
        units = chunks[-1]["units"][1] if chunks else 0
        atomic_write_json(out / MANIFEST, {
            "format": MANIFEST_FORMAT, "version": MANIFEST_VERSION, "config": bp.config_json,
            "chunk_units": bp.chunk_units, "chunks": chunks, "next_unit": units, "complete": complete,
            "counts": merger.counts, "dropped": merger.dropped, "provenance": provenance()}, indent=None)

    if not (chunks and chunks[-1]["final"]):
        runner = ray_chunks if engine is Engine.RAY else local_chunks if workers > 1 else _inline
        entries = runner(bp, merger, len(chunks), workers)
        try:
            for entry in entries:
                chunks.append(entry)
                write_manifest(False)
                if progress is not None:
                    progress(sum(merger.counts.values()), cfg.samples)
        finally:
            entries.close()  # stop the workers now, also when interrupted (not when the traceback is freed)
    if not merger.done:
        merger.dropped["unfilled"] = sum(max(0, merger.targets[t] - n) for t, n in merger.counts.items())
    _cleanup(out, chunks)
    write_manifest(True)
    secs, cpu = time.perf_counter() - t0, _cpu_seconds() - cpu0
    rows = sum(merger.counts.values())
    files = [f for e in chunks for f in e["files"]]
    units = int(chunks[-1]["units"][1]) if chunks else 0
    extra = {"rows": rows, "units": units, "shards": len(files),
             "dropped": merger.dropped, "seconds_last_run": round(secs, 1), "cpu_seconds_last_run": round(cpu, 1),
             "workers": workers, "engine": engine.value}
    from robosr.fsio import atomic_write_text

    atomic_write_text(out / "README.md", render_card(bp.config_json, merge_stats(files), extra,
                                                     sorted({f["split"] for f in files})))
    return BuildSummary(out, rows, rows - rows_before, units, len(files), secs, cpu, resumed, repaired,
                        dict(merger.counts), dict(merger.dropped))
