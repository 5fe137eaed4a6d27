"""Report size and build time (issue #13): the 180-task generated run, and a larger perturb run.

Usage:  python benchmarks/bench_viewer.py [--out /tmp/robosr-viewer-bench] [--large 100]

Runs ``interpreter`` on ``--generate 20`` (9 cells x 20 = 180 tasks, reference mode) and on
``--generate LARGE`` in perturb mode, writes each report and prints a table, then one JSON line
(``{"bench": "viewer", ...}``). The budget is :data:`robosr.viewer.SIZE_BUDGET` for the 180-task run.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from robosr.bench.runner import run_benchmark
from robosr.tasks.generate import generate_tasks
from robosr.viewer import SIZE_BUDGET, build_report


def measure(out: Path, per_cell: int, mode: str) -> dict[str, float | int | str]:
    run = out / f"gen{per_cell}-{mode}"
    run_benchmark(generate_tasks(per_cell, 0), "interpreter", {}, mode=mode, seed=0, out_dir=run)
    t0 = time.perf_counter()
    page = build_report([run], run / "report.html")
    seconds = time.perf_counter() - t0
    return {"run": run.name, "episodes": 9 * per_cell, "jsonl_bytes": (run / "episodes.jsonl").stat().st_size,
            "report_bytes": page.stat().st_size, "build_seconds": round(seconds, 3)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("/tmp/robosr-viewer-bench"))
    ap.add_argument("--large", type=int, default=100, help="tasks per cell of the perturb run (0: skip)")
    args = ap.parse_args()
    rows = [measure(args.out, 20, "reference")]
    if args.large:
        rows.append(measure(args.out, args.large, "perturb"))
    print(f"{'run':<22}{'episodes':>9}{'jsonl MB':>10}{'report MB':>11}{'ratio':>7}{'build s':>9}")
    for r in rows:
        print(f"{r['run']:<22}{r['episodes']:>9}{int(r['jsonl_bytes']) / 1e6:>10.2f}{int(r['report_bytes']) / 1e6:>11.3f}"
              f"{int(r['jsonl_bytes']) / int(r['report_bytes']):>7.1f}{r['build_seconds']:>9}")
    ok = int(rows[0]["report_bytes"]) < SIZE_BUDGET
    print(f"180-task report {'within' if ok else 'OVER'} the {SIZE_BUDGET / 1e6:.1f} MB budget")
    print(json.dumps({"bench": "viewer", "budget_bytes": SIZE_BUDGET, "within_budget": ok, "runs": rows}))


if __name__ == "__main__":
    main()
