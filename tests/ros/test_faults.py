"""Faults end in a recorded, explained outcome and nothing hangs: a simulator killed mid-episode, one that
freezes, duplicated and reordered messages, malformed graph JSON, commands never confirmed, an agent that
never answers."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest

from robosr.agents.base import Observation, build_agent
from robosr.bench.records import EndReason, StepStatus
from robosr.bench.runner import run_episode
from robosr.errors import TransportError
from robosr.ros import protocol as P
from robosr.ros.agent_node import AgentNode
from robosr.ros.env import AgentTiming
from robosr.ros.episode import run_env_episode
from robosr.ros.rosbridge import RosbridgeClient, RosbridgeServer
from robosr.ros.sim import SimNode, SimStatus, SimTiming
from robosr.schema.graph import SceneGraph
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.tasks.task import Task
from tests.ros.helpers import QUICK_AGENT, QUICK_SIM, Faulty, UnconfirmedEnv, key

pytestmark = [pytest.mark.ros, pytest.mark.timeout(45)]
ROOT = Path(__file__).resolve().parents[2]
TASKS = load_gsr_tasks(sample_configs_path())


def _pair(tasks: list[Task], wrap: Any = None, *, env_factory: Any = None, timing: SimTiming = QUICK_SIM,
          agent_timing: AgentTiming = QUICK_AGENT, agent: Any = None,
          max_steps: int | None = None) -> tuple[list, list, RosbridgeServer]:
    server = RosbridgeServer("127.0.0.1", 0)
    client = RosbridgeClient(server.url)
    side = wrap(server) if wrap else server
    kwargs = {"env_factory": env_factory} if env_factory else {}
    sim = SimNode(side, tasks, timing=timing, **kwargs)
    logs: list = []
    thread = threading.Thread(target=lambda: logs.extend(sim.run()), daemon=True)
    thread.start()
    node = AgentNode(client, agent or build_agent("planner"), tasks=tasks, timing=agent_timing, in_order=True,
                     max_steps=max_steps)
    try:
        recs = node.run(episodes=len(tasks))
        if len(recs) == len(tasks):
            thread.join(5)  # let the simulator take the last /agent_over
    finally:
        sim.stop()
        thread.join(10)
        client.close()
        server.close()
    return recs, logs, server


@pytest.mark.parametrize("fault", [{"duplicate": True}, {"reorder": True}, {"duplicate": True, "reorder": True}])
def test_duplicated_and_reordered_messages_change_nothing(fault: dict) -> None:
    tasks = TASKS[:4]
    recs, logs, _ = _pair(tasks, lambda t: Faulty(t, **fault))
    ref = [run_episode(t, build_agent("planner")) for t in tasks]
    assert [key(r) for r in recs] == [key(r) for r in ref]
    assert [s.status for s in logs] == [SimStatus.OVER] * len(tasks)


def test_malformed_graph_json_is_an_infrastructure_error() -> None:
    recs, _, _ = _pair(TASKS[:2], lambda t: Faulty(t, corrupt_graph_at=8))
    assert len(recs) == 1  # the node stops after the broken episode: the simulator keeps sending garbage
    rec = recs[0]
    assert rec.end_reason is EndReason.INFRASTRUCTURE and not rec.finished
    assert rec.error is not None and rec.error.startswith("ProtocolError") and "not valid JSON" in rec.error


def test_a_simulator_that_stops_publishing_is_an_infrastructure_error() -> None:
    timing = AgentTiming(trigger_timeout=5.0, graph_timeout=0.5, task_timeout=5.0)
    t0 = time.monotonic()
    recs, _, _ = _pair(TASKS[1:2], lambda t: Faulty(t, silence_after_instructions=2), agent_timing=timing)
    assert time.monotonic() - t0 < 10
    rec = recs[0]
    assert rec.error is not None and "stopped publishing /scene_graph" in rec.error
    executed = [s for s in rec.steps if s.status is StepStatus.EXECUTED]
    assert len(executed) == 1 and rec.steps[-1].status is StepStatus.ERROR and rec.steps[-1].command


def test_commands_never_confirmed_are_the_agents_timeouts_and_the_episode_goes_on() -> None:
    """A gsr-profile simulator accepts a move but never signals completion: no trigger, no infrastructure error."""
    task = TASKS[0]
    first = run_episode(task, build_agent("planner")).steps[0].command
    assert first is not None
    timing = AgentTiming(trigger_timeout=0.3, graph_timeout=2.0, task_timeout=5.0)
    recs, logs, _ = _pair([task], env_factory=lambda: UnconfirmedEnv(lambda c: c == first), agent_timing=timing,
                          agent=build_agent("planner"), max_steps=4)
    rec = recs[0]
    assert rec.error is None
    stuck = [s for s in rec.steps if s.command == first]
    assert len(stuck) >= 2 and all("no /agent_trigger within 0.3 s" in s.message for s in stuck)
    assert all(s.status is StepStatus.NO_EFFECT for s in stuck)
    assert rec.end_reason is EndReason.STEP_LIMIT and rec.official_progress < 1.0
    assert [s.status.value for s in logs[0].steps] == ["no_effect"] * len(stuck)


class _Killer:
    """The planner, but it kills the simulator process before its second command."""

    name = "planner"
    privileged = True

    def __init__(self, proc: subprocess.Popen) -> None:
        self.inner = build_agent("planner")
        self.proc = proc
        self.turns = 0

    def reset(self, instruction: str, graph: SceneGraph, task: Task | None = None) -> None:
        self.inner.reset(instruction, graph, task)

    def act(self, obs: Observation) -> str:
        self.turns += 1
        if self.turns == 2:
            self.proc.kill()
            self.proc.wait(10)
        return self.inner.act(obs)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_simulator_killed_mid_episode() -> None:
    port = _free_port()
    url = f"ws://127.0.0.1:{port}"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-m", "robosr.cli.main", "ros", "sim", "--bridge", "serve", "--url", url,
                             "--start-delay", "0", "--next-delay", "0", "--wait-agent", "20"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    try:
        deadline = time.monotonic() + 20
        while True:
            try:
                client = RosbridgeClient(url, connect_timeout=1)
                break
            except TransportError:
                if time.monotonic() > deadline or proc.poll() is not None:
                    raise
                time.sleep(0.2)
        node = AgentNode(client, _Killer(proc), tasks=TASKS, timing=QUICK_AGENT)
        recs = node.run(episodes=3)
        client.close()
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(10)
    assert len(recs) == 1  # the node stops: nobody is left to send a task
    rec = recs[0]
    assert rec.end_reason is EndReason.INFRASTRUCTURE and rec.error is not None
    assert rec.error.startswith("TransportError")
    assert rec.steps[0].status is StepStatus.EXECUTED and rec.steps[-1].status is StepStatus.ERROR


def test_an_agent_that_never_answers_times_out_at_the_simulator() -> None:
    server = RosbridgeServer("127.0.0.1", 0)
    mute = RosbridgeClient(server.url)
    got: list[Any] = []
    mute.subscribe(P.TASK_CMD, got.append)  # listens, never sends /instruction or /agent_over
    timing = SimTiming(rate_hz=20, start_delay=0, next_delay=0, episode_timeout=0.4, subscriber_timeout=5)
    try:
        t0 = time.monotonic()
        logs = SimNode(server, TASKS[:3], timing=timing).run()
        assert time.monotonic() - t0 < 5
    finally:
        mute.close()
        server.close()
    assert [s.status for s in logs] == [SimStatus.AGENT_TIMEOUT] * 3 and len(got) == 3


def test_no_agent_at_all_is_reported_not_waited_for_forever() -> None:
    server = RosbridgeServer("127.0.0.1", 0)
    try:
        logs = SimNode(server, TASKS[:2], timing=SimTiming(subscriber_timeout=0.3, start_delay=0)).run()
    finally:
        server.close()
    assert [s.status for s in logs] == [SimStatus.NO_AGENT]


def test_runner_side_infrastructure_errors_leave_the_episode_unscored_by_the_agent() -> None:
    server = RosbridgeServer("127.0.0.1", 0)
    client = RosbridgeClient(server.url)
    from robosr.ros.env import RosEnvironment

    env = RosEnvironment(client, AgentTiming(trigger_timeout=1, graph_timeout=0.3, task_timeout=0.3))
    from robosr.bench.env import Environment

    assert isinstance(env, Environment) and env.profile == "gsr"
    try:
        rec = run_env_episode(TASKS[0], build_agent("planner"), env)  # no simulator: no /task_cmd
    finally:
        env.close()
        server.close()
    assert rec.end_reason is EndReason.INFRASTRUCTURE and rec.error is not None and rec.steps == ()
    assert "no /task_cmd" in rec.error


def test_an_agent_that_starts_before_its_simulator_waits_for_it() -> None:
    """The deployment order: the agent node serves, the (browser) simulator connects later and may reconnect."""
    server = RosbridgeServer("127.0.0.1", 0)
    timing = AgentTiming(trigger_timeout=2.0, graph_timeout=0.5, task_timeout=10.0)
    node = AgentNode(server, build_agent("planner"), tasks=TASKS[:2], timing=timing)
    out: list = []
    thread = threading.Thread(target=lambda: out.extend(node.run(episodes=2)), daemon=True)
    thread.start()
    try:
        time.sleep(1.0)  # longer than graph_timeout: nobody has published yet, which is not a fault
        for task in TASKS[:2]:  # one simulator connection per config, as after a browser reload
            client = RosbridgeClient(server.url)
            SimNode(client, [task], timing=QUICK_SIM).run()
            client.close()
            time.sleep(0.7)
        thread.join(10)
    finally:
        server.close()
    ref = [run_episode(t, build_agent("planner")) for t in TASKS[:2]]
    assert [key(r) for r in out] == [key(r) for r in ref]
