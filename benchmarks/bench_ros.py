"""Benchmark of robosr over the GSR-bench topic protocol (issue #12).

For each transport — ``rosbridge`` (robosr's rosbridge v2 server and client, a real WebSocket on 127.0.0.1)
and, when the ROS 2 wheels and ``unshare -n`` are available, ``rclpy`` (two ROS 2 nodes, Fast DDS, inside a
loopback-only network namespace: the script re-runs itself there) — it runs the bundled 9-config sample plus
a generated suite (``--generate N`` per cell, default 2: 18 tasks) through the simulator node and the agent
side, with the ``interpreter`` agent, and prints:

* whether every episode record equals the in-process runner's (commands, statuses, observations, final
  graph, Task Progress);
* the per-command round trip: ``/instruction`` published -> ``/agent_trigger`` -> a fresh, stable graph
  received (mean, median, p95, max, in ms), over every executed command;
* wall time per episode.

With ``--perceive`` (``--noise clean|moderate|heavy``, default moderate) the simulator node publishes the
perception front end's belief graphs (``robosr ros sim --perceive``) and the in-process reference is the
``--observe perception`` runner: it prints Task Progress over ROS next to in-process perception TP, and the
per-command round trip with perception on (it includes the simulator's render + perceive burst).

The simulator runs at 10 Hz with no start/next delays (GSR-bench's 2 s / 1 s are waits, not work).
Usage: ``python benchmarks/bench_ros.py [--generate N] [--agent NAME] [--transport rosbridge|rclpy|both]
[--perceive [--noise LEVEL]] [--tasks N]``
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import subprocess
import sys
import time

from robosr.agents.base import build_agent
from robosr.bench.runner import run_episode
from robosr.ros.harness import FAST_AGENT, FAST_SIM, PERCEIVING_AGENT, latency_summary, run_ros_episodes
from robosr.tasks.generate import generate_tasks
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path


def _key(r: object) -> tuple:
    from robosr.bench.records import EpisodeRecord

    assert isinstance(r, EpisodeRecord)
    return (r.task_id, r.end_reason, r.error, tuple((s.command, s.status, s.nodes, s.edges) for s in r.steps),
            r.final_nodes, r.final_edges, r.official_progress, r.strict_progress)


def _tp(recs: list) -> float:
    defined = [r.official_progress for r in recs if r.official_progress is not None]
    return sum(defined) / max(1, len(defined))


def measure(transport: str, agent: str, per_cell: int, noise: str | None = None, limit: int | None = None) -> dict:
    tasks = load_gsr_tasks(sample_configs_path()) + (generate_tasks(per_cell, 0) if per_cell else [])
    tasks = tasks[:limit] if limit else tasks
    observe = None
    if noise is not None:
        from robosr.sim.observer import Perception

        observe = Perception(noise)
    ref = [run_episode(t, build_agent(agent), observe=observe) for t in tasks]
    t0 = time.perf_counter()
    recs, sims, lat = run_ros_episodes(tasks, build_agent(agent), transport=transport, sim_timing=FAST_SIM,
                                       agent_timing=FAST_AGENT if observe is None else PERCEIVING_AGENT,
                                       observe=observe)
    wall = time.perf_counter() - t0
    equal = [_key(a) == _key(b) for a, b in zip(ref, recs, strict=True)]
    return {"transport": transport, "agent": agent, "perception": noise, "episodes": len(recs),
            "records_equal": sum(equal),
            "task_progress_ros": _tp(recs), "task_progress_in_process": _tp(ref),
            "simulator": sorted({s.status.value for s in sims}), "latency": latency_summary(lat),
            "seconds_per_episode": wall / len(recs)}


def _rclpy_in_netns(args: argparse.Namespace) -> dict | str:
    if importlib.util.find_spec("rclpy") is None:
        return "skipped: the ROS 2 wheels are not installed"
    if os.environ.get("ROBOSR_NETNS"):
        return measure("rclpy", args.agent, args.generate, args.noise if args.perceive else None, args.tasks)
    from robosr.ros.rclpy_transport import netns_available, netns_command, ros_environment

    why = netns_available()
    if why is not None:
        return f"skipped: {why}"
    env = ros_environment()
    env.update(ROBOSR_NETNS="1", ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    cmd = [sys.executable, __file__, "--transport", "rclpy", "--agent", args.agent, "--generate", str(args.generate),
           "--json-only", "--noise", args.noise, "--tasks", str(args.tasks or 0)] + (["--perceive"] if args.perceive else [])
    out = subprocess.run(netns_command(cmd), capture_output=True, text=True, env=env, timeout=300)
    if out.returncode != 0:
        return f"failed: {out.stderr.strip()[-400:]}"
    return json.loads(out.stdout.strip().splitlines()[-1])["rclpy"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generate", type=int, default=2)
    ap.add_argument("--agent", default="interpreter")
    ap.add_argument("--transport", choices=("rosbridge", "rclpy", "both"), default="both")
    ap.add_argument("--json-only", action="store_true")
    ap.add_argument("--perceive", action="store_true", help="the simulator publishes perceived graphs")
    ap.add_argument("--noise", default="moderate", choices=("clean", "moderate", "heavy"))
    ap.add_argument("--tasks", type=int, default=0, help="only the first N tasks (0: all)")
    args = ap.parse_args()
    res: dict = {}
    if args.transport in ("rosbridge", "both"):
        res["rosbridge"] = measure("rosbridge", args.agent, args.generate, args.noise if args.perceive else None,
                                   args.tasks)
    if args.transport in ("rclpy", "both"):
        res["rclpy"] = _rclpy_in_netns(args)
    if not args.json_only:
        for name, r in res.items():
            if isinstance(r, str):
                print(f"{name:9s}: {r}")
                continue
            lat = r["latency"]
            seen = f" [perception {r['perception']}]" if r["perception"] else ""
            print(f"{name:9s}{seen}: {r['records_equal']}/{r['episodes']} records equal to in-process, "
                  f"TP {r['task_progress_ros']:.3f} (in-process {r['task_progress_in_process']:.3f}); "
                  f"round trip over {lat['commands']} commands: mean {lat['mean_ms']:.2f} ms, median "
                  f"{lat['median_ms']:.2f} ms, p95 {lat['p95_ms']:.2f} ms, max {lat['max_ms']:.2f} ms; "
                  f"{r['seconds_per_episode'] * 1000:.0f} ms/episode")
    print(json.dumps({"bench": "ros", **res}))


if __name__ == "__main__":
    main()
