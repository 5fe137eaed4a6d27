"""Benchmark of the closed-loop runner (issue #3).

1. Wall time of a full 180-task GSR-bench-sized run (``generate_tasks(20, seed)`` when the procedural
   generator is present, else the bundled 9-config sample repeated 20 times) with the ``planner`` and, when
   registered, the ``interpreter`` agent, ``--workers 2``, into a fresh folder (process start-up included).
   Target: < 10 s each.
2. Runner overhead per step excluding the agent, measured with a trivial scripted agent that replays a
   precomputed plan (its ``act`` is a list lookup): ``(episode seconds - agent seconds) / agent turns``,
   everything the runner does included (observation graph, wire form for the record, parsing, rules,
   perturbation draws, final official + strict scoring), split into the step loop and the per-episode final
   scoring share.  Each pass is cold (the runner's compiled-task memo is cleared first); the best pass is the
   figure least disturbed by other processes (the median is printed too).  Target: < 50 µs.

Usage: ``python benchmarks/bench_runner.py [--seed S] [--workers K] [--repeat R]``
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from robosr.agents.base import AGENTS, Observation, _load_builtin_agents, build_agent
from robosr.bench.records import episode_to_json
from robosr.bench.runner import clear_cache, run_benchmark, run_episode
from robosr.planning.search import plan
from robosr.schema.graph import SceneGraph
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.tasks.task import Task
from robosr.world.goals import ground
from robosr.world.model import World


def gsr_sized_tasks(seed: int) -> tuple[list[Task], str]:
    try:
        from robosr.tasks.generate import generate_tasks
    except ModuleNotFoundError:
        sample = load_gsr_tasks(sample_configs_path())
        tasks = [dataclasses.replace(t, id=f"{t.id}-r{k}") for k in range(20) for t in sample]
        return tasks, "bundled sample x20 (robosr.tasks.generate not available)"
    return generate_tasks(20, seed), f"generate_tasks(20, {seed})"


class ScriptedAgent:
    """Replays a fixed command list, then END: the cheapest possible agent."""

    name = "scripted"
    privileged = True

    def __init__(self, plans: dict[str, tuple[str, ...]]) -> None:
        self.plans = plans
        self._replies: tuple[str, ...] = ()
        self._i = 0

    def reset(self, instruction: str, graph: SceneGraph, task: Task | None = None) -> None:
        assert task is not None
        self._replies = tuple(f"Action: {c}" for c in self.plans[task.id]) + ("Action: END",)
        self._i = 0

    def act(self, obs: Observation) -> str:
        r = self._replies[min(self._i, len(self._replies) - 1)]
        self._i += 1
        return r


class CpuTimed:
    """Wraps an agent and sums the CPU time spent inside it (so runner CPU time can be isolated)."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.name = inner.name
        self.privileged = inner.privileged
        self.cpu = 0.0

    def reset(self, instruction: str, graph: SceneGraph, task: Task | None = None) -> None:
        c = time.process_time()
        self.inner.reset(instruction, graph, task)
        self.cpu += time.process_time() - c

    def act(self, obs: Observation) -> str:
        c = time.process_time()
        try:
            return str(self.inner.act(obs))
        finally:
            self.cpu += time.process_time() - c


def overhead(tasks: list[Task], mode: str, repeat: int, agent: Any = None) -> dict[str, float]:
    """Runner cost excluding the agent's own time, from ``repeat`` cold passes (memo cleared): per-task setup
    (World, renderer, goal roles: timed on its own first), the step loop per agent turn, final scoring per
    episode; the best pass of each figure and the median all-in figure.  Default agent: the scripted one."""
    from robosr.bench.records import Mode
    from robosr.bench.runner import resolve_profile
    from robosr.bench.symbolic import compiled

    prof = resolve_profile(Mode(mode), None)
    if agent is None:
        plans = {}
        for t in tasks:
            w = World(t.graph, prof)
            plans[t.id] = plan(w, ground(t.goal, w)).texts
        agent = ScriptedAgent(plans)
    agent = CpuTimed(agent)
    rows: list[dict[str, float]] = []
    for _ in range(repeat):
        clear_cache()
        agent.cpu = 0.0
        c0, t0 = time.process_time(), time.perf_counter()
        for t in tasks:
            compiled(t, prof)  # the per-task setup run_episode would do first (memoised for the episodes)
        setup, cpu_s = time.perf_counter() - t0, time.process_time() - c0
        episode = agent_s = scoring = to_json = 0.0
        turns = 0
        for t in tasks:
            c0 = time.process_time()
            rec = run_episode(t, agent, mode=mode, seed=0)
            cpu_s += time.process_time() - c0
            episode += rec.seconds
            agent_s += rec.agent_seconds
            scoring += rec.scoring_seconds
            turns += len(rec.steps)
            t0 = time.perf_counter()
            episode_to_json(rec)
            to_json += time.perf_counter() - t0
        n = len(tasks)
        rows.append({"loop_us": (episode - agent_s - scoring) / turns * 1e6, "setup_us": setup / n * 1e6,
                     "scoring_us": scoring / n * 1e6, "total_us": (setup + episode - agent_s) / turns * 1e6,
                     "cpu_us": (cpu_s - agent.cpu) / turns * 1e6, "json_us": to_json / turns * 1e6, "turns": turns})
    best = {k: min(r[k] for r in rows) for k in rows[0]}
    best["median_total_us"] = statistics.median(r["total_us"] for r in rows)
    return best


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=10, help="overhead measurement passes (best and median reported)")
    args = ap.parse_args(argv)
    tasks, source = gsr_sized_tasks(args.seed)
    print(f"tasks: {len(tasks)} from {source}")
    _load_builtin_agents()
    agents = ["planner"] + (["interpreter"] if "interpreter" in AGENTS else [])
    for name in agents:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            summary = run_benchmark(tasks, name, {}, mode="reference", seed=args.seed, workers=args.workers,
                                    out_dir=Path(tmp) / name)
            wall = time.perf_counter() - t0
        ov = summary["overall"]
        print(f"{name:12s} reference, workers={args.workers}: {wall:6.2f} s wall for {ov['n']} episodes "
              f"(target < 10 s), TP {ov['task_progress']:.3f}, strict TP {ov['strict_task_progress']:.3f}, "
              f"SR {ov['success_rate']:.3f}")
    if "interpreter" not in agents:
        print("interpreter: not registered in this build; skipped")
    for mode, agent, who in (("reference", None, "scripted agent"),
                             ("perturb", build_agent("planner"), "planner agent: a script cannot react")):
        m = overhead(tasks, mode, args.repeat, agent)
        print(f"runner overhead ({mode}, {who}; {len(tasks)} episodes, {m['turns']:.0f} agent turns; best of "
              f"{args.repeat} cold passes, wall clock):\n"
              f"    step loop per agent turn: {m['loop_us']:.1f} µs (target < 50 µs)\n"
              f"    per episode: setup {m['setup_us']:.1f} µs + final official/strict scoring {m['scoring_us']:.1f} µs\n"
              f"    all-in per agent turn: {m['total_us']:.1f} µs (median {m['median_total_us']:.1f}); "
              f"CPU time {m['cpu_us']:.1f} µs; episode record to JSON {m['json_us']:.1f} µs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
