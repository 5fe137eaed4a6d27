"""One-shot evaluation of single-step samples with outputs generated elsewhere (the eai-eval way).

:func:`export_prompts` writes the prompt of every selected sample of a built
dataset (system + user messages, the answer left out) as OpenAI Batch API
input lines whose ``custom_id`` is the ``sample_id``.  Users generate with any
model or service, then :func:`score_responses` scores each response with the
data engine's own label checks (:class:`robosr.data.verify.Checker`), the very
checks every reference answer passed when the dataset was built:

* ``valid``: the check accepts the response as a label.  Forward ΔSG: it is the
  exact scene diff the action causes; inverse: the sequence replays from the
  scene to the target scene; next action: executable and the first step of an
  optimal plan (``END`` only when the goal holds); goal interpretation: every
  stated condition holds in the trajectory's final state (soundness, so also
  read ``exact``).
* ``exact``: the response equals the reference answer (whitespace-trimmed).

A selected sample with no response counts as neither.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from robosr.data.records import SPLITS, TaskType
from robosr.errors import ConfigError, SchemaError
from robosr.fsio import atomic_write_text

SINGLE_STEP = (TaskType.GOAL_INTERP.value, TaskType.FORWARD.value, TaskType.INVERSE.value,
               TaskType.NEXT_ACTION.value)
SCORES_FORMAT = "robosr.data.scores"
SCORES_VERSION = 1
ENDPOINT = "/v1/chat/completions"


def _rows(directory: Path, types: Sequence[str], split: str | None) -> Iterator[dict[str, Any]]:
    from robosr.data.shards import iter_rows

    known = {t.value for t in TaskType}
    bad = sorted(set(types) - known)
    if bad:
        raise ConfigError(f"unknown task type(s) {bad}; known: {sorted(known)}")
    if split is not None and split not in SPLITS:
        raise ConfigError(f"unknown split {split!r}; known: {list(SPLITS)}")
    if not directory.is_dir():
        raise ConfigError(f"no dataset at {directory}")
    for row in iter_rows(directory):
        if row["task_type"] in types and (split is None or row["split"] == split):
            yield row


def export_prompts(directory: str | Path, out: str | Path, *, types: Sequence[str] = SINGLE_STEP,
                   split: str | None = "test", limit: int | None = None,
                   body: Mapping[str, Any] | None = None) -> int:
    """Write one request per selected sample to ``out``; returns how many."""
    if limit is not None and limit < 1:
        raise ConfigError(f"limit must be >= 1, got {limit}")
    lines = []
    for row in _rows(Path(directory), types, split):
        prompt = [{"role": m["role"], "content": m["content"]} for m in row["messages"] if m["role"] != "assistant"]
        lines.append(json.dumps({"custom_id": row["sample_id"], "method": "POST", "url": ENDPOINT,
                                 "body": {**dict(body or {}), "messages": prompt}}, ensure_ascii=False) + "\n")
        if limit is not None and len(lines) >= limit:
            break
    if not lines:
        raise ConfigError(f"{directory}: no samples of type(s) {list(types)} in split {split!r}")
    atomic_write_text(out, "".join(lines))
    return len(lines)


def _prompt_ids(path: Path) -> list[str]:
    ids = []
    for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if line.strip():
            try:
                ids.append(str(json.loads(line)["custom_id"]))
            except (json.JSONDecodeError, KeyError, TypeError):
                raise SchemaError("not a request line with a custom_id", path=f"{path}:{i}") from None
    return ids


def score_responses(directory: str | Path, prompts: str | Path, responses: str | Path) -> dict[str, Any]:
    """Score ``responses`` (``{custom_id, reply}`` or OpenAI Batch API output lines) against the samples that
    ``prompts`` (written by :func:`export_prompts`) selected."""
    from robosr.bench.batch import read_reply_lines
    from robosr.data.verify import Checker
    from robosr.provenance import provenance

    wanted = _prompt_ids(Path(prompts))
    wanted_set = set(wanted)
    replies: dict[str, str] = {}
    for cid, reply in read_reply_lines(Path(responses)):
        if cid not in wanted_set:
            raise ConfigError(f"{responses}: {cid!r} is not a sample of {prompts}")
        replies[cid] = reply.text
    checker = Checker()
    by_type: dict[str, dict[str, Any]] = {}
    wrong: list[dict[str, str]] = []
    seen: set[str] = set()
    for row in _rows(Path(directory), [t.value for t in TaskType], None):
        sid = row["sample_id"]
        if sid not in wanted_set:
            continue
        seen.add(sid)
        t = row["task_type"]
        agg = by_type.setdefault(t, {"n": 0, "answered": 0, "valid": 0, "exact": 0})
        agg["n"] += 1
        if sid not in replies:
            wrong.append({"sample_id": sid, "task_type": t, "problem": "no_response", "detail": "no response"})
            continue
        answer = replies[sid].strip()
        agg["answered"] += 1
        agg["exact"] += answer == str(row["reference"]).strip()
        trial = {**row, "reference": answer,
                 "messages": [*row["messages"][:-1], {"role": "assistant", "content": answer}]}
        res = checker.check(trial)
        if res is None:
            agg["valid"] += 1
        else:
            wrong.append({"sample_id": sid, "task_type": t, "problem": res[0].value, "detail": res[1]})
    missing = [i for i in wanted if i not in seen]
    if missing:
        raise ConfigError(f"{prompts} names {len(missing)} sample(s) not in {directory}, e.g. {missing[0]!r}")
    total = {k: sum(a[k] for a in by_type.values()) for k in ("n", "answered", "valid", "exact")}
    for agg in [*by_type.values(), total]:
        n = agg["n"]
        agg["valid_rate"] = round(agg["valid"] / n, 6) if n else 0.0
        agg["exact_rate"] = round(agg["exact"] / n, 6) if n else 0.0
    order = [t.value for t in TaskType if t.value in by_type]
    return {"format": SCORES_FORMAT, "version": SCORES_VERSION, "dataset": str(directory),
            "by_type": {t: by_type[t] for t in order}, "overall": total, "wrong": wrong, "provenance": provenance()}


def scores_table(scores: Mapping[str, Any]) -> str:
    """Markdown: one row per task type, then overall."""
    lines = ["| Task type | n | answered | valid | exact |", "|---|---:|---:|---:|---:|"]
    for name, a in [*scores["by_type"].items(), ("overall", scores["overall"])]:
        lines.append(f"| {name} | {a['n']} | {a['answered']} | {a['valid_rate']:.3f} | {a['exact_rate']:.3f} |")
    return "\n".join(lines) + "\n"


__all__ = ["SINGLE_STEP", "export_prompts", "score_responses", "scores_table"]
