"""A run folder read for viewing: tolerant of record versions, classified by the bench metrics.

The viewer must open any run a robosr ever wrote (and runs still being
written), so it reads ``episodes.jsonl`` line by line with :mod:`json`, keeps
every field it does not know, and classifies each episode with
:mod:`robosr.bench.metrics` through the strict reader; a record that reader
rejects (a newer version, extra fields) is classified from a copy reduced to
the fields the reader knows (``lenient`` is then set on its row).
"""

from __future__ import annotations

import base64
import gzip
import json
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from robosr.errors import RobosrError, SchemaError
from robosr.textio import load_json, parse_json

CHUNK = 25  # episodes per compressed chunk: one chunk is decoded when one of its episodes is opened

# statuses this robosr's reader may not know -> the nearest it does (classification only; the page shows
# the real one); anything else unknown counts as an error turn
_STATUS_FALLBACK = {"no_effect": "refused", "repeated": "repetition", "repetition": "repeated", "timeout": "error"}


@dataclass(frozen=True, slots=True)
class Run:
    path: Path
    label: str
    summary: dict[str, Any] | None
    config: dict[str, Any] | None
    episodes: tuple[dict[str, Any], ...]  # raw documents, file order, last record per task kept
    rows: tuple[dict[str, Any], ...]  # one light index row per episode
    skipped_lines: int


def _classify(doc: dict[str, Any]) -> tuple[str | None, str | None, bool]:
    """(episode class, failure category, classified leniently)."""
    from robosr.bench.metrics import episode_class, failure_category
    from robosr.bench.records import EPISODE_VERSION, EpisodeRecord, StepRecord, StepStatus, episode_from_json

    try:
        rec = episode_from_json(doc)
        f = failure_category(rec)
        return episode_class(rec).value, f.value if f else None, False
    except RobosrError:
        pass
    episode_keys = {f.name for f in fields(EpisodeRecord)} | {"format", "version"}
    step_keys = {f.name for f in fields(StepRecord)}
    reduced = {k: v for k, v in doc.items() if k in episode_keys}
    reduced["version"] = EPISODE_VERSION
    if reduced.get("official_progress") is None:
        reduced["official_progress"] = 0.0
    known = {st.value for st in StepStatus}
    steps = []
    for s in doc.get("steps") or []:
        if isinstance(s, dict):
            t = {k: v for k, v in s.items() if k in step_keys}
            status = str(t.get("status"))
            if status not in known:
                status = _STATUS_FALLBACK.get(status, "error")
                t["status"] = status if status in known else "error"
            steps.append(t)
    reduced["steps"] = steps
    try:
        rec = episode_from_json(reduced)
    except (RobosrError, KeyError, TypeError, ValueError):
        return None, None, True
    f = failure_category(rec)
    return episode_class(rec).value, f.value if f else None, True


def _num(x: Any) -> float | None:
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else None


def _row(i: int, doc: dict[str, Any]) -> dict[str, Any]:
    cls, failure, lenient = _classify(doc)
    steps = [s for s in doc.get("steps") or [] if isinstance(s, dict)]
    suite, level = str(doc.get("suite") or "-"), str(doc.get("level") or "-")
    row = {
        "i": i, "task_id": str(doc.get("task_id", f"#{i}")), "number": doc.get("number"),
        "suite": suite, "level": level, "cell": f"{suite}/{level}", "family": str(doc.get("family") or ""),
        "instruction": str(doc.get("instruction") or ""), "cls": cls, "failure": failure,
        "tp": _num(doc.get("official_progress")), "stp": _num(doc.get("strict_progress")),
        "steps": len(steps), "executed": sum(1 for s in steps if s.get("status") == "executed"),
        "perturbations": sum(1 for s in steps if s.get("perturbation")),
        "end_reason": doc.get("end_reason"), "error": doc.get("error"),
        "chunk": i // CHUNK, "k": i % CHUNK,
    }
    if doc.get("profile") is not None:
        row["profile"] = doc["profile"]
    if lenient:
        row["lenient"] = True
    return row


def _read_json(path: Path) -> dict[str, Any] | None:
    """The object in ``path``, or None when it is missing or unreadable (the report shows what it can)."""
    if not path.is_file():
        return None
    try:
        doc = load_json(path)
    except RobosrError:
        return None
    return doc if isinstance(doc, dict) else None


def load_run(path: str | Path) -> Run:
    """Read a run folder (``episodes.jsonl`` required; ``summary.json``/``run.json`` used when present)."""
    p = Path(path)
    src = p / "episodes.jsonl" if p.is_dir() else p
    if not src.is_file():
        raise SchemaError(f"no episodes.jsonl in {p} (expected a folder written by 'robosr bench gsr')")
    by_task: dict[str, dict[str, Any]] = {}
    skipped = 0
    with src.open("rb") as fh:
        for line in fh:
            if not line.strip():
                continue
            try:
                doc = parse_json(line, str(src))
            except RobosrError:  # a torn last line of a run still being written, or a damaged one
                skipped += 1
                continue
            if not isinstance(doc, dict) or not str(doc.get("format", "")).startswith("robosr.episode"):
                skipped += 1
                continue
            key = str(doc.get("task_id", len(by_task)))
            by_task.pop(key, None)
            by_task[key] = doc
    episodes = tuple(by_task.values())
    folder = src.parent
    summary = _read_json(folder / "summary.json")
    config = _read_json(folder / "run.json")
    label = str(summary.get("label") or summary.get("agent")) if summary else ""
    if not label and episodes:
        label = str(episodes[0].get("agent", ""))
    return Run(folder, label or folder.name, summary, config, episodes,
               tuple(_row(i, d) for i, d in enumerate(episodes)), skipped)


def chunks(run: Run) -> list[str]:
    """The episodes as base64 gzip'd JSON arrays of :data:`CHUNK` documents (deterministic bytes)."""
    out = []
    for start in range(0, len(run.episodes), CHUNK):
        raw = json.dumps(list(run.episodes[start:start + CHUNK]), ensure_ascii=False, separators=(",", ":"))
        out.append(base64.b64encode(gzip.compress(raw.encode("utf-8"), compresslevel=9, mtime=0)).decode("ascii"))
    return out


def _outcome(row: dict[str, Any]) -> tuple[Any, ...]:
    return (row["cls"], row["failure"], None if row["tp"] is None else round(row["tp"], 6), row["end_reason"])


def _commands(doc: dict[str, Any]) -> list[Any]:
    return [s.get("command") for s in doc.get("steps") or [] if isinstance(s, dict)]


def pair_runs(a: Run, b: Run) -> list[dict[str, Any]]:
    """Episodes of two runs matched by task id: different outcome first, then different commands, then same."""
    rows_b = {r["task_id"]: r for r in b.rows}
    pairs: list[dict[str, Any]] = []
    seen = set()
    for ra in a.rows:
        rb = rows_b.get(ra["task_id"])
        seen.add(ra["task_id"])
        if rb is None:
            diff = "missing"
        elif _outcome(ra) != _outcome(rb):
            diff = "outcome"
        elif _commands(a.episodes[ra["i"]]) != _commands(b.episodes[rb["i"]]):
            diff = "steps"
        else:
            diff = "same"
        pairs.append({"task_id": ra["task_id"], "a": ra["i"], "b": None if rb is None else rb["i"], "diff": diff})
    for rb in b.rows:
        if rb["task_id"] not in seen:
            pairs.append({"task_id": rb["task_id"], "a": None, "b": rb["i"], "diff": "missing"})
    rank = {"outcome": 0, "missing": 1, "steps": 2, "same": 3}
    pairs.sort(key=lambda p: rank[p["diff"]])  # stable: file order within a kind
    return pairs
