"""The benchmark script keeps working (a tiny configuration; the figures themselves are printed, not tested)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

from robosr.planning.search import plan_graph
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_runner.py"


def test_overhead_measurement_runs_on_the_sample() -> None:
    spec = importlib.util.spec_from_file_location("bench_runner_script", SCRIPT)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    tasks = load_gsr_tasks(sample_configs_path())
    m = mod.overhead(tasks, "reference", 1)
    planned = sum(len(plan_graph(t.graph, t.goal).texts) for t in tasks)
    assert m["turns"] == planned + len(tasks)  # every planned command, then one END per task
    assert 0 < m["loop_us"] < m["total_us"] and m["setup_us"] > 0 and m["scoring_us"] > 0
    big, source = mod.gsr_sized_tasks(0)
    assert len(big) == 180 and len({t.id for t in big}) == 180 and source
