"""The ft preset: k planner trajectories per GSR cell of generated tasks, never the evaluation tasks."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import pytest

from robosr.data.config import BuildConfig, ft_preset, preset
from robosr.data.records import scene_key
from robosr.data.sources.gsr_cells import GsrCellsConfig
from robosr.errors import ConfigError
from robosr.tasks.generate import generate_tasks
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path


def _rows(out: Path) -> list[dict]:  # type: ignore[type-arg]
    pq = pytest.importorskip("pyarrow.parquet")
    rows = []
    for f in sorted(out.rglob("*.parquet")):
        rows.extend(pq.read_table(f).to_pylist())
    return rows


def test_ft_build_has_k_trajectories_per_cell_all_train_and_every_sample_type(tmp_path: Path) -> None:
    from robosr.data.engine import build

    cfg = ft_preset(2)
    assert cfg.max_units == 18 and cfg.preset == "ft2"
    assert BuildConfig.from_json(json.loads(json.dumps(cfg.to_json()))) == cfg
    build(cfg, tmp_path)
    rows = _rows(tmp_path)
    per_cell = Counter(json.loads(r["meta"])["cell"] if "cell" in json.loads(r["meta"]) else r["family"]
                       for r in {r["trajectory_id"]: r for r in rows if r["task_type"] == "next_action"}.values())
    assert len(per_cell) == 9 and set(per_cell.values()) == {2}, per_cell
    assert {r["split"] for r in rows} == {"train"}
    assert {r["task_type"] for r in rows} >= {"next_action", "forward", "inverse", "goal_interp", "scene_to_text"}
    assert {r["source"] for r in rows} == {"gsr_cells"}


def test_ft_tasks_are_never_the_evaluation_tasks() -> None:
    src = GsrCellsConfig(per_cell=3).build()
    import random

    keys = set()
    for i in range(27):
        unit = src.unit(i, random.Random(i))
        assert unit is not None
        keys.add(unit[0][0].scene_key)
    evaluation = {scene_key(t.graph) for t in load_gsr_tasks(sample_configs_path())}
    evaluation |= {scene_key(t.graph) for t in generate_tasks(3, 0)}  # what the experiments evaluate on
    assert len(keys) == 27 and not keys & evaluation
    assert src.unit(27, random.Random(0)) is None  # k per cell, no more


def test_ft_preset_refuses_an_evaluation_seed_and_extra_sources() -> None:
    with pytest.raises(ConfigError, match="evaluation seed"):
        GsrCellsConfig(task_seed=0).build()
    with pytest.raises(ConfigError, match="own source"):
        preset("ft", sources=((GsrCellsConfig(), 1.0),))
    assert preset("ft", per_cell=36).max_units == 324
