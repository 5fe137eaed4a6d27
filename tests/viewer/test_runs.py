"""Reading run folders for the viewer: same classes as the metrics, tolerant of newer records."""

from __future__ import annotations

import base64
import gzip
import json
from pathlib import Path

import pytest

from robosr.bench.metrics import episode_class, failure_category
from robosr.bench.records import episode_from_json
from robosr.errors import SchemaError
from robosr.viewer.runs import CHUNK, chunks, load_run, pair_runs


def _docs(run: Path) -> list[dict]:
    return [json.loads(ln) for ln in (run / "episodes.jsonl").read_text(encoding="utf-8").splitlines() if ln.strip()]


def test_rows_carry_the_metrics_classification(sample_runs: dict[str, Path]) -> None:
    run = load_run(sample_runs["random"])
    docs = _docs(sample_runs["random"])
    assert len(run.rows) == len(docs) == 9
    for row, doc in zip(run.rows, docs):
        rec = episode_from_json(doc)
        f = failure_category(rec)
        assert row["cls"] == episode_class(rec).value
        assert row["failure"] == (f.value if f else None)
        assert row["tp"] == rec.official_progress and row["steps"] == len(rec.steps)
        assert "lenient" not in row
    assert any(r["failure"] for r in run.rows)  # the random agent fails somewhere


def test_chunks_decode_to_the_records(sample_runs: dict[str, Path]) -> None:
    run = load_run(sample_runs["interp"])
    decoded = [d for c in chunks(run) for d in json.loads(gzip.decompress(base64.b64decode(c)))]
    assert decoded == _docs(sample_runs["interp"])
    assert all(r["chunk"] == r["i"] // CHUNK and r["k"] == r["i"] % CHUNK for r in run.rows)
    assert chunks(run) == chunks(load_run(sample_runs["interp"]))  # deterministic bytes


def test_newer_records_extra_fields_and_torn_lines_are_read(sample_runs: dict[str, Path], tmp_path: Path) -> None:
    docs = _docs(sample_runs["random"])
    v2 = []
    for d in docs:
        d = dict(d, version=99, official_progress=None, parsed_goal="in(red_cube1, blue_box)",
                 future_field={"x": 1})
        d["steps"] = [dict(s, status="stalled" if s["status"] == "error" else s["status"], outcome_ms=3)
                      for s in d["steps"]]
        v2.append(d)
    text = "".join(json.dumps(d) + "\n" for d in v2) + '{"format": "robosr.episode", "vers'  # torn last line
    (tmp_path / "episodes.jsonl").write_text(text, encoding="utf-8")
    run = load_run(tmp_path)
    assert len(run.rows) == 9 and run.skipped_lines == 1 and run.summary is None
    assert all(r["lenient"] and r["profile"] == d["profile"] and r["tp"] is None for r, d in zip(run.rows, docs))
    assert [r["cls"] for r in run.rows] == [r["cls"] for r in load_run(sample_runs["random"]).rows]
    decoded = json.loads(gzip.decompress(base64.b64decode(chunks(run)[0])))
    assert decoded[0]["future_field"] == {"x": 1}  # unknown fields kept for the page
    assert decoded[0]["parsed_goal"] == "in(red_cube1, blue_box)"


def test_last_record_per_task_wins_and_missing_folder_is_an_error(sample_runs: dict[str, Path], tmp_path: Path) -> None:
    docs = _docs(sample_runs["random"])
    again = dict(docs[0], instruction="rerun")
    (tmp_path / "episodes.jsonl").write_text("".join(json.dumps(d) + "\n" for d in [*docs, again]), encoding="utf-8")
    run = load_run(tmp_path)
    assert len(run.rows) == 9 and run.rows[-1]["instruction"] == "rerun"
    with pytest.raises(SchemaError, match=r"no episodes\.jsonl"):
        load_run(tmp_path / "nothing")


def test_pairs_put_differing_episodes_first(sample_runs: dict[str, Path]) -> None:
    a, b = load_run(sample_runs["random"]), load_run(sample_runs["interp"])
    pairs = pair_runs(a, b)
    assert sorted(p["task_id"] for p in pairs) == sorted(r["task_id"] for r in a.rows)
    kinds = [p["diff"] for p in pairs]
    rank = {"outcome": 0, "missing": 1, "steps": 2, "same": 3}
    assert kinds == sorted(kinds, key=rank.__getitem__) and kinds[0] == "outcome"
    same = pair_runs(a, a)
    assert {p["diff"] for p in same} == {"same"}
