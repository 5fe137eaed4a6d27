"""The README's commands are the ones CI runs and the CLI provides."""

from __future__ import annotations

import json
import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _bash_lines() -> list[str]:
    blocks = re.findall(r"```bash\n(.*?)```", README, flags=re.S)
    return [ln.strip() for b in blocks for ln in b.splitlines() if ln.strip() and not ln.strip().startswith("#")]


def _ci_command() -> str:
    lines = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()]
    runs = [ln for ln in lines if "python -m pytest" in ln and not ln.startswith("#")]
    assert len(runs) == 1, runs
    return runs[0]


def test_readme_test_command_is_what_ci_runs() -> None:
    tests = [ln for ln in _bash_lines() if "python -m pytest" in ln]
    assert len(tests) == 1, tests
    assert tests[0] == _ci_command()


def test_readme_main_command_exists(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    setup = [ln for ln in _bash_lines() if "pip install" in ln and "python -m pytest" not in ln]
    assert len(setup) == 1, setup
    main_cmd = setup[0].rsplit("&&", 1)[1].split()
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["scripts"]
    assert main_cmd[0] in scripts and scripts[main_cmd[0]] == "robosr.cli.main:main"
    from robosr.cli.main import main

    assert main([*main_cmd[1:], "--out", str(tmp_path / "run")]) == 0
    out = capsys.readouterr().out
    assert "| interpreter | reference (gsr) |" in out  # the paper-style table
    summary = json.loads((tmp_path / "run" / "summary.json").read_text(encoding="utf-8"))
    assert summary["overall"]["n"] == 9 and summary["overall"]["task_progress"] >= 0.95


def test_readme_cli_examples_are_real_commands(capsys: pytest.CaptureFixture[str]) -> None:
    from robosr.cli.main import main

    for ln in _bash_lines():
        if not ln.startswith("robosr "):
            continue
        words = ln.split("#", 1)[0].split()
        sub = [w for w in words[1:] if not w.startswith("-") and "." not in w and not w.isdigit()]
        assert main([*sub, "--help"]) == 0, ln
    capsys.readouterr()


def test_readme_python_example_runs(capsys: pytest.CaptureFixture[str]) -> None:
    blocks = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    assert blocks
    for code in blocks:
        exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "('move red_cube1 in blue_box',)" in out
