"""Re-check a built dataset: every shard's checksum, schema and split, every label (:mod:`robosr.data.checker`).

Shards are verified in parallel (one process per shard at a time, largest first); the parent only
merges the reports and runs the cross-shard checks (duplicate ids and samples, split leaks).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from robosr.data.checker import BadSample, Checker, Problem, VerifyReport, _sampled, from_wire_doc, verify_rows
from robosr.data.records import HELDOUT
from robosr.errors import DataError, RobosrError

__all__ = ["BadSample", "Checker", "Problem", "VerifyReport", "from_wire_doc", "verify_dataset", "verify_rows"]

_SCENE_KEY = re.compile(r'"scene_key":"([0-9a-f]+)"')


def _damaged(path: str, detail: str) -> BadSample:
    return BadSample(path, "", Problem.SHARD_DAMAGED, detail)


def _schema_problem(table: Any) -> str | None:
    from robosr.data.shards import arrow_schema

    want = arrow_schema()
    missing = [c for c in want.names if c not in table.schema.names]
    if missing:
        return f"missing columns {missing}"
    wrong = [f"{c} is {table.schema.field(c).type}, expected {want.field(c).type}" for c in want.names
             if not table.schema.field(c).type.equals(want.field(c).type)]
    return "; ".join(wrong) or None


Part = tuple[VerifyReport, dict[str, set[str]], list[str], list[int]]


def _verify_shard(args: tuple[str, float, str | None]) -> Part:
    """Check one shard; rows outside the sample are only read for the id / leak checks (light columns)."""
    import pyarrow.parquet as pq

    from robosr.data.records import dedup_key

    path, rate, split = args
    try:
        table = pq.read_table(path)
    except (OSError, ValueError) as exc:  # pyarrow.ArrowInvalid is a ValueError
        rep = VerifyReport(bad=[_damaged(path, f"not readable Parquet ({type(exc).__name__}: {exc})")])
        return rep, {}, [], []
    problem = _schema_problem(table)
    if problem is not None:
        return VerifyReport(bad=[BadSample(path, "", Problem.SCHEMA, problem)]), {}, [], []
    ids = table.column("sample_id").to_pylist()
    splits = table.column("split").to_pylist()
    trajs = table.column("trajectory_id").to_pylist()
    metas = table.column("meta").to_pylist()
    where: dict[str, set[str]] = {}
    for sp, tr, meta in zip(splits, trajs, metas):
        m = _SCENE_KEY.search(meta or "")
        where.setdefault(f"scene:{m.group(1) if m else None}", set()).add(str(sp))
        where.setdefault(f"traj:{tr}", set()).add(str(sp))
    picked = [i for i, sid in enumerate(ids) if _sampled(str(sid), rate)]
    rows = table.take(picked).to_pylist() if len(picked) < len(ids) else table.to_pylist()
    report, _ = verify_rows(rows, leaks=False)
    for r in rows:
        if split is not None and r["split"] != split:
            report.bad.append(BadSample(str(r["sample_id"]), str(r["task_type"]), Problem.SCHEMA,
                                        f"split column {r['split']!r} in a {split} shard"))
        elif r.get("heldout") not in HELDOUT or (r["heldout"] != "none" and r["split"] != "test"):
            report.bad.append(BadSample(str(r["sample_id"]), str(r["task_type"]), Problem.SCHEMA,
                                        f"heldout {r.get('heldout')!r} in split {r['split']!r}; held-out rows "
                                        f"belong in test, values {HELDOUT}"))
    report.skipped = len(ids) - len(picked)
    keys = [dedup_key(r["messages"]) for r in rows] if rate >= 1.0 else []
    return report, where, [str(i) for i in ids], keys


def _shard_jobs(out: Path, sample_rate: float) -> tuple[list[tuple[str, float, str | None]], list[BadSample]]:
    """The shards to read and what is already known to be damaged (from the manifest's checksums)."""
    from robosr.data.engine import load_manifest, manifest_files
    from robosr.data.shards import file_damage, shard_files, split_of_file

    man = load_manifest(out)
    present = {f.relative_to(out).as_posix(): f for f in shard_files(out)}
    bad: list[BadSample] = []
    jobs = []
    if man is None:
        listed = sorted(present)
    else:
        entries = manifest_files(man)
        listed = []
        for e in entries:
            damage = file_damage(out, e)
            if damage is None and e["rows"] != _footer_rows(out / e["file"]):
                damage = f"{e['file']} has a different row count than the manifest lists ({e['rows']})"
            if damage:
                bad.append(_damaged(e["file"], damage + " (rebuild with the same 'robosr data build' command)"))
            else:
                listed.append(e["file"])
        known = {e["file"] for e in entries}
        bad += [_damaged(f, "a shard the manifest does not list (load_dataset would read it)")
                for f in sorted(present) if f not in known]
    for rel in listed:
        jobs.append((str(out / rel), sample_rate, split_of_file(Path(rel))))
    jobs.sort(key=lambda j: -Path(j[0]).stat().st_size)  # largest first: workers finish together
    return jobs, bad


def _footer_rows(path: Path) -> int:
    from robosr.data.shards import parquet_rows

    try:
        return parquet_rows(path)
    except RobosrError:
        return -1


def verify_dataset(out: str | Path, *, sample_rate: float = 1.0, workers: int = 1) -> VerifyReport:
    """Verify every (or a hashed ``sample_rate`` share of) sample of the dataset under ``out``.

    Shards whose checksum or row count differ from the manifest are reported as damaged and not read."""
    from robosr.data.shards import require_pyarrow

    require_pyarrow()
    out = Path(out)
    jobs, damaged = _shard_jobs(out, sample_rate)
    if not jobs and not damaged:
        raise DataError(f"no shards under {out / 'data'}; is {out} a dataset built by 'robosr data build'?")
    if workers > 1 and len(jobs) > 1:
        import multiprocessing as mp

        with mp.get_context("fork").Pool(min(workers, len(jobs))) as pool:
            parts = pool.map(_verify_shard, jobs, chunksize=1)
    else:
        parts = [_verify_shard(j) for j in jobs]
    total = VerifyReport(bad=damaged)
    where: dict[str, set[str]] = {}
    ids: set[str] = set()
    keys: set[int] = set()
    for rep, w, sids, ks in parts:
        total.checked += rep.checked
        total.skipped += rep.skipped
        for t, n in rep.by_type.items():
            total.by_type[t] = total.by_type.get(t, 0) + n
        total.bad.extend(rep.bad)
        for k, v in w.items():
            where.setdefault(k, set()).update(v)
        for sid in sids:
            if sid in ids:
                total.bad.append(BadSample(sid, "", Problem.DUPLICATE, "sample id seen before"))
            ids.add(sid)
        for key in ks:  # full verification only: prompt+answer duplicates
            if key in keys:
                total.bad.append(BadSample(f"key:{key:016x}", "", Problem.DUPLICATE, "prompt+answer seen before"))
            keys.add(key)
    for k, splits in sorted(where.items()):
        if len(splits) > 1:
            total.bad.append(BadSample(k, "", Problem.SPLIT_LEAK, f"{k} appears in splits {sorted(splits)}"))
    return total
