"""``robosr data stats`` length histograms: characters from the manifest, tokens with --tokenizer."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from robosr.data.lengths import histogram, render_histogram


@given(st.dictionaries(st.integers(0, 5000), st.integers(1, 50), min_size=1, max_size=40))
def test_histogram_bins_cover_every_sample_once(counts: dict[int, int]) -> None:
    bins = histogram(counts)
    assert sum(c for _, _, c in bins) == sum(counts.values())
    assert bins[0][0] <= min(counts) and max(counts) < bins[-1][1]
    assert len(bins) <= 25 and all(hi - lo == bins[0][1] - bins[0][0] for lo, hi, _ in bins)
    text = render_histogram("x", counts, "tokens")
    assert f"n={sum(counts.values())}" in text and f"max={max(counts)}" in text


def test_stats_prints_character_and_token_histograms(tmp_path: Path) -> None:
    pytest.importorskip("pyarrow")
    from typer.testing import CliRunner

    from robosr.cli.main import app
    from robosr.data.shards import iter_rows

    out = tmp_path / "ds"
    r = CliRunner()
    assert r.invoke(app, ["data", "build", "--preset", "smoke", "--samples", "60", "--out", str(out)]).exit_code == 0
    res = r.invoke(app, ["data", "stats", str(out)])
    assert res.exit_code == 0, res.output
    assert "forward prompt (characters, 64-char buckets): n=" in res.output
    pytest.importorskip("transformers")
    pytest.importorskip("tokenizers")
    from robosr.training.models import train_tiny_tokenizer

    rows = list(iter_rows(out))
    tok = train_tiny_tokenizer((m["content"] for row in rows for m in row["messages"]), tmp_path / "tok", vocab_size=400)
    png = tmp_path / "len.png"
    res = r.invoke(app, ["data", "stats", str(out), "--tokenizer", str(tmp_path / "tok"), "--plot", str(png)])
    assert res.exit_code == 0, res.output
    fwd = [row for row in rows if row["task_type"] == "forward"]
    answers = sorted(len(tok.encode(row["messages"][-1]["content"], add_special_tokens=False)) for row in fwd)
    assert f"forward answer (tokens, tok): n={len(fwd)} " in res.output
    assert f"max={answers[-1]}" in res.output.split("forward answer (tokens, tok)")[1].splitlines()[0]
    assert png.read_bytes()[:4] == b"\x89PNG"
    bad = r.invoke(app, ["data", "stats", str(out), "--tokenizer", str(tmp_path / "missing")])
    assert bad.exit_code != 0
