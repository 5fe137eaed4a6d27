"""Over rosbridge (both nodes, a real WebSocket on 127.0.0.1) the episode records equal the in-process
runner's: commands, statuses, observations, final graphs, Task Progress — on the bundled sample and a
generated suite, for planning, interpreting and random agents, in reference and feedback modes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from robosr.agents.base import build_agent
from robosr.bench.records import Mode, episode_from_json
from robosr.bench.runner import run_episode
from robosr.cli.main import main
from robosr.ros.env import AgentTiming
from robosr.ros.harness import latency_summary, run_ros_episodes
from robosr.tasks.generate import generate_tasks
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from tests.ros.helpers import QUICK_SIM, key

pytestmark = [pytest.mark.ros, pytest.mark.timeout(60)]


# the simulator never confirms no_effect/timeout commands: the agent waits this long for each of them
UNCONFIRMED = AgentTiming(trigger_timeout=0.6, graph_timeout=3.0, task_timeout=10.0)


@pytest.mark.parametrize(("agent", "options", "mode", "profile"), [
    ("planner", {}, Mode.REFERENCE, "gsr"),
    ("interpreter", {}, Mode.REFERENCE, "gsr"),
    ("random", {"seed": 0}, Mode.REFERENCE, "gsr"),  # refusals, no_effect and timeout outcomes
    ("random", {"seed": 5, "end_probability": 0.02}, Mode.FEEDBACK, "robosr"),
    ("random", {"seed": 1, "end_probability": 0.1}, Mode.FEEDBACK, "gsr"),
])
def test_records_over_rosbridge_equal_the_in_process_runner(agent: str, options: dict, mode: Mode,
                                                            profile: str) -> None:
    tasks = load_gsr_tasks(sample_configs_path()) + generate_tasks(1, 7)
    ref = [run_episode(t, build_agent(agent, **options), mode=mode, max_steps=12, profile=profile) for t in tasks]
    recs, sim_logs, latencies = run_ros_episodes(tasks, build_agent(agent, **options), mode=mode, max_steps=12,
                                                 sim_timing=QUICK_SIM, agent_timing=UNCONFIRMED, profile=profile)
    assert [key(r) for r in recs] == [key(r) for r in ref]
    assert [r.profile for r in recs] == [profile] * len(tasks)
    assert [s.status.value for s in sim_logs] == ["over"] * len(tasks)
    # what the simulator was sent is exactly what the records say it accepted, with the same outcome
    assert [[(c.command, c.status.value) for c in s.steps] for s in sim_logs] == [
        [(st.command, st.status.value) for st in r.steps if st.status.accepted] for r in ref]
    lat = latency_summary(latencies)
    assert lat["commands"] == sum(r.executed for r in ref)


def test_bench_gsr_env_ros_writes_the_same_episodes(tmp_path: Path) -> None:
    a, b = tmp_path / "symbolic", tmp_path / "ros"
    assert main(["bench", "gsr", "-a", "interpreter", "-o", str(a), "--no-plots"]) == 0
    assert main(["bench", "gsr", "-a", "interpreter", "-o", str(b), "--no-plots", "--env", "ros"]) == 0

    def load(d: Path) -> list:
        return [episode_from_json(json.loads(ln)) for ln in (d / "episodes.jsonl").read_text().splitlines()]

    assert [key(r) for r in load(b)] == [key(r) for r in load(a)]
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    assert sa["overall"]["task_progress"] == sb["overall"]["task_progress"]
    assert sa["cells"] == sb["cells"] if "cells" in sa else True
    lat = json.loads((b / "ros_latency.json").read_text())
    assert lat["transport"] == "rosbridge" and lat["commands"] > 0 and lat["simulator"] == ["over"] * 9
    assert main(["bench", "gsr", "-a", "interpreter", "-o", str(b), "--no-plots", "--env", "ros"]) == 0  # resumes
    assert len(load(b)) == 9


def test_without_configs_the_task_is_built_from_what_the_simulator_shows() -> None:
    import threading

    from robosr.ros.agent_node import AgentNode
    from robosr.ros.rosbridge import RosbridgeClient, RosbridgeServer
    from robosr.ros.sim import SimNode

    tasks = load_gsr_tasks(sample_configs_path())
    server = RosbridgeServer("127.0.0.1", 0)
    client = RosbridgeClient(server.url)
    sim = SimNode(server, tasks, timing=QUICK_SIM)
    thread = threading.Thread(target=sim.run, daemon=True)
    thread.start()
    try:
        recs = AgentNode(client, build_agent("interpreter"), timing=UNCONFIRMED).run(episodes=len(tasks))
    finally:
        sim.stop()
        thread.join(10)
        client.close()
        server.close()
    ref = [run_episode(t, build_agent("interpreter")) for t in tasks]
    for a, b in zip(ref, recs, strict=True):
        assert (b.task_id, b.suite, b.level, b.family) == (a.task_id, a.suite, a.level, a.family)
        assert [s.command for s in b.steps] == [s.command for s in a.steps]
        assert (b.final_edges, b.official_progress, b.strict_progress) == (a.final_edges, a.official_progress,
                                                                           a.strict_progress)
