"""Goal parsers: Task Progress and goal accuracy per parser, per cell, in- vs held-out phrasings.

    python benchmarks/bench_goals.py [--parsers rules model cascade] [--per-cell 2] [--seeds 0]
                                     [--spec-samples 40] [--adapter DIR] [--data runs/goals/data]
                                     [--model-opt quantize=int8] [--suites ...]
                                     [--show-failures N]

Suites:
  * ``original``     the bundled GSR sample and generated tasks with their own instructions;
  * ``held-out-b``   the same generated tasks with ``paraphrase(..., "b")`` (test-only phrasings:
                     nothing in goal_spec data or in the rules is derived from them);
  * ``in-construction`` / ``held-out-construction`` / ``held-out-family``: goal_spec ``test`` rows
                     (``heldout`` = none / construction / family), scenes never trained on; rows whose
                     own goal no plan reaches (over a box's capacity) are skipped, and so are held-out
                     constructions of the held-out family (held out twice, they measure neither);
  * ``in-structures``  (opt-in) in-construction rows that are passive or carry a relative clause or an
                     ordinal drawer reference: the structures the first three training stages held out.
For benchmark tasks TP is the official Task Progress of a ``goal-planner`` episode (reference mode);
for goal_spec rows it is the progress of the sample's goal after executing the A* plan of the parsed
goal.  GA = goal accuracy (:func:`robosr.bench.goal_accuracy.goal_accuracy`); ms = mean parse time.
goal_spec suites also print GA per sentence construction and recorded feature (ordinal drawer,
relative clause, "ones" anaphora), so a held-out construction can be read on its own.
"""

from __future__ import annotations

import argparse
import json
import time
from collections import defaultdict
from itertools import islice

from robosr.agents.goal_planner import GoalPlannerAgent
from robosr.agents.goalparse import build_parser
from robosr.agents.goalparse.base import GOAL_PARSERS
from robosr.bench.goal_accuracy import goal_accuracy
from robosr.bench.runner import run_episode
from robosr.cli.bench import coerce_fields
from robosr.data.goal_spec import HELD_OUT_FAMILIES
from robosr.errors import GoalError
from robosr.planning.search import PlanStatus, plan
from robosr.schema.jsonio import loads as graph_loads
from robosr.tasks.generate import generate_tasks
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.tasks.paraphrase import paraphrase
from robosr.world.goal_ground import compact_goal
from robosr.world.goal_io import goal_from_json
from robosr.world.goal_text import render_goal
from robosr.world.goals import ground
from robosr.world.model import World


class _Timed:
    def __init__(self, parser) -> None:  # type: ignore[no-untyped-def]
        self.parser, self.name, self.seconds, self.calls = parser, parser.name, 0.0, 0

    def parse(self, instruction, graph):  # type: ignore[no-untyped-def]
        t0 = time.perf_counter()
        out = self.parser.parse(instruction, graph)
        self.seconds += time.perf_counter() - t0
        self.calls += 1
        return out


def _row(label: str, parser: str, cells: dict[str, list[tuple[float, bool]]], timed: _Timed,
         answered: list[bool]) -> None:
    parts = []
    for cell in sorted(cells):
        v = cells[cell]
        parts.append(f"{cell} {sum(tp for tp, _ in v) / len(v):.2f}/{sum(ga for _, ga in v) / len(v):.2f}")
    allv = [x for v in cells.values() for x in v]
    ms = 1000 * timed.seconds / max(1, timed.calls)
    ok = [ga for (_, ga), a in zip(allv, answered) if a]
    prec = f"{sum(ok) / len(ok):.3f}" if ok else "  -  "
    print(f"{label:24s} {parser:8s} n={len(allv):3d} answered {len(ok):3d} precision {prec} TP {sum(tp for tp, _ in allv) / max(1, len(allv)):.3f} "
          f"GA {sum(ga for _, ga in allv) / max(1, len(allv)):.3f} min-cell-TP "
          f"{min(sum(tp for tp, _ in v) / len(v) for v in cells.values()):.2f}  {ms:6.0f} ms/parse | "
          + "  ".join(parts), flush=True)


def _miss(tag: str, instruction: str, expected: str, gp, graph) -> None:  # type: ignore[no-untyped-def]
    said = (render_goal(compact_goal(gp.goal, graph)) if gp is not None and gp.goal is not None
            else f"refused: {gp.reason.value if gp is not None and gp.reason else '?'}")
    print(f"  miss [{tag}] {instruction!r}\n       expected {expected!r}\n       parsed   {said!r}", flush=True)


def bench_tasks(label, tasks, instructions, timed, seed, show_failures=0):  # type: ignore[no-untyped-def]
    cells: dict[str, list[tuple[float, bool]]] = defaultdict(list)
    answered: list[bool] = []
    for t in sorted(tasks, key=lambda t: t.cell):
        agent = GoalPlannerAgent(timed)
        rec = run_episode(t, agent, mode="reference", seed=seed, instruction=instructions.get(t.number))
        gp = agent.goal_parse
        ga = goal_accuracy(gp.goal if gp else None, t.goal, t.graph).correct
        if not ga and show_failures > 0:
            show_failures -= 1
            _miss(t.cell, instructions.get(t.number) or t.instruction, render_goal(compact_goal(t.goal, t.graph)),
                  gp, t.graph)
        cells[t.cell].append((rec.official_progress, ga))
        answered.append(gp is not None and gp.ok)
    _row(label, timed.name, cells, timed, answered)


def bench_spec(label, rows, timed, show_failures=0):  # type: ignore[no-untyped-def]
    cells: dict[str, list[tuple[float, bool]]] = defaultdict(list)
    by_construction: dict[str, list[bool]] = defaultdict(list)
    answered: list[bool] = []
    for r in sorted(rows, key=lambda r: r["family"]):
        graph = graph_loads(r["scene_graph"])
        ref = goal_from_json(json.loads(r["goal"]))
        gp = timed.parse(r["instruction"], graph)
        tp = 0.0
        if gp.goal is not None:
            world = World(graph)
            try:
                res = plan(world, ground(gp.goal, world, graph), world.initial, max_expansions=100_000)
            except GoalError:
                res = None
            if res is not None and res.status is PlanStatus.SOLVED:
                s = world.initial
                for a in res.actions:
                    s = world.apply(s, a).state
                tp = ground(ref, world, graph).evaluate(s).progress
        ga = goal_accuracy(gp.goal, ref, graph).correct
        meta = json.loads(r["meta"])
        if not ga and show_failures > 0:
            show_failures -= 1
            _miss(meta["construction"], r["instruction"], r["reference"], gp, graph)
        cells[r["family"]].append((tp, ga))
        for c in {meta["construction"], *meta["features"]}:
            by_construction[c].append(ga)
        answered.append(gp.ok)
    _row(label, timed.name, cells, timed, answered)
    print(f"{'':24s} {timed.name:8s} GA by construction/feature: " + "  ".join(
        f"{c} {sum(v) / len(v):.2f} ({len(v)})" for c, v in sorted(by_construction.items())), flush=True)


def _structured(row: dict) -> bool:
    meta = json.loads(row["meta"])
    return meta["construction"] == "passive" or bool({"relative_clause", "ordinal_position"} & set(meta["features"]))


def _reachable(row: dict) -> bool:
    """The row's own goal can be reached (data built before the capacity check has a few that cannot)."""
    graph = graph_loads(row["scene_graph"])
    world = World(graph)
    ref = goal_from_json(json.loads(row["goal"]))
    return plan(world, ground(ref, world, graph), world.initial, max_expansions=100_000).status is PlanStatus.SOLVED


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--parsers", nargs="+", default=["rules", "model", "cascade"])
    ap.add_argument("--per-cell", type=int, default=2)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--spec-samples", type=int, default=40, help="goal_spec test rows per held-out kind")
    ap.add_argument("--data", default="runs/goals/data/goal_spec.parquet")
    ap.add_argument("--adapter", default="", help="model parser adapter (default: the shipped one)")
    ap.add_argument("--model-opt", action="append", default=[], metavar="KEY=VALUE",
                    help="another model parser option, e.g. quantize=int8 or threads=1 (model parser only)")
    ap.add_argument("--show-failures", type=int, default=0, metavar="N",
                    help="print the first N tasks or goal_spec rows per suite whose parsed goal is wrong")
    ap.add_argument("--suites", nargs="+", default=["original", "held-out-b", "in-construction",
                                                     "held-out-construction", "held-out-family"])
    args = ap.parse_args()
    spec: dict[str, list[dict]] = {}
    # which goal_spec test rows each suite takes; a held-out construction on a held-out family is held
    # out twice and measures neither, so it is left out
    kinds = {"in-construction": lambda r: r["heldout"] == "none",
             "held-out-construction": lambda r: r["heldout"] == "construction"
             and r["family"] not in HELD_OUT_FAMILIES,
             "held-out-family": lambda r: r["heldout"] == "family",
             # the structures stages 1-3 held out and stage 4 trains on
             "in-structures": lambda r: r["heldout"] == "none" and _structured(r)}
    if any(s in kinds for s in args.suites):
        import pyarrow.parquet as pq

        test = [r for r in pq.read_table(args.data).to_pylist() if r["split"] == "test"]
        for suite, takes in kinds.items():
            if suite in args.suites:  # lazily: A* checks reachability only until the suite is full
                spec[suite] = list(islice((r for r in test if takes(r) and _reachable(r)), args.spec_samples))
    print("cells: TP/GA per cell (GCG/SAS/SOD x level for tasks; goal family for goal_spec rows)")
    for name in args.parsers:
        opts: dict[str, object] = {}
        if name == "model":
            opts = {"adapter": args.adapter} if args.adapter else {}
            opts |= coerce_fields(GOAL_PARSERS.get("model"), args.model_opt, owner="goal parser 'model'",
                                  what="model parser", flag="--model-opt")
        timed = _Timed(build_parser(name, **opts))
        for seed in args.seeds:
            tasks = generate_tasks(args.per_cell, seed)
            if "original" in args.suites:
                if seed == args.seeds[0]:
                    bench_tasks("original: bundled", load_gsr_tasks(sample_configs_path()), {}, timed, 0,
                                args.show_failures)
                bench_tasks(f"original: seed {seed}", tasks, {}, timed, seed, args.show_failures)
            if "held-out-b" in args.suites:
                bench_tasks(f"held-out-b: seed {seed}", tasks, {t.number: paraphrase(t, seed, "b") for t in tasks},
                            timed, seed, args.show_failures)
        for suite, rows in spec.items():
            if suite in args.suites and rows:
                bench_spec(suite, rows, timed, args.show_failures)


if __name__ == "__main__":
    main()
