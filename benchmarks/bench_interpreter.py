"""Interpreter agent: Task Progress per cell on the bundled sample, procedural suites and paraphrases.

    python benchmarks/bench_interpreter.py [--per-cell 20] [--seeds 0 1 2]

Prints one table row per (suite, mode, instructions) with official / strict TP per cell, the
number of state-consistency corrections, and wall time.  Uses robosr.bench.runner.run_episode.
"""

from __future__ import annotations

import argparse
import json
import time
from collections import defaultdict
from pathlib import Path

from robosr.agents.base import build_agent
from robosr.bench.runner import run_episode
from robosr.tasks.generate import ALL_CELLS, generate_tasks
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.tasks.paraphrase import paraphrase

HERE = Path(__file__).resolve().parent


def evaluate(name, tasks, mode, seed, instructions=None):
    t0 = time.perf_counter()
    off, strict = defaultdict(list), defaultdict(list)
    corrections = 0
    for t in tasks:
        agent = build_agent("interpreter")
        rec = run_episode(t, agent, mode=mode, seed=seed, instruction=(instructions or {}).get(t.number))
        off[t.cell].append(rec.official_progress)
        strict[t.cell].append(rec.strict_progress)
        corrections += len(agent.corrections)
    dt = time.perf_counter() - t0
    cells = [f"{s}/{lv}" for s, lv in ALL_CELLS]
    row = " ".join(f"{sum(off[c]) / len(off[c]):.2f}/{sum(strict[c]) / len(strict[c]):.2f}" if off[c] else "  -  "
                   for c in cells)
    worst = min(min(sum(v) / len(v) for v in d.values()) for d in (off, strict))
    print(f"{name:34s} {mode:9s} {row}  min {worst:.3f}  corr {corrections:4d}  {dt:6.2f}s ({len(tasks)} tasks)")
    return worst


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--per-cell", type=int, default=20)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    args = ap.parse_args()
    print("cells: " + " ".join(f"{s}/{lv}" for s, lv in ALL_CELLS) + "   (official/strict TP)")
    sample = load_gsr_tasks(sample_configs_path())
    hand = {int(k): v for k, v in json.loads((HERE / "paraphrases.json").read_text()).items()}
    for mode in ("reference", "perturb"):
        evaluate("bundled sample", sample, mode, 0)
        evaluate("bundled sample, hand paraphrases", sample, mode, 0, hand)
    for seed in args.seeds:
        tasks = generate_tasks(args.per_cell, seed)
        para_a = {t.number: paraphrase(t, seed, "a") for t in tasks}
        para_b = {t.number: paraphrase(t, seed, "b") for t in tasks}
        alt = {t.number: t.phrasings[1 + seed % (len(t.phrasings) - 1)] for t in tasks}
        for mode in ("reference", "perturb"):
            evaluate(f"generated seed {seed}", tasks, mode, seed)
            evaluate(f"generated seed {seed}, alt phrasing", tasks, mode, seed, alt)
            evaluate(f"generated seed {seed}, paraphrases a", tasks, mode, seed, para_a)
            evaluate(f"generated seed {seed}, held-out b", tasks, mode, seed, para_b)


if __name__ == "__main__":
    main()
