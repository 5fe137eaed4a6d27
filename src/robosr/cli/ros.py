"""``robosr ros``: the simulator node and the agent node on GSR-bench's topics (rosbridge or ROS 2)."""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Optional

import typer

if TYPE_CHECKING:
    from robosr.ros.transport import Transport
    from robosr.tasks.task import Task

ros_app = typer.Typer(help="Run robosr agents and the robosr simulator on GSR-bench's ROS 2 topics.",
                      no_args_is_help=True)


def register(app: typer.Typer) -> None:
    app.add_typer(ros_app, name="ros")


TransportOpt = Annotated[str, typer.Option("--transport", "-t", help="rosbridge (WebSocket, no ROS install) | rclpy (ROS 2)")]
UrlOpt = Annotated[str, typer.Option("--url", help="rosbridge WebSocket address")]
BridgeOpt = Annotated[str, typer.Option("--bridge", help="rosbridge role: auto (connect if a server answers, else serve) | serve | connect")]
ConfigsOpt = Annotated[Optional[Path], typer.Option("--configs", help="saved_configs.yaml (default: bundled sample)")]  # noqa: UP045
GenerateOpt = Annotated[Optional[int], typer.Option("--generate", help="procedural suites: N tasks per cell")]  # noqa: UP045


def load_tasks(configs: Path | None, generate: int | None, seed: int, *, default_sample: bool = True) -> list[Task]:
    from robosr.errors import ConfigError

    if generate is not None and configs is not None:
        raise ConfigError("give either --configs or --generate, not both")
    if generate is not None:
        if generate < 1:
            raise ConfigError(f"--generate needs N >= 1 tasks per cell, got {generate}")
        from robosr.tasks.generate import generate_tasks

        return generate_tasks(generate, seed)
    if configs is None and not default_sample:
        return []
    from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path

    return load_gsr_tasks(configs if configs is not None else sample_configs_path())


def open_transport(kind: str, url: str, bridge: str, node_name: str) -> Transport:
    from robosr.ros.transport import TransportConfig

    if kind == "rclpy":
        os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    transport = TransportConfig(kind=kind, url=url, bridge=bridge, node_name=node_name).build()
    where = getattr(transport, "url", None)
    role = type(transport).__name__
    typer.echo(f"{node_name}: {role}" + (f" at {where}" if where else ""), err=True)
    return transport


@ros_app.command("sim")
def ros_sim(
    configs: ConfigsOpt = None,
    generate: GenerateOpt = None,
    seed: Annotated[int, typer.Option("--seed", help="task generation, perception noise and displacement seed (the benchmark's episode seed)")] = 0,
    transport: TransportOpt = "rosbridge",
    url: UrlOpt = "ws://127.0.0.1:9090",
    bridge: BridgeOpt = "auto",
    perceive: Annotated[bool, typer.Option("--perceive", help="publish the perception front end's belief graph (rendered RGB-D -> perceived -> belief) instead of the true state; the truth goes to /robosr/ground_truth for the evaluator (robosr ros agent --ground-truth)")] = False,
    noise: Annotated[str, typer.Option("--noise", help="with --perceive: clean | moderate | heavy (rendered RGB-D noise, robosr.sim.noise)")] = "moderate",
    perturb_p: Annotated[float, typer.Option("--perturb-p", help="probability that the world displaces something (a legal move, seeded by --seed, task and turn) as a command completes; 0: never")] = 0.0,
    rate: Annotated[float, typer.Option("--rate", help="scene-graph rate (Hz)")] = 10.0,
    start_delay: Annotated[float, typer.Option("--start-delay", help="seconds between loading a config and /task_cmd")] = 2.0,
    next_delay: Annotated[float, typer.Option("--next-delay", help="seconds after /agent_over before the next config")] = 1.0,
    settle: Annotated[float, typer.Option("--settle", help="motion time before /agent_trigger (s)")] = 0.0,
    episode_timeout: Annotated[float, typer.Option("--episode-timeout", help="give up on an agent that never sends /agent_over (s)")] = 600.0,
    wait_agent: Annotated[float, typer.Option("--wait-agent", help="how long to wait for an agent on /task_cmd (s)")] = 600.0,
    log: Annotated[Optional[Path], typer.Option("--log", help="write the simulator's per-config log (JSONL)")] = None,  # noqa: UP045
    profile: Annotated[str, typer.Option("--profile", help="world rules: gsr (GSR-bench's validator and simulator effects) | robosr")] = "gsr",
) -> None:
    """Play the benchmark simulator: configs in order, graph at 10 Hz, execute /instruction, raise /agent_trigger."""
    from robosr.errors import ConfigError
    from robosr.fsio import append_jsonl
    from robosr.ros.sim import SimEpisode, SimNode, SimTiming
    from robosr.world.profiles import profile_of

    profile_of(profile)
    perception = None
    if perceive:
        from robosr.bench.corrupt import observation_model

        perception = observation_model("perception", noise=noise)
    elif noise != "moderate":
        raise ConfigError("--noise needs --perceive")
    if not 0.0 <= perturb_p <= 1.0:
        raise ConfigError(f"--perturb-p must be a probability in [0, 1], got {perturb_p}")
    tasks = load_tasks(configs, generate, seed)
    timing = SimTiming(rate, start_delay, next_delay, settle, episode_timeout, wait_agent)
    t = open_transport(transport, url, bridge, "robosr_sim")

    def done(rec: SimEpisode) -> None:
        typer.echo(f"{rec.task_id}: {rec.status.value}, {len(rec.steps)} command(s)"
                   + (f", {len(rec.faults)} malformed message(s)" if rec.faults else ""), err=True)
        if log is not None:
            doc = dataclasses.asdict(rec)
            doc["status"] = rec.status.value
            doc["steps"] = [{"command": s.command, "status": s.status.value, "message": s.message} for s in rec.steps]
            append_jsonl(log, doc)

    node = SimNode(t, tasks, timing=timing, on_episode=done, log=lambda s: typer.echo(s, err=True), profile=profile,
                   perception=perception, perturb_p=perturb_p, seed=seed)
    try:
        logs = node.run()
    finally:
        t.close()
    typer.echo(json.dumps({"configs": len(logs), "over": sum(r.status.value == "over" for r in logs)}))


@ros_app.command("agent")
def ros_agent(
    agent: Annotated[str, typer.Option("--agent", "-a", help="registered agent: planner, interpreter, llm, model, ...")],
    agent_option: Annotated[Optional[list[str]], typer.Option("--agent-option", "-O", help="agent option key=value (repeatable)")] = None,  # noqa: UP045
    transport: TransportOpt = "rosbridge",
    url: UrlOpt = "ws://127.0.0.1:9090",
    bridge: BridgeOpt = "auto",
    configs: ConfigsOpt = None,
    generate: GenerateOpt = None,
    seed: Annotated[int, typer.Option("--seed", help="episode / task generation seed")] = 0,
    mode: Annotated[str, typer.Option("--mode", help="reference | feedback")] = "reference",
    max_steps: Annotated[Optional[int], typer.Option("--max-steps", help="step budget (default per mode)")] = None,  # noqa: UP045
    out: Annotated[Path, typer.Option("--out", "-o", help="episode records (JSONL, appended)")] = Path("runs/ros/episodes.jsonl"),
    episodes: Annotated[Optional[int], typer.Option("--episodes", help="stop after N tasks")] = None,  # noqa: UP045
    idle_timeout: Annotated[float, typer.Option("--idle-timeout", help="stop when no /task_cmd comes for this long (s)")] = 600.0,
    trigger_timeout: Annotated[float, typer.Option("--trigger-timeout", help="wait for /agent_trigger (s); then the command is the agent's timeout")] = 120.0,
    graph_timeout: Annotated[float, typer.Option("--graph-timeout", help="no /scene_graph for this long = simulator gone (s)")] = 5.0,
    post_trigger: Annotated[float, typer.Option("--post-trigger", help="read the graph this long after the trigger (GSR-bench: 1 s)")] = 0.0,
    profile: Annotated[Optional[str], typer.Option("--profile", help="the simulator's rules: gsr | robosr (reference mode: gsr; feedback: robosr by default)")] = None,  # noqa: UP045
    ground_truth: Annotated[bool, typer.Option("--ground-truth", help="the simulator publishes /robosr/ground_truth (robosr ros sim --perceive or --perturb-p): the agent sees /scene_graph, commands are checked and records scored on the true state")] = False,
) -> None:
    """Drive a simulator or robot with a robosr agent; writes the same episode records as the in-process runner."""
    from robosr.agents.base import agent_config
    from robosr.bench.records import Mode
    from robosr.bench.runner import resolve_profile
    from robosr.cli.bench import coerce_options
    from robosr.errors import ConfigError
    from robosr.ros.agent_node import AgentNode
    from robosr.ros.env import AgentTiming

    if mode not in ("reference", "feedback"):
        raise ConfigError(f"--mode must be reference or feedback over ROS, got {mode!r}")
    resolve_profile(Mode(mode), profile)  # a bad mode/profile pair is refused before any connection
    tasks = load_tasks(configs, generate, seed, default_sample=False)
    built = agent_config(agent, coerce_options(agent, agent_option or [])).build()
    timing = AgentTiming(trigger_timeout, graph_timeout, max(idle_timeout, 1.0), post_trigger)
    t = open_transport(transport, url, bridge, "robosr_agent")
    out.parent.mkdir(parents=True, exist_ok=True)
    node = AgentNode(t, built, tasks=tasks, mode=Mode(mode), seed=seed, max_steps=max_steps, timing=timing, out=out,
                     log=lambda s: typer.echo(s, err=True), profile=profile, ground_truth=ground_truth)
    try:
        recs = node.run(episodes=episodes, idle_timeout=idle_timeout)
    finally:
        t.close()
    from robosr.ros.harness import latency_summary

    defined = [r.official_progress for r in recs if r.official_progress is not None]  # 0 of 0 is left out
    summary: dict[str, Any] = {"episodes": len(recs),
                               "official_progress": sum(defined) / len(defined) if defined else None,
                               "unfinished": sum(not r.finished for r in recs),
                               "latency": latency_summary(node.env.latencies), "out": str(out)}
    typer.echo(json.dumps(summary))


@ros_app.command("schema")
def ros_schema() -> None:
    """Print the JSON Schema of /robosr/skill_request and /robosr/skill_result."""
    from robosr.ros.skills import schema_path

    typer.echo(schema_path().read_text(encoding="utf-8"))


@ros_app.command("env")
def ros_env() -> None:
    """Print the shell exports the ROS 2 wheels need outside this venv's interpreter (LD_LIBRARY_PATH, discovery)."""
    from robosr.ros.rclpy_transport import ros_environment

    env = ros_environment()
    for key in ("LD_LIBRARY_PATH", "ROS_AUTOMATIC_DISCOVERY_RANGE", "RMW_IMPLEMENTATION"):
        typer.echo(f"export {key}={env[key]}")
