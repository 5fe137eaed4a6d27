"""Small real runs (the 9 bundled GSR configs) shared by the viewer tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from robosr.bench.runner import run_benchmark
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path


@pytest.fixture(scope="session")
def sample_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """``random`` in feedback mode (refusals, failures) and ``interpreter`` in perturb mode (perturbations)."""
    tasks = load_gsr_tasks(sample_configs_path())
    root = tmp_path_factory.mktemp("viewer-runs")
    run_benchmark(tasks, "random", {"seed": 3}, mode="feedback", seed=0, out_dir=root / "random")
    run_benchmark(tasks, "interpreter", {}, mode="perturb", seed=0, out_dir=root / "interp")
    return {"random": root / "random", "interp": root / "interp"}
