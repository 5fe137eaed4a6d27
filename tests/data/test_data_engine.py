"""Data engine: smoke builds, verification (and that it catches bad labels), determinism, resume, splits."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import pytest

pytest.importorskip("pyarrow")

from robosr.data.config import BuildConfig, preset
from robosr.data.engine import build, load_manifest
from robosr.data.records import TaskType
from robosr.data.shards import iter_rows
from robosr.data.verify import Checker, Problem, verify_dataset
from robosr.errors import ConfigError
from robosr.prompts import robosr_planning_messages
from robosr.schema.jsonio import loads


@pytest.fixture(scope="module")
def smoke(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("smoke")
    build(preset("smoke"), out)
    return out


def _digest(out: Path) -> str:
    h = hashlib.sha256()
    for row in iter_rows(out):
        h.update(json.dumps(row, sort_keys=True).encode())
    return h.hexdigest()


def test_smoke_counts_follow_the_mix(smoke: Path) -> None:
    man = load_manifest(smoke)
    assert man is not None and man["complete"]
    want = {t.value: n for t, n in preset("smoke").targets().items()}
    assert man["counts"] == want
    assert sum(want.values()) == 400
    assert (smoke / "README.md").read_text().count("| next_action |") == 2  # counts and lengths tables


def test_smoke_dataset_verifies(smoke: Path) -> None:
    rep = verify_dataset(smoke)
    assert rep.checked == 400
    assert rep.bad == []
    assert set(rep.by_type) == {t.value for t in TaskType}


def test_rows_follow_the_contract(smoke: Path) -> None:
    for row in iter_rows(smoke):
        assert [m["role"] for m in row["messages"]] == ["system", "user", "assistant"]
        assert row["reference"] == row["messages"][-1]["content"]
        assert row["valid_objects"] == list(loads(row["scene_graph"]).ids)
        if row["task_type"] == "next_action" and not json.loads(row["meta"])["noise"]:
            meta = json.loads(row["meta"])
            if meta["history"] == 0:
                want = robosr_planning_messages(loads(row["scene_graph"]), row["instruction"])
                assert row["messages"][:2] == want


def test_held_out_families_only_in_test(tmp_path: Path) -> None:
    cfg = preset("smoke", samples=600)
    build(cfg, tmp_path)
    splits: dict[str, set[str]] = {}
    for row in iter_rows(tmp_path, ["family", "split"]):
        splits.setdefault(row["family"], set()).add(row["split"])
    for fam in cfg.holdout_families:
        assert splits.get(fam, {"test"}) == {"test"}
    assert any(s != {"test"} for s in splits.values())


def test_one_file_set_per_split_and_held_out_rows_marked(smoke: Path) -> None:
    man = load_manifest(smoke)
    assert man is not None
    files = [f for e in man["chunks"] for f in e["files"]]
    for f in files:
        assert f["file"].startswith(f"data/{f['split']}-") and f["file"].endswith(".parquet")
        rows = list(iter_rows(smoke, ["split", "heldout", "family"], split=f["split"]))
        assert {r["split"] for r in rows} == {f["split"]}
    assert sorted(p.name for p in (smoke / "data").iterdir()) == sorted(Path(f["file"]).name for f in files)
    for r in iter_rows(smoke, ["split", "heldout", "family"]):
        held = r["family"] in preset("smoke").holdout_families
        assert r["heldout"] == ("family" if held else "none")
        assert r["split"] == "test" or not held


def test_deterministic_across_worker_counts(tmp_path: Path, smoke: Path) -> None:
    build(preset("smoke"), tmp_path / "w2", workers=2)
    assert _digest(tmp_path / "w2") == _digest(smoke)
    assert _files(tmp_path / "w2") == _files(smoke)  # byte-identical shards


def test_resume_skips_finished_chunks_and_gives_the_same_data(tmp_path: Path, smoke: Path) -> None:
    out = tmp_path / "r"
    shutil.copytree(smoke, out)
    mpath = out / ".robosr" / "manifest.json"
    man = json.loads(mpath.read_text())
    assert len(man["chunks"]) >= 2
    last = man["chunks"].pop()
    for f in last["files"]:
        (out / f["file"]).unlink()
    man["complete"] = False
    mpath.write_text(json.dumps(man))
    summary = build(preset("smoke"), out)
    assert summary.resumed_chunks == len(man["chunks"]) and summary.repaired_chunks == 0
    assert 0 < summary.rows_built < 400
    assert _digest(out) == _digest(smoke)
    assert _files(out) == _files(smoke)


def _files(out: Path) -> dict[str, str]:
    return {f.name: hashlib.sha256(f.read_bytes()).hexdigest() for f in sorted((out / "data").iterdir())}


def test_a_damaged_shard_is_rebuilt_on_resume_and_reported_by_verify(tmp_path: Path, smoke: Path) -> None:
    out = tmp_path / "cut"
    shutil.copytree(smoke, out)
    man = load_manifest(out)
    assert man is not None
    victim = out / man["chunks"][1]["files"][0]["file"]
    data = victim.read_bytes()
    victim.write_bytes(data[: len(data) // 2])  # cut a listed shard in half
    rep = verify_dataset(out)
    damaged = [b for b in rep.bad if b.problem is Problem.SHARD_DAMAGED]
    assert [b.sample_id for b in damaged] == [man["chunks"][1]["files"][0]["file"]]
    assert rep.checked < 400
    summary = build(preset("smoke"), out)
    assert summary.repaired_chunks == 1 and summary.rows == 400
    assert _files(out) == _files(smoke)
    assert verify_dataset(out).ok


def test_verify_without_a_manifest_reports_an_unreadable_shard(tmp_path: Path, smoke: Path) -> None:
    out = tmp_path / "nomani"
    shutil.copytree(smoke, out)
    shutil.rmtree(out / ".robosr")
    victim = sorted((out / "data").iterdir())[0]
    victim.write_bytes(b"PAR1 this is not parquet \x00\xff")
    rep = verify_dataset(out)
    assert [b.problem for b in rep.bad] == [Problem.SHARD_DAMAGED]
    assert "not readable Parquet" in rep.bad[0].detail


def test_load_dataset_yields_the_three_splits(smoke: Path, tmp_path: Path) -> None:
    datasets = pytest.importorskip("datasets")
    pd = pytest.importorskip("pandas")
    man = load_manifest(smoke)
    assert man is not None
    want: dict[str, int] = {}
    for f in (f for e in man["chunks"] for f in e["files"]):
        want[f["split"]] = want.get(f["split"], 0) + f["rows"]
    ds = datasets.load_dataset(str(smoke), cache_dir=str(tmp_path / "cache"))
    assert {k: len(v) for k, v in ds.items()} == want
    assert set(want) == {"train", "validation", "test"}
    assert set(ds["test"]["heldout"]) >= {"family"} and set(ds["train"]["heldout"]) == {"none"}
    assert ds["train"][0]["messages"][0]["role"] == "system"
    assert len(pd.read_parquet(smoke / "data")) == 400
    card = (smoke / "README.md").read_text()
    assert card.startswith("---\n") and "license: apache-2.0" in card and "path: data/validation-*.parquet" in card


def test_resume_rejects_a_different_config(smoke: Path) -> None:
    with pytest.raises(ConfigError, match="different config"):
        build(preset("smoke", seed=7), smoke)


def test_config_round_trips_strictly() -> None:
    cfg = preset("paper")
    assert BuildConfig.from_json(cfg.to_json()) == cfg
    assert sum(cfg.targets().values()) == 1_600_000
    doc = cfg.to_json() | {"bogus": 1}
    with pytest.raises(Exception, match="bogus"):
        BuildConfig.from_json(doc)


def _first(out: Path, ttype: str, pred=lambda r: True) -> dict:
    return next(r for r in iter_rows(out) if r["task_type"] == ttype and pred(r))


def test_verify_catches_a_wrong_forward_target(smoke: Path) -> None:
    row = _first(smoke, "forward", lambda r: r["reference"] != "(no change)")
    row["reference"] = row["messages"][-1]["content"] = "(no change)"
    assert Checker().check(row)[0] is Problem.FORWARD_MISMATCH


def test_verify_catches_a_suboptimal_or_invalid_next_action(smoke: Path) -> None:
    row = _first(smoke, "next_action", lambda r: "END" not in r["reference"])
    g = loads(row["scene_graph"])
    movable = [n.id for n in g.nodes if n.affordances.movable and n.category == "cube"]
    bad = dict(row)
    bad["reference"] = f"Action: move {movable[0]} in {movable[0]}"
    bad["messages"] = row["messages"][:2] + [{"role": "assistant", "content": bad["reference"]}]
    assert Checker().check(bad)[0] in (Problem.ACTION_INVALID, Problem.ACTION_NOT_OPTIMAL)
    end = dict(row)
    end["reference"] = "Action: END"
    end["messages"] = row["messages"][:2] + [{"role": "assistant", "content": "Action: END"}]
    assert Checker().check(end)[0] is Problem.END_TOO_EARLY


def test_verify_catches_a_wrong_inverse_and_goal_target(smoke: Path) -> None:
    row = _first(smoke, "inverse")
    lines = row["reference"].splitlines()
    row["reference"] = row["messages"][-1]["content"] = "\n".join(lines[:-1] or ["open nothing_here"])
    assert Checker().check(row)[0] in (Problem.INVERSE_MISMATCH, Problem.INVERSE_INVALID, Problem.SCHEMA)
    g = _first(smoke, "goal_interp", lambda r: " in " in r["reference"] or " on " in r["reference"])
    g["reference"] = g["messages"][-1]["content"] = "table on table"
    assert Checker().check(g)[0] is Problem.GOAL_TARGET_FALSE


def test_sampled_verification_checks_a_subset(smoke: Path) -> None:
    rep = verify_dataset(smoke, sample_rate=0.25)
    assert 40 < rep.checked < 200 and rep.checked + rep.skipped == 400 and rep.ok


def test_ray_engine_matches_local(tmp_path: Path, smoke: Path) -> None:
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    try:
        build(preset("smoke"), tmp_path / "ray", engine="ray", workers=1)
    finally:
        ray.shutdown()
    assert _digest(tmp_path / "ray") == _digest(smoke)
    assert _files(tmp_path / "ray") == _files(smoke)


def test_push_uploads_card_shards_and_manifest_with_huggingface_hub(smoke: Path, monkeypatch: pytest.MonkeyPatch
                                                                    ) -> None:
    hub = pytest.importorskip("huggingface_hub")
    from robosr.data.hub import UPLOAD, push

    calls: list[tuple[str, dict]] = []

    class FakeApi:
        def __init__(self, token: str | None = None) -> None:
            calls.append(("init", {"token": token}))

        def create_repo(self, repo_id: str, **kw: object) -> None:
            calls.append(("create_repo", {"repo_id": repo_id, **kw}))

        def upload_folder(self, **kw: object) -> object:
            calls.append(("upload_folder", kw))
            return type("Info", (), {"commit_url": "https://hf.co/datasets/me/ds/commit/1"})()

    monkeypatch.setattr(hub, "HfApi", FakeApi)
    assert push(smoke, "me/ds", private=True) == "https://hf.co/datasets/me/ds/commit/1"
    assert calls[1] == ("create_repo", {"repo_id": "me/ds", "repo_type": "dataset", "private": True, "exist_ok": True})
    up = calls[2][1]
    assert up["folder_path"] == str(smoke) and up["repo_type"] == "dataset" and up["allow_patterns"] == UPLOAD
    with pytest.raises(ConfigError, match="user_or_org/name"):
        push(smoke, "no-slash")


def test_cached_checks_still_catch_a_bad_row_after_good_rows_of_the_same_scene(smoke: Path) -> None:
    rows = list(iter_rows(smoke))
    checker = Checker()
    assert all(checker.check(r) is None for r in rows)  # every cache warm
    fwd = next(r for r in rows if r["task_type"] == "forward" and r["reference"] != "(no change)")
    bad = dict(fwd, reference="(no change)")
    bad["messages"] = fwd["messages"][:2] + [{"role": "assistant", "content": "(no change)"}]
    assert checker.check(bad)[0] is Problem.FORWARD_MISMATCH
    inv = next(r for r in rows if r["task_type"] == "inverse" and len(r["reference"].splitlines()) > 1)
    cut = "\n".join(inv["reference"].splitlines()[:-1])
    bad = dict(inv, reference=cut, messages=inv["messages"][:2] + [{"role": "assistant", "content": cut}])
    assert checker.check(bad)[0] in (Problem.INVERSE_MISMATCH, Problem.INVERSE_INVALID)
    nxt = next(r for r in rows if r["task_type"] == "next_action" and "END" not in r["reference"])
    end = dict(nxt, reference="Action: END",
               messages=nxt["messages"][:2] + [{"role": "assistant", "content": "Action: END"}])
    assert checker.check(end)[0] is Problem.END_TOO_EARLY
    meta = json.loads(inv["meta"])
    meta["after"]["edges"] = meta["after"]["edges"][:-1]  # the 'after' scene no longer what the answer reaches
    assert checker.check(dict(inv, meta=json.dumps(meta)))[0] in (Problem.INVERSE_MISMATCH, Problem.SCHEMA)


def test_an_interrupted_parallel_build_resumes_to_the_same_bytes(tmp_path: Path, smoke: Path) -> None:
    out = tmp_path / "killed"
    seen: list[int] = []

    def stop_after_two(done: int, total: int) -> None:
        seen.append(done)
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        build(preset("smoke"), out, workers=2, progress=stop_after_two)
    man = load_manifest(out)
    assert man is not None and not man["complete"] and len(man["chunks"]) == 2
    summary = build(preset("smoke"), out, workers=2)
    assert summary.resumed_chunks == 2 and summary.rows == 400
    assert _files(out) == _files(smoke)
    assert sorted(p.name for p in (out / "data").iterdir()) == sorted(_files(smoke))  # nothing stray


def test_training_reads_one_split_of_a_build(smoke: Path) -> None:
    pytest.importorskip("datasets")
    from robosr.training.config import DataSpec
    from robosr.training.data import load_rows, resolve_files

    man = load_manifest(smoke)
    assert man is not None
    for split in ("train", "validation", "test"):
        want = sum(f["rows"] for e in man["chunks"] for f in e["files"] if f["split"] == split)
        files = resolve_files(str(smoke), split)
        assert files and all(Path(f).name.startswith(f"{split}-") for f in files)
        ds = load_rows(str(smoke), DataSpec(train=str(smoke), split=split), ("messages",))
        assert len(ds) == want and set(ds["split"]) == {split}
