"""Lint, types and import hygiene run as tests (DEVELOPERS.md: ruff + mypy are part of CI)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("torch", "transformers", "trl", "peft", "ray", "pyarrow", "datasets", "matplotlib", "unified_planning")
LIGHT = ("robosr", "robosr.schema", "robosr.world", "robosr.tasks", "robosr.planning", "robosr.prompts",
         "robosr.agents")


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=300)


def test_ruff() -> None:
    proc = _run("-m", "ruff", "check", "src", "tests")
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_mypy() -> None:
    proc = _run("-m", "mypy")  # packages and options from pyproject.toml
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_core_imports_stay_light() -> None:
    code = (
        "import sys\n"
        f"for m in {LIGHT!r}:\n"
        "    __import__(m)\n"
        f"print(__import__('json').dumps(sorted(m for m in sys.modules if m.split('.')[0] in {HEAVY!r})))\n"
    )
    proc = _run("-c", code)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout) == []
