"""Provenance: version, commit (or None outside a checkout), date, Python, package versions; ``--version``."""

from __future__ import annotations

import datetime as dt
import json
import subprocess
import sys
from pathlib import Path

import pytest

import robosr
from robosr.cli.main import main
from robosr.provenance import git_commit, package_versions, provenance

ROOT = Path(__file__).resolve().parents[1]


def test_provenance_block() -> None:
    p = provenance()
    assert p["robosr"] == robosr.__version__
    assert p["python"] == ".".join(map(str, sys.version_info[:3]))
    assert dt.datetime.fromisoformat(p["date"]).tzinfo is not None
    assert p["packages"]["typer"] and "no-such-package" not in package_versions(("no-such-package", "rich"))
    json.dumps(p)  # JSON-serialisable as recorded
    if (ROOT / ".git").exists():
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
        assert p["git"]["commit"] == head and isinstance(p["git"]["dirty"], bool)


def test_no_git_is_none(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    assert git_commit(tmp_path) is None  # not a checkout
    monkeypatch.setenv("PATH", str(tmp_path))  # no git executable at all
    git_commit.cache_clear()
    try:
        assert git_commit() is None
        assert provenance()["git"] is None
    finally:
        git_commit.cache_clear()


def test_summary_records_provenance(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "gsr", "--agent", "planner", "--out", str(tmp_path / "r"), "--no-plots"]) == 0
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert s["provenance"]["robosr"] == robosr.__version__ and "rich" in s["provenance"]["packages"]
    capsys.readouterr()


def test_version_flag(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.startswith(f"robosr {robosr.__version__}")
