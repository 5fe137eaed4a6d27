"""Both nodes in one run: ``robosr bench gsr --env ros``.

The simulator node runs on its own thread behind a robosr rosbridge server
bound to ``127.0.0.1`` (a free port); the agent side connects to it as a
rosbridge *client*, so every message crosses a real WebSocket and the rosbridge
JSON protocol.  With ``transport="rclpy"`` both nodes are ROS 2 nodes (DDS);
the CLI runs them inside a loopback-only network namespace.  Records go to
``episodes.jsonl`` (resumable, like the in-process runner), with
``summary.json``/``table.md`` from the same report code and the per-command
round-trip latencies in ``ros_latency.json``.  With ``observe`` (a
:class:`robosr.sim.observer.Perception`: ``--observe perception``) the simulator
node publishes the perceived graphs and the agent side checks and scores on its
ground-truth channel; ``perturb_p`` lets the world displace objects as commands
complete (:mod:`robosr.ros.sim_view`).
"""

from __future__ import annotations

import dataclasses
import statistics
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robosr.bench.records import EpisodeRecord, Mode, episode_to_json
from robosr.errors import ConfigError
from robosr.fsio import append_jsonl, atomic_write_json
from robosr.ros.env import AgentTiming
from robosr.ros.sim import SimEpisode, SimNode, SimTiming

if TYPE_CHECKING:
    from robosr.ros.transport import Transport
    from robosr.tasks.task import Task

FAST_SIM = SimTiming(rate_hz=10.0, start_delay=0.0, next_delay=0.0, settle=0.0, episode_timeout=120.0,
                     subscriber_timeout=10.0)
# the local simulator answers in milliseconds; no_effect/timeout commands (never confirmed) cost the full wait
FAST_AGENT = AgentTiming(trigger_timeout=1.0, graph_timeout=5.0, task_timeout=30.0)
PERCEIVING_SIM = dataclasses.replace(FAST_SIM, episode_timeout=600.0)  # a burst of frames per turn
# a perceiving simulator renders and perceives a burst of frames before each trigger (its graphs go on meanwhile)
PERCEIVING_AGENT = AgentTiming(trigger_timeout=30.0, graph_timeout=5.0, task_timeout=60.0)


def latency_summary(latencies: Sequence[float]) -> dict[str, Any]:
    """Per-command round trip (``/instruction`` published -> fresh stable graph received), in ms."""
    if not latencies:
        return {"commands": 0}
    ms = sorted(x * 1000.0 for x in latencies)
    return {"commands": len(ms), "mean_ms": statistics.fmean(ms), "median_ms": statistics.median(ms),
            "p95_ms": ms[min(len(ms) - 1, int(0.95 * len(ms)))], "max_ms": ms[-1]}


def _pair(transport: str) -> tuple[Transport, Transport]:
    """(simulator side, agent side) transports, connected to each other on this host only."""
    if transport == "rosbridge":
        from robosr.ros.rosbridge import RosbridgeClient, RosbridgeServer

        server = RosbridgeServer("127.0.0.1", 0)
        try:
            return server, RosbridgeClient(server.url)
        except Exception:
            server.close()
            raise
    if transport == "rclpy":
        from robosr.ros.rclpy_transport import RclpyTransport

        return RclpyTransport("robosr_sim"), RclpyTransport("robosr_agent")
    raise ConfigError(f"unknown transport {transport!r}; expected rosbridge or rclpy")


def run_ros_episodes(tasks: Sequence[Task], agent: Any, *, mode: Mode | str = Mode.REFERENCE, seed: int = 0,
                     max_steps: int | None = None, instructions: Mapping[int, str] | None = None,
                     transport: str = "rosbridge", sim_timing: SimTiming | None = None,
                     agent_timing: AgentTiming | None = None, env_factory: Callable[[], Any] | None = None,
                     on_episode: Callable[[EpisodeRecord], None] | None = None, profile: str | None = None,
                     observe: Any = None, perturb_p: float = 0.0,
                     ) -> tuple[list[EpisodeRecord], list[SimEpisode], list[float]]:
    """Run ``tasks`` through a simulator node and the agent side over ``transport``; returns
    ``(records, simulator log, per-command latencies in s)``."""
    from robosr.bench.runner import resolve_profile
    from robosr.ros.agent_node import AgentNode

    mode = Mode(mode)
    prof = resolve_profile(mode, profile)
    if agent_timing is None:
        agent_timing = FAST_AGENT if observe is None else PERCEIVING_AGENT
    if sim_timing is None:
        sim_timing = FAST_SIM if observe is None else PERCEIVING_SIM
    shown_tasks = list(tasks)
    if instructions:
        shown_tasks = [dataclasses.replace(t, instruction=instructions[t.number])
                       if t.number is not None and t.number in instructions else t for t in tasks]
    sim_side, agent_side = _pair(transport)
    sim_kwargs: dict[str, Any] = {"timing": sim_timing, "profile": prof.value, "perception": observe,
                                  "perturb_p": perturb_p, "seed": seed}
    if env_factory is not None:
        sim_kwargs["env_factory"] = env_factory
    sim = SimNode(sim_side, shown_tasks, **sim_kwargs)
    sim_logs: list[SimEpisode] = []
    sim_error: list[BaseException] = []

    def play() -> None:
        try:
            sim_logs.extend(sim.run())
        except BaseException as exc:  # surfaced to the caller below
            sim_error.append(exc)

    node = AgentNode(agent_side, agent, tasks=list(tasks), mode=mode, seed=seed, max_steps=max_steps,
                     timing=agent_timing, on_episode=on_episode, in_order=True, profile=prof.value,
                     ground_truth=observe is not None or perturb_p > 0)
    thread = threading.Thread(target=play, name="robosr-sim", daemon=True)
    thread.start()
    try:
        records = node.run(episodes=len(tasks))
        thread.join(timeout=sim_timing.next_delay + 5.0)  # let it take the last /agent_over
    finally:
        sim.stop()
        thread.join(timeout=10)
        agent_side.close()
        sim_side.close()
    if sim_error:
        raise sim_error[0]
    return records, sim_logs, list(node.env.latencies)


def run_ros_benchmark(tasks: Sequence[Task], agent_name: str, agent_options: Mapping[str, Any] | None = None, *,
                      mode: Mode | str = Mode.REFERENCE, seed: int = 0, out_dir: str | Path,
                      instructions: Mapping[int, str] | None = None, max_steps: int | None = None,
                      transport: str = "rosbridge", on_episode: Callable[[EpisodeRecord], None] | None = None,
                      plots: bool = False, profile: str | None = None, observe: Any = None) -> dict[str, Any]:
    """``robosr bench gsr --env ros``: resumable like :func:`~robosr.bench.runner.run_benchmark`."""
    from robosr.agents.base import agent_config
    from robosr.bench.parallel import EPISODES, RUN_FILE, _check_run_file, load_episodes, run_config, secret_values
    from robosr.bench.report import build_summary, write_reports
    from robosr.bench.runner import DEFAULT_MAX_STEPS, resolve_profile
    from robosr.redact import redact_json

    mode = Mode(mode)
    if mode is Mode.PERTURB:
        raise ConfigError("perturb mode needs the in-process world model; over ROS use reference or feedback")
    prof = resolve_profile(mode, profile)
    budget = DEFAULT_MAX_STEPS[mode] if max_steps is None else max_steps
    cfg = agent_config(agent_name, agent_options)
    options = dataclasses.asdict(cfg)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    config = run_config(agent_name, options, mode, seed, budget, 0.0, instructions, prof, observe)
    config["env"] = f"ros:{transport}"
    run_doc = redact_json(config, secret_values(options))
    pinned = [_check_run_file(out, run_doc)]  # written with the first episode, as in-process
    path = out / EPISODES
    # an episode the machinery broke is unfinished: run it again
    done = {r.task_id: r for r in load_episodes(path) if r.seed == seed and r.finished}
    for r in done.values():
        if on_episode is not None:
            on_episode(r)
    todo = [t for t in tasks if t.id not in done]
    t0 = time.perf_counter()
    latencies: list[float] = []
    if todo:
        def finish(rec: EpisodeRecord) -> None:
            if not pinned[0]:
                atomic_write_json(out / RUN_FILE, run_doc)
                pinned[0] = True
            append_jsonl(path, episode_to_json(rec))
            done[rec.task_id] = rec
            if on_episode is not None:
                on_episode(rec)

        _, sim_logs, latencies = run_ros_episodes(todo, cfg.build(), mode=mode, seed=seed, max_steps=budget,
                                                  instructions=instructions, transport=transport, on_episode=finish,
                                                  profile=prof.value, observe=observe)
        atomic_write_json(out / "ros_latency.json", {"transport": transport, **latency_summary(latencies),
                                                     "simulator": [s.status.value for s in sim_logs]})
    records = [done[t.id] for t in tasks if t.id in done]
    summary = build_summary(records, config, wall_seconds=time.perf_counter() - t0, workers=1)
    write_reports(out, summary, plots=plots)
    return summary


__all__ = ["FAST_AGENT", "FAST_SIM", "PERCEIVING_AGENT", "PERCEIVING_SIM", "latency_summary", "run_ros_benchmark", "run_ros_episodes"]
