"""Shared fixtures: data-engine-schema rows from planner trajectories of the bundled GSR sample."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path


@pytest.fixture(scope="session")
def rows() -> list[dict[str, Any]]:
    from robosr.training.data import trajectory_rows

    return trajectory_rows(load_gsr_tasks(sample_configs_path())[:4])


@pytest.fixture(scope="session")
def parquet(rows: list[dict[str, Any]], tmp_path_factory: pytest.TempPathFactory) -> Path:
    pytest.importorskip("pyarrow")
    from robosr.training.data import write_rows

    return write_rows(rows, tmp_path_factory.mktemp("data") / "train.parquet")
