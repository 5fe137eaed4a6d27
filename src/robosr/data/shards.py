"""Parquet shards of one split each, their checksums and per-shard statistics.

Layout (Hugging Face native)::

    README.md                      dataset card with YAML front matter (configs -> data_files per split)
    data/train-00000.parquet       one file set per split: train-*, validation-*, test-*
    data/validation-00000.parquet
    data/test-00000.parquet
    .robosr/manifest.json          build state: config, every shard's rows and sha256, resume point
    .robosr/keys/00000.keys        64-bit dedup keys of a chunk (resume rebuilds the dedup set from them)

Shards are written whole and renamed into place, so a crash never leaves half a shard; their
sha256 and row count in the manifest catch damage that happens afterwards.
"""

from __future__ import annotations

import hashlib
import json
import os
from array import array
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from robosr.data.records import COLUMNS, SPLITS, Row
from robosr.errors import ConfigError, DataError
from robosr.fsio import atomic_write_text

BUCKET = 64  # characters per histogram bucket (length statistics)
N_BUCKETS = 256
STATE_DIR = ".robosr"
DATA_DIR = "data"


def require_pyarrow() -> None:
    """One clear line instead of an ImportError traceback on a lean install."""
    try:
        import pyarrow
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        raise ConfigError("the data engine needs pyarrow: pip install 'robosr[data]'") from None


def arrow_schema() -> Any:
    """The dataset's Arrow schema (``messages`` and ``valid_objects`` nested; JSON columns as strings)."""
    import pyarrow as pa

    msg = pa.struct([("role", pa.string()), ("content", pa.string())])
    types: dict[str, Any] = dict.fromkeys(COLUMNS, pa.string())
    types["messages"] = pa.list_(msg)
    types["valid_objects"] = pa.list_(pa.string())
    return pa.schema([(c, types[c]) for c in COLUMNS])


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _write_bytes_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def write_split_shard(out: Path, split: str, index: int, rows: list[Row], *, jsonl: bool) -> dict[str, Any]:
    """Write ``rows`` (all of one split) as ``data/{split}-{index:05d}.parquet``; returns its manifest entry."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    name = f"{split}-{index:05d}"
    data = out / DATA_DIR
    data.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pydict({c: [r[c] for r in rows] for c in COLUMNS}, schema=arrow_schema())
    final = data / f"{name}.parquet"
    tmp = data / f".{name}.parquet.tmp"
    pq.write_table(table, tmp, compression="zstd", row_group_size=10_000)
    digest, size = sha256_file(tmp), tmp.stat().st_size
    os.replace(tmp, final)
    if jsonl:
        text = "".join(json.dumps({c: r[c] for c in COLUMNS}, ensure_ascii=False) + "\n" for r in rows)
        atomic_write_text(out / "jsonl" / f"{name}.jsonl", text)
    return {"split": split, "file": f"{DATA_DIR}/{name}.parquet", "rows": len(rows), "bytes": size,
            "sha256": digest, "stats": shard_stats(rows)}


def write_keys(out: Path, index: int, keys: list[int]) -> dict[str, Any]:
    path = out / STATE_DIR / "keys" / f"{index:05d}.keys"
    path.parent.mkdir(parents=True, exist_ok=True)
    data = array("Q", keys).tobytes()
    _write_bytes_atomic(path, data)
    return {"file": f"{STATE_DIR}/keys/{index:05d}.keys", "rows": len(keys), "sha256": hashlib.sha256(data).hexdigest()}


def read_keys(out: Path, entry: dict[str, Any]) -> array:
    keys = array("Q")
    keys.frombytes((out / entry["file"]).read_bytes())
    return keys


def file_damage(out: Path, entry: dict[str, Any], *, deep: bool = True) -> str | None:
    """Why a listed file no longer matches its manifest entry (``None``: intact).

    ``deep`` also hashes the content; otherwise only existence and size are checked."""
    path = out / entry["file"]
    if not path.is_file():
        return f"{entry['file']} is missing"
    size = path.stat().st_size
    if "bytes" in entry and size != entry["bytes"]:
        return f"{entry['file']} has {size} bytes, the manifest lists {entry['bytes']}"
    if deep and sha256_file(path) != entry["sha256"]:
        return f"{entry['file']} has a different sha256 than the manifest lists"
    return None


def parquet_rows(path: Path) -> int:
    """Row count from the Parquet footer; :class:`DataError` naming the file if it is not readable Parquet."""
    import pyarrow.parquet as pq

    try:
        return int(pq.ParquetFile(path).metadata.num_rows)
    except (OSError, ValueError) as exc:  # pyarrow.ArrowInvalid is a ValueError
        raise DataError(f"{path}: not a readable Parquet file ({type(exc).__name__}: {exc})") from None


def _empty_stats() -> dict[str, Any]:
    return {"counts": {"task_type": {}, "source": {}, "split": {}, "family": {}, "heldout": {}}, "lengths": {}}


def _empty_lengths() -> dict[str, Any]:
    return {"prompt": [0] * N_BUCKETS, "answer": [0] * N_BUCKETS, "sum": [0, 0], "max": [0, 0]}


def shard_stats(rows: list[Row]) -> dict[str, Any]:
    st = _empty_stats()
    counts: dict[str, dict[str, int]] = st["counts"]
    lengths: dict[str, dict[str, Any]] = st["lengths"]
    for r in rows:
        for k, d in counts.items():
            d[r[k]] = d.get(r[k], 0) + 1
        msgs = r["messages"]
        p = sum(len(m["content"]) for m in msgs[:-1])
        a = len(msgs[-1]["content"])
        per = lengths.setdefault(r["task_type"], _empty_lengths())
        per["prompt"][min(p // BUCKET, N_BUCKETS - 1)] += 1
        per["answer"][min(a // BUCKET, N_BUCKETS - 1)] += 1
        per["sum"][0] += p
        per["sum"][1] += a
        per["max"][0] = max(per["max"][0], p)
        per["max"][1] = max(per["max"][1], a)
    return st


def merge_stats(files: list[dict[str, Any]]) -> dict[str, Any]:
    """Sum the statistics of manifest file entries."""
    total = _empty_stats()
    for e in files:
        st = e["stats"]
        for k, d in st["counts"].items():
            tgt = total["counts"].setdefault(k, {})
            for name, n in d.items():
                tgt[name] = tgt.get(name, 0) + n
        for t, per in st["lengths"].items():
            tgt = total["lengths"].setdefault(t, _empty_lengths())
            for key in ("prompt", "answer"):
                tgt[key] = [a + b for a, b in zip(tgt[key], per[key])]
            tgt["sum"] = [a + b for a, b in zip(tgt["sum"], per["sum"])]
            tgt["max"] = [max(a, b) for a, b in zip(tgt["max"], per["max"])]
    return total


def pct(hist: list[int], q: float) -> int:
    n = sum(hist)
    acc = 0
    for i, c in enumerate(hist):
        acc += c
        if acc >= q * n:
            return (i + 1) * BUCKET
    return len(hist) * BUCKET


def split_of_file(path: Path) -> str | None:
    head = path.name.split("-", 1)[0]
    return head if head in SPLITS else None


def shard_files(out: Path, split: str | None = None) -> list[Path]:
    """The Parquet shards under ``out/data`` (of one split, or all), in split then index order."""
    if not out.is_dir():
        raise DataError(f"{out} is not a directory; expected a dataset built by 'robosr data build'")
    files = [f for f in (out / DATA_DIR).glob("*.parquet") if not f.name.startswith(".")]
    order = {s: i for i, s in enumerate(SPLITS)}
    files = [f for f in files if split is None or split_of_file(f) == split]
    return sorted(files, key=lambda f: (order.get(split_of_file(f) or "", 9), f.name))


def iter_rows(out: Path, columns: list[str] | None = None, *, split: str | None = None) -> Iterator[dict[str, Any]]:
    """Rows of a built dataset, shard by shard (bounded memory); unreadable shards raise :class:`DataError`."""
    require_pyarrow()
    import pyarrow.parquet as pq

    files = shard_files(Path(out), split)
    if not files:
        raise DataError(f"no Parquet shards under {Path(out) / DATA_DIR}; build one with 'robosr data build'")
    for f in files:
        try:
            pf = pq.ParquetFile(f)
            batches = pf.iter_batches(batch_size=5_000, columns=columns)
            for batch in batches:
                yield from batch.to_pylist()
        except (OSError, ValueError) as exc:
            raise DataError(f"{f}: not a readable Parquet shard ({type(exc).__name__}: {exc})") from None
