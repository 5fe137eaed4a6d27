"""Parquet (and JSONL) shards, per-shard statistics and the dataset card.

Shards are written whole and renamed into place, so a crash never leaves half a shard; each
carries a sidecar of its 64-bit dedup keys so a resumed build rebuilds the dedup set cheaply.
"""

from __future__ import annotations

import json
import os
from array import array
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from robosr.data.records import COLUMNS, Row
from robosr.fsio import atomic_write_text

BUCKET = 64  # characters per histogram bucket (length statistics)
N_BUCKETS = 256


def _schema() -> Any:
    import pyarrow as pa

    msg = pa.struct([("role", pa.string()), ("content", pa.string())])
    fields = [(c, pa.string()) for c in COLUMNS]
    types = dict(fields)
    types["messages"] = pa.list_(msg)
    types["valid_objects"] = pa.list_(pa.string())
    return pa.schema([(c, types[c]) for c in COLUMNS])


def write_shard(out: Path, index: int, rows: list[Row], *, jsonl: bool) -> dict[str, Any]:
    """Write ``rows`` as shard ``index``; returns its manifest entry (file names, rows, stats)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    name = f"shard-{index:05d}"
    data = out / "data"
    data.mkdir(parents=True, exist_ok=True)
    cols = {c: [r[c] for r in rows] for c in COLUMNS}
    table = pa.Table.from_pydict(cols, schema=_schema())
    final = data / f"{name}.parquet"
    tmp = data / f".{name}.parquet.tmp"
    pq.write_table(table, tmp, compression="zstd", row_group_size=10_000)
    os.replace(tmp, final)
    keys = array("Q", (r["_key"] for r in rows))
    ktmp = data / f".{name}.keys.tmp"
    ktmp.write_bytes(keys.tobytes())
    os.replace(ktmp, data / f"{name}.keys")
    if jsonl:
        text = "".join(json.dumps({c: r[c] for c in COLUMNS}, ensure_ascii=False) + "\n" for r in rows)
        atomic_write_text(out / "jsonl" / f"{name}.jsonl", text)
    return {"file": f"data/{name}.parquet", "keys": f"data/{name}.keys", "rows": len(rows), "stats": shard_stats(rows)}


def read_keys(out: Path, entry: dict[str, Any]) -> array:
    keys = array("Q")
    keys.frombytes((out / entry["keys"]).read_bytes())
    return keys


def shard_stats(rows: list[Row]) -> dict[str, Any]:
    counts: dict[str, dict[str, int]] = {"task_type": {}, "source": {}, "split": {}, "family": {}}
    lengths: dict[str, dict[str, list[int]]] = {}
    for r in rows:
        for k, d in counts.items():
            d[r[k]] = d.get(r[k], 0) + 1
        msgs = r["messages"]
        p = sum(len(m["content"]) for m in msgs[:-1])
        a = len(msgs[-1]["content"])
        per = lengths.setdefault(r["task_type"], {"prompt": [0] * N_BUCKETS, "answer": [0] * N_BUCKETS,
                                                  "sum": [0, 0], "max": [0, 0]})
        per["prompt"][min(p // BUCKET, N_BUCKETS - 1)] += 1
        per["answer"][min(a // BUCKET, N_BUCKETS - 1)] += 1
        per["sum"][0] += p
        per["sum"][1] += a
        per["max"][0] = max(per["max"][0], p)
        per["max"][1] = max(per["max"][1], a)
    return {"counts": counts, "lengths": lengths}


def merge_stats(entries: list[dict[str, Any]]) -> dict[str, Any]:
    total: dict[str, Any] = {"counts": {"task_type": {}, "source": {}, "split": {}, "family": {}}, "lengths": {}}
    for e in entries:
        st = e["stats"]
        for k, d in st["counts"].items():
            for name, n in d.items():
                total["counts"][k][name] = total["counts"][k].get(name, 0) + n
        for t, per in st["lengths"].items():
            tgt = total["lengths"].setdefault(t, {"prompt": [0] * N_BUCKETS, "answer": [0] * N_BUCKETS,
                                                  "sum": [0, 0], "max": [0, 0]})
            for key in ("prompt", "answer"):
                tgt[key] = [a + b for a, b in zip(tgt[key], per[key])]
            tgt["sum"] = [a + b for a, b in zip(tgt["sum"], per["sum"])]
            tgt["max"] = [max(a, b) for a, b in zip(tgt["max"], per["max"])]
    return total


def _pct(hist: list[int], q: float) -> int:
    n = sum(hist)
    acc = 0
    for i, c in enumerate(hist):
        acc += c
        if acc >= q * n:
            return (i + 1) * BUCKET
    return len(hist) * BUCKET


def render_card(config: dict[str, Any], stats: dict[str, Any], extra: dict[str, Any]) -> str:
    """The dataset card (README.md): counts per type/source/split/family, length statistics, the config."""
    c = stats["counts"]
    lines = ["# robosr data-engine dataset", "",
             "Chat-format samples (`messages`: system/user/assistant) plus metadata columns, built by "
             "`robosr data build`; every label produced or replayed by a transition model and re-checkable "
             "with `robosr data verify`.", "",
             f"Total samples: {sum(c['task_type'].values())}", ""]
    for key, title in (("task_type", "Task type"), ("source", "Source"), ("split", "Split"), ("family", "Family")):
        lines += [f"## Per {title.lower()}", "", f"| {title} | Samples |", "|---|---:|"]
        lines += [f"| {k} | {v} |" for k, v in sorted(c[key].items())]
        lines.append("")
    lines += ["## Lengths (characters)", "",
              "| Task type | prompt mean | prompt p50 | prompt p95 | prompt max | answer mean | answer p95 | answer max |",
              "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for t, per in sorted(stats["lengths"].items()):
        n = max(1, sum(per["prompt"]))
        lines.append(f"| {t} | {per['sum'][0] / n:.0f} | <={_pct(per['prompt'], 0.5)} | <={_pct(per['prompt'], 0.95)} "
                     f"| {per['max'][0]} | {per['sum'][1] / n:.0f} | <={_pct(per['answer'], 0.95)} | {per['max'][1]} |")
    lines += ["", "## Columns", "",
              "`sample_id`, `task_type` (scene_to_text, text_to_scene, next_action, forward, inverse, goal_interp), "
              "`source`, `family`, `split` (train/validation/test; held-out families only in test), `trajectory_id`, "
              "`messages` (system/user/assistant), `scene_graph` (robosr JSON of SG_t, clean even when the prompt "
              "shows a noisy graph), `goal` (robosr goal JSON or empty), `instruction`, `valid_objects` (node ids of "
              "SG_t), `reference` (the assistant answer), `meta` (JSON: step, noise and view operations, scene key, "
              "dynamics, and what verification replays: the command, the after/final scene, the recorded plan)."]
    lines += ["", "## Build", "", "```json", json.dumps(extra, indent=2), "```", "", "## Config", "", "```json",
              json.dumps(config, indent=2), "```", "",
              "Load with `datasets.load_dataset(\"parquet\", data_files=\"data/*.parquet\")`; filter by `split`.", ""]
    return "\n".join(lines)


def iter_rows(out: Path, columns: list[str] | None = None) -> Iterator[dict[str, Any]]:
    """Rows of a built dataset, shard by shard (bounded memory)."""
    from robosr.extras import require

    require("data", "reading a dataset", ("pyarrow",))
    import pyarrow.parquet as pq

    for f in sorted((out / "data").glob("shard-*.parquet")):
        pf = pq.ParquetFile(f)
        for batch in pf.iter_batches(batch_size=5_000, columns=columns):
            yield from batch.to_pylist()
