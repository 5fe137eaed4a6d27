"""Core performance figures (issue #2): world-model throughput, goal checks, planning vs. Fast Downward.

Usage:  python benchmarks/bench_core.py [--seconds 2] [--repeat 3] [--no-fd] [--json-only]

Prints a small table, then one JSON line (``{"bench": "core", ...}``) with every figure.
Everything runs in this one process on one core, except Fast Downward, which
unified-planning runs as a subprocess (its time is included: it is what a user
of the baseline pays).
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

from robosr.planning.search import plan
from robosr.schema.wire import from_wire
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.world.commands import parse_command
from robosr.world.goals import Assignment, Goal, GroundGoal, Located, NotLocated, Selector, ground
from robosr.world.model import Action, Outcome, State, World

CAB = "short_cabinet"
LOW, MID, HIGH = f"{CAB}/drawer_low", f"{CAB}/drawer_middle", f"{CAB}/drawer_high"
SMALL = ("red_cube1", "red_cube2", "blue_cube1", "yellow_cube1", "green_cube1", "white_cube1",
         "red_mug1", "blue_mug1", "yellow_mug1", "milk", "ketchup", "popcorn")
CONTAINERS = ("red_box", "blue_box", "yellow_lid_box", LOW)


def scene_20() -> World:
    """A GSR-style 20-node scene: table, two boxes (one stacked), a lid box, a 3-drawer cabinet, 12 small objects."""
    nodes = ["table", "red_box", "blue_box", "yellow_lid_box(open)", CAB, f"{LOW}(open)", f"{MID}(closed)",
             f"{HIGH}(closed)", *SMALL]
    edges = ["red_box(on)table", "blue_box(on)table", "yellow_lid_box(on)table", f"{CAB}(on)table",
             *(f"{o}(on)table" for o in SMALL)]
    world = World(from_wire(nodes, edges))
    assert len(world.names) == 20
    return world


def action_cycle(world: World) -> tuple[Action, ...]:
    """Commands valid in sequence that return the scene to its initial state (so the cycle repeats)."""
    texts: list[str] = []
    for k, o in enumerate(SMALL):
        a, b = CONTAINERS[k % 4], CONTAINERS[(k + 1) % 4]
        texts += [f"move {o} in {a}", f"move {o} in {b}", f"move {o} to table"]
        if k % 3 == 0:
            texts += ["close yellow_lid_box", "open yellow_lid_box"]
    acts = []
    for t in texts:
        act = world.resolve(parse_command(t))
        assert isinstance(act, Action), t
        acts.append(act)
    s = world.initial
    for t, a in zip(texts, acts):
        out = world.apply(s, a)
        if not out.ok or out.note is not None:
            raise SystemExit(f"benchmark cycle is broken at {t!r}: {out.message}")
        s = out.state
    if s != world.initial:
        raise SystemExit("benchmark cycle does not return to the initial state")
    return tuple(acts)


def _rate(fn: Callable[[], int], seconds: float, repeat: int) -> float:
    """Best-of-``repeat`` operations per second; each try runs ``fn`` until ``seconds`` have passed."""
    best = 0.0
    for _ in range(repeat):
        ops = 0
        t0 = time.perf_counter()
        while True:
            ops += fn()
            dt = time.perf_counter() - t0
            if dt >= seconds:
                break
        best = max(best, ops / dt)
    return best


def bench_world(seconds: float, repeat: int) -> dict[str, float]:
    world = scene_20()
    acts = action_cycle(world)
    apply = world.apply

    def run() -> int:
        s = world.initial
        for _ in range(20):
            for a in acts:
                s = apply(s, a).state
        return 20 * len(acts)

    return {"apply_per_s": _rate(run, seconds, repeat), "cycle_len": len(acts)}


def bench_goals(seconds: float, repeat: int) -> dict[str, float]:
    world = scene_20()
    acts = action_cycle(world)
    states: list[State] = [world.initial]
    for a in acts:
        out: Outcome = world.apply(states[-1], a)
        states.append(out.state)
    graph = world.base
    others = Selector(exclude=("red_cube1", "red_mug1", "blue_cube1", "blue_mug1", "yellow_cube1", "yellow_mug1"),
                      exclude_categories=("drawer", "cabinet"))
    goals: dict[str, GroundGoal] = {
        "move_all": ground(Goal((Located(Selector(categories=("cube",), colour="red"), "in", "red_box"),)), world),
        "colour_per_drawer": ground(Goal((
            Assignment((Selector(names=("red_cube1", "red_mug1")), Selector(names=("blue_cube1", "blue_mug1")),
                        Selector(names=("yellow_cube1", "yellow_mug1"))), "in", (LOW, MID, HIGH), True),
            *(NotLocated(others, "at", d) for d in (LOW, MID, HIGH)))), world, graph),
    }
    out_rates: dict[str, float] = {}
    for name, g in goals.items():
        sat, ev = g.satisfied, g.evaluate

        def run_sat(sat: Callable[[State], bool] = sat) -> int:
            for s in states:
                sat(s)
            return len(states)

        def run_eval(ev: Callable[[State], Any] = ev) -> int:
            for s in states:
                ev(s)
            return len(states)

        out_rates[f"{name}_satisfied_per_s"] = _rate(run_sat, seconds, repeat)
        out_rates[f"{name}_evaluate_per_s"] = _rate(run_eval, seconds, repeat)
    return out_rates


def bench_planning(repeat: int, with_fd: bool) -> dict[str, Any]:
    tasks = load_gsr_tasks(sample_configs_path())
    best = float("inf")
    lengths: list[int] = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        lengths = []
        for t in tasks:
            w = World(t.graph)
            r = plan(w, ground(t.goal, w))
            if not r.solved:
                raise SystemExit(f"robosr A* failed on config {t.number}: {r.status}")
            lengths.append(r.length)
        best = min(best, time.perf_counter() - t0)
    out: dict[str, Any] = {"configs": len(tasks), "astar_total_s": best, "astar_lengths": lengths}
    if not with_fd:
        return out
    from robosr.planning.classical import engine_available, solve_classical

    if not engine_available():
        out["fd_error"] = "unified-planning / up-fast-downward not installed (pip install 'robosr[planning]')"
        return out
    t0 = time.perf_counter()
    fd_lengths = []
    engine_s = 0.0
    for t in tasks:
        w = World(t.graph)
        res = solve_classical(w, ground(t.goal, w), name=t.id)
        if not res.solved:
            raise SystemExit(f"Fast Downward failed on config {t.number}: {res.status}")
        fd_lengths.append(res.length)
        engine_s += res.planner_seconds
    fd_total = time.perf_counter() - t0
    out.update(fd_total_s=fd_total, fd_engine_s=engine_s, fd_lengths=fd_lengths, fd_over_astar=fd_total / best,
               same_lengths=fd_lengths == lengths)
    return out


def _table(rows: Sequence[tuple[str, str, str]]) -> str:
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    return "\n".join(f"{a:<{w0}}  {b:>{w1}}  {c}" for a, b, c in rows)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=1.0, help="time per throughput measurement (default 1)")
    ap.add_argument("--repeat", type=int, default=3, help="best of N measurements (default 3)")
    ap.add_argument("--no-fd", action="store_true", help="skip the unified-planning + Fast Downward baseline")
    ap.add_argument("--json-only", action="store_true", help="print only the JSON line")
    args = ap.parse_args(argv)
    world = bench_world(args.seconds, args.repeat)
    goals = bench_goals(args.seconds, args.repeat)
    planning = bench_planning(args.repeat, not args.no_fd)
    result = {"bench": "core", "python": platform.python_version(), "machine": platform.machine(),
              "world": world, "goals": goals, "planning": planning,
              "targets": {"apply_per_s": 200_000, "astar_total_s": 1.0}}
    if not args.json_only:
        rows = [("world: valid applications/s (20-node scene)", f"{world['apply_per_s']:,.0f}", "target >= 200,000"),
                *((f"goals: {k.replace('_per_s', '')}/s", f"{v:,.0f}", "") for k, v in goals.items()),
                (f"planning: robosr A*, {planning['configs']} sample configs", f"{planning['astar_total_s']:.3f} s",
                 "target < 1 s"),
                ]
        if "fd_total_s" in planning:
            rows += [("planning: unified-planning + Fast Downward (opt)", f"{planning['fd_total_s']:.3f} s",
                      f"{planning['fd_over_astar']:.0f}x robosr A*; same lengths: {planning['same_lengths']}"),
                     ("  of which the engine call (FD translate + search)", f"{planning['fd_engine_s']:.3f} s", "")]
        elif "fd_error" in planning:
            rows += [("planning: unified-planning + Fast Downward", "-", planning["fd_error"])]
        print(_table(rows))
    print(json.dumps(result, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
