"""Bad input to ``robosr data ...``: one ``error:`` line naming the problem and a non-zero exit, never a traceback."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest

pytest.importorskip("pyarrow")

from robosr.cli.main import main
from robosr.data.config import preset
from robosr.data.engine import build


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("cli") / "ds"
    build(preset("smoke", samples=120), out)
    return out


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    capsys.readouterr()
    code = main(argv)
    got = capsys.readouterr()
    return code, got.out, got.err


def _one_error(code: int, err: str, want: str) -> None:
    assert code == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert want in lines[0], lines[0]
    assert "Traceback" not in err


BUILD_CASES = [
    (["--mix", "forward=nan,inverse=1"], "share of 'forward' must be a finite number"),
    (["--mix", "forward=inf"], "share of 'forward' must be a finite number"),
    (["--mix", "forward=-0.5,inverse=1.5"], "must be a finite number >= 0"),
    (["--mix", "forward=0.5,inverse=0.4"], "sum to 0.9; they must sum to 1"),
    (["--mix", "forward"], "is not 'type=share'"),
    (["--mix", "juggling=1"], "unknown task type 'juggling'"),
    (["--source", "not json"], "--source 'not json': not JSON"),
    (["--source", "[1, 2]"], "needs a 'name'"),
    (["--source", '{"name": "bogus"}'], "bogus"),
    (["--source", '{"name": "procedural", "nope": 1}'], "has no option 'nope'"),
    (["--source", '{"name": "procedural"}', "--source-share", "nan"], "--source-share nan"),
    (["--source", "[" * 100_000], "not JSON"),
    (["--source", '{"name": "procedural", "phrasings": ' + "9" * 5000 + "}"], "not JSON"),
    (["--source", '{"name": "virtualhome", "root": 5}'], "option 'root': expected str, got 5"),
    (["--source", '{"name": "procedural", "recover_rate": NaN}'], "expected a finite number, got nan"),
    (["--source", '{"name": "procedural", "scene": {"cubes": "x"}}'], "'scene'.cubes: expected a list"),
    (["--source", '{"name": "virtualhome", "root": "/nonexistent/vh"}'], "/nonexistent/vh"),
    (["--engine", "bogus"], "--engine 'bogus': expected one of ['local', 'ray']"),
    (["--samples", "0"], "--samples must be a positive number"),
    (["--samples", "-3"], "--samples must be a positive number"),
    (["--samples", "99999999999999999999"], "samples must be in 1..1_000_000_000"),
    (["--workers", "0"], "--workers must be >= 1"),
    (["--preset", "huge"], "unknown preset 'huge'"),
]


@pytest.mark.parametrize(("args", "want"), BUILD_CASES, ids=[" ".join(a)[:40] for a, _ in BUILD_CASES])
def test_build_rejects_bad_options(args: list[str], want: str, tmp_path: Path,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _run(["data", "build", "--out", str(tmp_path / "o"), *args], capsys)
    _one_error(code, err, want)
    assert not (tmp_path / "o").exists()  # nothing written for a rejected command


def _a_file(tmp: Path) -> Path:
    (tmp / "f").write_text("x")
    return tmp / "f"


def _under_a_file(tmp: Path) -> Path:
    return _a_file(tmp) / "sub"


def _not_empty(tmp: Path) -> Path:
    (tmp / "d").mkdir()
    (tmp / "d" / "README.md").write_text("mine")
    return tmp / "d"


OUT_CASES: list[tuple[Callable[[Path], Path], str]] = [
    (_a_file, "is a file"),
    (_under_a_file, "is not writable"),
    (_not_empty, "is not empty and holds no robosr build"),
    (lambda tmp: Path("/proc/robosr-not-writable"), "is not writable"),
]


@pytest.mark.parametrize(("where", "want"), OUT_CASES, ids=["file", "under-file", "not-empty", "not-writable"])
def test_build_rejects_bad_output_paths(where: Callable[[Path], Path], want: str, tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    out = where(tmp_path)
    code, _, err = _run(["data", "build", "--samples", "20", "--out", str(out)], capsys)
    _one_error(code, err, want)
    if out.name == "d":
        assert (out / "README.md").read_text() == "mine"


def test_binary_files_in_a_source_are_one_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root = tmp_path / "vh"
    shutil.copytree(Path(__file__).parent / "fixtures" / "virtualhome", root)
    for f in root.rglob("*"):
        if f.is_file():
            f.write_bytes(b"\x81\xff\x00 binary" * 50)
    src = json.dumps({"name": "virtualhome", "root": str(root)})
    code, _, err = _run(["data", "build", "--samples", "20", "--out", str(tmp_path / "o"), "--source", src], capsys)
    _one_error(code, err, "codec can't decode")
    assert not (tmp_path / "o").exists()


def test_build_into_a_build_with_another_config(built: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _run(["data", "build", "--samples", "120", "--seed", "3", "--out", str(built)], capsys)
    _one_error(code, err, "different config")


def _manifest(out: Path) -> Path:
    return out / ".robosr" / "manifest.json"


def _bad_manifest(text: bytes) -> Callable[[Path], None]:
    return lambda out: _manifest(out).write_bytes(text)


def _old_layout(out: Path) -> None:
    shutil.rmtree(out / ".robosr")
    (out / "manifest.json").write_text("{}")


def _chunks_not_list(out: Path) -> None:
    doc = json.loads(_manifest(out).read_text())
    doc["chunks"] = {"a": 1}
    _manifest(out).write_text(json.dumps(doc))


def _chunk_garbage(out: Path) -> None:
    doc = json.loads(_manifest(out).read_text())
    doc["chunks"][0]["files"] = [{"file": 3}]
    _manifest(out).write_text(json.dumps(doc))


MANIFEST_CASES: list[tuple[str, Callable[[Path], None], str]] = [
    ("binary", _bad_manifest(b"\x00\xff\xfe binary \x89PNG"), "not a readable manifest"),
    ("truncated", _bad_manifest(b'{"format": "robosr.dataset_manifest", "vers'), "not a readable manifest"),
    ("list", _bad_manifest(b"[1, 2, 3]"), "not a robosr dataset manifest"),
    ("deep", _bad_manifest(b"[" * 100_000 + b"]" * 100_000), "not a readable manifest"),
    ("huge int", _bad_manifest(b'{"format": "robosr.dataset_manifest", "version": ' + b"9" * 5000 + b"}"),
     "not a readable manifest"),
    ("version", _bad_manifest(b'{"format": "robosr.dataset_manifest", "version": 99}'), "manifest version 99"),
    ("chunks", _chunks_not_list, "field 'chunks' must be a list"),
    ("entry", _chunk_garbage, "chunks[0] is malformed"),
    ("old layout", _old_layout, "built by an older robosr"),
]


@pytest.mark.parametrize("command", ["verify", "stats", "build", "push"])
@pytest.mark.parametrize(("name", "damage", "want"), MANIFEST_CASES, ids=[c[0] for c in MANIFEST_CASES])
def test_corrupt_manifests_are_named(command: str, name: str, damage: Callable[[Path], None], want: str, built: Path,
                                     tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ds"
    shutil.copytree(built, out)
    damage(out)
    argv = {"verify": ["data", "verify", str(out)], "stats": ["data", "stats", str(out)],
            "build": ["data", "build", "--samples", "120", "--out", str(out)],
            "push": ["data", "push", str(out), "--repo", "me/ds"]}[command]
    code, _, err = _run(argv, capsys)
    _one_error(code, err, want)


def _write_table(path: Path, columns: dict[str, list]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.table(columns), path)


def _bad_meta(built: Path, tmp_path: Path, meta: list) -> Path:
    """A copy of the build whose first shard's ``meta`` column is replaced (the manifest dropped: hand-made data)."""
    import pyarrow.parquet as pq

    out = tmp_path / "ds"
    shutil.copytree(built, out)
    shutil.rmtree(out / ".robosr")
    shard = sorted((out / "data").glob("train-*.parquet"))[0]
    cols = pq.read_table(shard).to_pydict()
    cols["meta"] = (meta * len(cols["meta"]))[: len(cols["meta"])]
    _write_table(shard, cols)
    return out


@pytest.mark.parametrize("meta", [["not json {"], ['"a string"'], ["[1, 2]"], [None], [7]],
                         ids=["not-json", "json-string", "json-list", "null", "int-column"])
def test_a_bad_meta_column_is_reported_by_verify_and_show_still_works(meta: list, built: Path, tmp_path: Path,
                                                                      capsys: pytest.CaptureFixture[str]) -> None:
    out = _bad_meta(built, tmp_path, meta)
    code, text, err = _run(["data", "verify", str(out)], capsys)
    assert code == 1 and "Traceback" not in err, err
    assert "BAD " in text and ("schema" in text or "prompt_scene_mismatch" in text), text
    code, text, err = _run(["data", "show", str(out), "--n", "1"], capsys)
    assert code == 0 and "=== " in text, err


def test_corrupt_parquet_shards(built: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ds"
    shutil.copytree(built, out)
    shard = sorted((out / "data").glob("train-*.parquet"))[0]
    shard.write_bytes(b"\x00\x01binary garbage\xff" * 100)
    code, text, err = _run(["data", "verify", str(out)], capsys)
    assert code == 1 and "shard_damaged" in text and shard.name in text, text + err
    code, _, err = _run(["data", "show", str(out)], capsys)
    _one_error(code, err, f"{shard.name}: not a readable Parquet shard")
    code, text, _ = _run(["data", "stats", str(out)], capsys)  # from the manifest: still answers
    assert code == 0 and '"rows": 120' in text
    shutil.rmtree(out / ".robosr")
    code, text, err = _run(["data", "verify", str(out)], capsys)
    assert code == 1 and "not readable Parquet" in text, text + err


def test_foreign_parquet_in_the_data_folder(built: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ds"
    shutil.copytree(built, out)
    _write_table(out / "data" / "train-99999.parquet", {"x": [1, 2]})
    code, text, _ = _run(["data", "verify", str(out)], capsys)
    assert code == 1 and "does not list" in text
    shutil.rmtree(out / ".robosr")
    code, text, _ = _run(["data", "verify", str(out)], capsys)
    assert code == 1 and "missing columns" in text


SHOW_CASES = [
    (["--type", "fwd"], "--type 'fwd': unknown task type"),
    (["--split", "dev"], "--split 'dev'"),
    (["--n", "0"], "--n must be >= 1"),
]


@pytest.mark.parametrize(("args", "want"), SHOW_CASES, ids=[a[0] for a, _ in SHOW_CASES])
def test_show_rejects_bad_options(args: list[str], want: str, built: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _run(["data", "show", str(built), *args], capsys)
    _one_error(code, err, want)


@pytest.mark.parametrize("command", ["verify", "stats", "show", "push"])
def test_missing_folder(command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    extra = ["--repo", "me/ds"] if command == "push" else []
    code, _, err = _run(["data", command, str(tmp_path / "nowhere"), *extra], capsys)
    _one_error(code, err, "nowhere")


def test_verify_rejects_bad_rates(built: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for rate in ("nan", "0", "1.5"):
        code, _, err = _run(["data", "verify", str(built), "--sample-rate", rate], capsys)
        _one_error(code, err, "--sample-rate must be in (0, 1]")


def test_show_with_no_matching_rows_says_so(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from dataclasses import replace

    out = tmp_path / "fwd"
    build(replace(preset("smoke", samples=30), mix=(("forward", 1.0),)), out)
    code, _, err = _run(["data", "show", str(out), "--type", "inverse"], capsys)
    _one_error(code, err, "has no inverse samples")


def test_build_summary_reports_this_run_and_cpu_time(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "b"
    code, text, err = _run(["data", "build", "--samples", "60", "--out", str(out)], capsys)
    assert code == 0, err
    assert "this run: 60 samples" in text and "s CPU" in text
    code, text, err = _run(["data", "build", "--samples", "60", "--out", str(out)], capsys)
    assert code == 0 and "this run: 0 samples" in text, text + err


def test_without_pyarrow_the_build_names_the_extra(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow -> ImportError
    for argv in (["data", "build", "--samples", "20", "--out", str(tmp_path / "o")], ["data", "verify", str(tmp_path)],
                 ["data", "show", str(tmp_path)]):
        code, _, err = _run(argv, capsys)
        _one_error(code, err, "pip install 'robosr[data]'")


def test_push_command_uses_huggingface_hub(built: Path, capsys: pytest.CaptureFixture[str],
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    hub = pytest.importorskip("huggingface_hub")
    uploads: list[dict] = []

    class FakeApi:
        def __init__(self, token: str | None = None) -> None:
            pass

        def create_repo(self, repo_id: str, **kw: object) -> None:
            assert repo_id == "me/ds" and kw["repo_type"] == "dataset"

        def upload_folder(self, **kw: object) -> str:
            uploads.append(kw)
            return "https://hf.co/datasets/me/ds/commit/abc"

    monkeypatch.setattr(hub, "HfApi", FakeApi)
    code, text, err = _run(["data", "push", str(built), "--repo", "me/ds"], capsys)
    assert code == 0, err
    assert "commit/abc" in text and uploads[0]["folder_path"] == str(built)
    # an unfinished or damaged build is refused before anything is uploaded
    out = built.parent / "damaged"
    shutil.copytree(built, out)
    next((out / "data").glob("train-*.parquet")).write_bytes(b"cut")
    code, _, err = _run(["data", "push", str(out), "--repo", "me/ds"], capsys)
    _one_error(code, err, "damaged file(s)")
    assert len(uploads) == 1
