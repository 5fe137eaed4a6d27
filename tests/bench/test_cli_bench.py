"""``robosr bench gsr`` / ``robosr bench compare`` in-process on the bundled sample."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from robosr.cli.bench import coerce_options
from robosr.cli.main import main
from robosr.errors import ConfigError


def test_bench_gsr_planner_on_the_sample(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    assert main(["bench", "gsr", "--agent", "planner", "--out", str(out), "--no-plots"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["overall"]["task_progress"] == 1.0 and s["overall"]["n"] == 9
    printed = capsys.readouterr().out
    assert "| planner † | reference (gsr) | 1.00" in printed
    # a second invocation resumes: nothing is redone
    before = (out / "episodes.jsonl").read_text()
    assert main(["bench", "gsr", "--agent", "planner", "--out", str(out), "--no-plots"]) == 0
    assert (out / "episodes.jsonl").read_text() == before


def test_bench_gsr_options_instructions_and_compare(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    para = tmp_path / "para.json"
    para.write_text(json.dumps({"1": "place every red cube inside the blue box", "999": "unused"}))
    r = tmp_path / "random"
    code = main(["bench", "gsr", "--agent", "random", "-O", "seed=7", "-O", "end_probability=0.5",
                 "--mode", "feedback", "--max-steps", "5", "--instructions", str(para), "--out", str(r),
                 "--no-plots"])
    assert code == 0
    err = capsys.readouterr().err
    assert "999" in err
    run = json.loads((r / "run.json").read_text())
    assert run["options"] == {"seed": 7, "end_probability": 0.5} and run["max_steps"] == 5
    first = json.loads((r / "episodes.jsonl").read_text().splitlines()[0])
    assert first["instruction"] == "place every red cube inside the blue box" and first["mode"] == "feedback"
    p = tmp_path / "planner"
    assert main(["bench", "gsr", "--agent", "planner", "--mode", "perturb", "--seed", "3", "--workers", "1",
                 "--out", str(p), "--no-plots"]) == 0
    capsys.readouterr()
    table = tmp_path / "cmp.md"
    assert main(["bench", "compare", str(p), str(r), "--out", str(table)]) == 0
    text = capsys.readouterr().out
    assert "| planner | planner † | perturb |" in text and "| random | random | feedback |" in text
    assert table.read_text().strip() == text.strip()


def test_bench_gsr_errors_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "gsr", "--agent", "nobody", "--out", str(tmp_path / "a")]) == 2
    assert "unknown agent 'nobody'" in capsys.readouterr().err
    assert main(["bench", "gsr", "--agent", "planner", "-O", "max_expansions=lots", "--out",
                 str(tmp_path / "b")]) == 2
    assert "expected int" in capsys.readouterr().err
    assert main(["bench", "gsr", "--agent", "planner", "--mode", "chaos", "--out", str(tmp_path / "c"),
                 "--no-plots"]) == 2
    bad = tmp_path / "bad.json"
    bad.write_text('["not", "a", "mapping"]')
    assert main(["bench", "gsr", "--agent", "planner", "--instructions", str(bad), "--out", str(tmp_path / "d")]) == 2
    assert "config numbers" in capsys.readouterr().err


def test_generate_runs_procedural_suites_when_available(tmp_path: Path) -> None:
    try:
        import robosr.tasks.generate  # noqa: F401
    except ModuleNotFoundError:
        assert main(["bench", "gsr", "--generate", "1", "--agent", "planner", "--out", str(tmp_path)]) == 2
        return
    assert main(["bench", "gsr", "--generate", "1", "--seed", "2", "--agent", "planner", "--out", str(tmp_path),
                 "--no-plots"]) == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["overall"]["n"] == 9 and len(s["cells"]) == 9 and s["overall"]["task_progress"] == 1.0


def test_coerce_options_uses_the_config_field_types() -> None:
    assert coerce_options("llm", ["model=qwen3-8b", "temperature=0.7", "retries=2", "seed=none",
                                  "base-url=http://h:1/v1"]) == {
        "model": "qwen3-8b", "temperature": 0.7, "retries": 2, "seed": None, "base_url": "http://h:1/v1"}
    with pytest.raises(ConfigError, match="key=value"):
        coerce_options("planner", ["max_expansions"])
    with pytest.raises(ConfigError, match="no option 'speed'"):
        coerce_options("planner", ["speed=3"])
    from robosr.agents.goalparse.base import GOAL_PARSERS
    from robosr.cli.bench import coerce_fields

    model = GOAL_PARSERS.get("model")
    assert coerce_fields(model, ["threads=1", "constrained=false", "quantize=int8"], owner="goal parser 'model'",
                         what="model parser", flag="--model-opt") == {"threads": 1, "constrained": False,
                                                                      "quantize": "int8"}
    with pytest.raises(ConfigError, match="--model-opt expects key=value"):
        coerce_fields(model, ["threads"], owner="goal parser 'model'", what="model parser", flag="--model-opt")


def test_default_run_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["bench", "gsr", "--agent", "planner", "--mode", "feedback", "--seed", "4", "--no-plots"]) == 0
    assert json.loads((tmp_path / "runs" / "planner-feedback-seed4" / "summary.json").read_text())["seed"] == 4
