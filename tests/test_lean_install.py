"""With only the core installed, commands say which extra they need instead of tracebacks.

Each check runs in a fresh interpreter where every heavy module is blocked
(``sys.modules[name] = None`` makes any import of it fail, as on a lean install).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from robosr.errors import MissingDependencyError
from robosr.extras import EXTRAS, available, missing, require

ROOT = Path(__file__).resolve().parents[1]
HEAVY = sorted({m for mods in EXTRAS.values() for m in mods} | {"numpy"})
LEAN = ("import sys\n"
        f"for m in {HEAVY!r}:\n"
        "    sys.modules[m] = None\n"
        "from robosr.cli.main import main\n"
        "sys.exit(main(sys.argv[1:]))\n")


def lean(tmp_path: Path, *argv: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-c", LEAN, *argv], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=300)


def test_bench_gsr_prints_tables_and_skips_plots(tmp_path: Path) -> None:
    proc = lean(tmp_path, "bench", "gsr", "--agent", "interpreter", "--out", "run")
    assert proc.returncode == 0, proc.stderr
    assert "| interpreter | reference |" in proc.stdout and "Traceback" not in proc.stderr
    notes = [ln for ln in proc.stderr.splitlines() if "matplotlib" in ln]
    assert notes == ["note: matplotlib is not installed, so no plots are written (pip install 'robosr[bench]')"]
    run = tmp_path / "run"
    assert json.loads((run / "summary.json").read_text())["overall"]["n"] == 9
    assert (run / "table.md").exists() and not list(run.glob("*.png"))
    assert lean(tmp_path, "view", "run").returncode == 0 and (run / "report.html").exists()  # the viewer is core


@pytest.mark.parametrize(("argv", "extra"), [
    (("data", "build", "--out", "ds"), "data"),
    (("data", "show", "ds"), "data"),
    (("train", "sft", "--config", "tiny_sft", "--dry-run"), "training"),
    (("plan", "--engine", "fd", "--number", "1"), "planning"),
    (("draw", "--configs", str(ROOT / "src/robosr/tasks/gsr/data/saved_configs_sample.yaml"), "--number", "180",
      "--out", "scene.png"), "bench"),
])
def test_commands_name_their_extra(tmp_path: Path, argv: tuple[str, ...], extra: str) -> None:
    proc = lean(tmp_path, *argv)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr and f"pip install 'robosr[{extra}]'" in proc.stderr.splitlines()[-1]


def test_require_and_available(monkeypatch: pytest.MonkeyPatch) -> None:
    assert available("json") and not available("no_such_module_zz")
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    assert missing("bench") == ["matplotlib"] and not available("matplotlib")
    with pytest.raises(MissingDependencyError, match=r"plots needs the 'bench' extra \(matplotlib not installed\)"):
        require("bench", "plots")
    with pytest.raises(KeyError):
        missing("nope")
