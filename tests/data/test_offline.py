"""``data export-prompts`` / ``data score-responses``: the data engine's checks score outside answers."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from robosr.cli.main import main
from robosr.data.offline import SINGLE_STEP, export_prompts, score_responses
from robosr.data.shards import iter_rows
from robosr.errors import ConfigError

pytest.importorskip("pyarrow")


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("ds") / "smoke"
    assert main(["data", "build", "--preset", "smoke", "--samples", "300", "--out", str(out)]) == 0
    return out


def _write(path: Path, answers: dict[str, str]) -> Path:
    path.write_text("".join(json.dumps({"custom_id": k, "reply": v}) + "\n" for k, v in answers.items()))
    return path


def test_reference_answers_score_one_and_wrong_ones_do_not(dataset: Path, tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    prompts = tmp_path / "prompts.jsonl"
    assert main(["data", "export-prompts", str(dataset), "--out", str(prompts), "--split", "train",
                 "--model", "m"]) == 0
    reqs = [json.loads(ln) for ln in prompts.read_text().splitlines()]
    rows = {r["sample_id"]: r for r in iter_rows(dataset)}
    assert reqs and {rows[q["custom_id"]]["task_type"] for q in reqs} == set(SINGLE_STEP)
    assert all(rows[q["custom_id"]]["split"] == "train" for q in reqs)
    q = reqs[0]
    assert q["body"]["model"] == "m" and q["body"]["messages"] == rows[q["custom_id"]]["messages"][:-1]
    refs = _write(tmp_path / "refs.jsonl", {q["custom_id"]: rows[q["custom_id"]]["reference"] for q in reqs})
    capsys.readouterr()
    assert main(["data", "score-responses", str(dataset), "--prompts", str(prompts), "--responses", str(refs),
                 "--out", str(tmp_path / "s.json")]) == 0
    s = json.loads((tmp_path / "s.json").read_text())
    assert s["overall"]["n"] == len(reqs) and s["overall"]["valid_rate"] == 1.0 and s["overall"]["exact_rate"] == 1.0
    assert "| next_action |" in capsys.readouterr().out
    # END everywhere: wrong except where the goal already holds; unanswered samples count as wrong
    ends = {q["custom_id"]: "Action: END" for q in reqs[: len(reqs) // 2]}
    s2 = score_responses(dataset, prompts, _write(tmp_path / "end.jsonl", ends))
    assert s2["overall"]["answered"] == len(ends) and s2["overall"]["valid"] < len(ends)
    problems = {w["problem"] for w in s2["wrong"]}
    assert "no_response" in problems and problems - {"no_response"}
    fwd = [q["custom_id"] for q in reqs if rows[q["custom_id"]]["task_type"] == "forward"]
    s3 = score_responses(dataset, prompts, _write(tmp_path / "f.jsonl", {fwd[0]: "(no change)"}))
    assert s3["by_type"]["forward"]["valid"] == 0
    assert any(w["problem"] == "forward_mismatch" for w in s3["wrong"])


def test_selection_and_errors(dataset: Path, tmp_path: Path) -> None:
    p = tmp_path / "p.jsonl"
    assert export_prompts(dataset, p, types=("forward",), split=None, limit=3) == 3
    with pytest.raises(ConfigError, match="unknown task type"):
        export_prompts(dataset, p, types=("fwd",))
    with pytest.raises(ConfigError, match="unknown split"):
        export_prompts(dataset, p, split="dev")
    ids = [json.loads(ln)["custom_id"] for ln in p.read_text().splitlines()]
    with pytest.raises(ConfigError, match="is not a sample of"):
        score_responses(dataset, p, _write(tmp_path / "r.jsonl", {"nope": "x"}))
    s = score_responses(dataset, p, _write(tmp_path / "r.jsonl", {ids[0]: "x"}))
    assert s["overall"] == {**s["overall"], "n": 3, "answered": 1, "valid": 0, "exact": 0}
