"""``robosr view`` / the report hook of ``robosr bench gsr`` / ``--serve``'s server."""

from __future__ import annotations

import threading
import urllib.request
from pathlib import Path

import pytest

from robosr.viewer import SIZE_BUDGET
from robosr.viewer.serve import make_server


def test_bench_run_ends_by_printing_the_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from robosr.cli.main import main

    assert main(["bench", "gsr", "--agent", "interpreter", "--no-plots", "--out", str(tmp_path / "run")]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    report = tmp_path / "run" / "report.html"
    assert last.startswith(f"report: {report}") and report.is_file()
    html = report.read_text(encoding="utf-8")
    assert "http://" not in html.replace("http://www.w3.org/2000/svg", "")  # no CDN, nothing fetched
    assert "https://" not in html
    assert report.stat().st_size < SIZE_BUDGET


def test_view_one_and_two_runs(sample_runs: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from robosr.cli.main import main

    out = tmp_path / "r.html"
    assert main(["view", str(sample_runs["random"]), "--out", str(out)]) == 0
    assert out.is_file() and "wrote" in capsys.readouterr().out
    assert main(["view", str(sample_runs["random"]), str(sample_runs["interp"]), "--out", str(out)]) == 0
    assert main(["view", str(tmp_path / "nope")]) == 2
    assert "no episodes.jsonl" in capsys.readouterr().err
    three = [str(sample_runs["random"])] * 3
    assert main(["view", *three]) == 2


def test_server_answers_on_loopback_only(tmp_path: Path) -> None:
    page = tmp_path / "report.html"
    page.write_text("<html>hello</html>", encoding="utf-8")
    server = make_server(page, 0)
    host, port = server.server_address[:2]
    assert host == "127.0.0.1"
    t = threading.Thread(target=server.serve_forever, daemon=True)
    t.start()
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/") as r:
            assert r.read() == b"<html>hello</html>"
        with pytest.raises(urllib.error.HTTPError):
            urllib.request.urlopen(f"http://127.0.0.1:{port}/etc/passwd")
    finally:
        server.shutdown()
        server.server_close()
        t.join(5)
