"""A perceiving simulator node (``robosr ros sim --perceive``): over rosbridge the records equal the in-process
``--observe perception`` runner's, and displacements published over ROS make the agent re-plan."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

from robosr.agents.base import build_agent
from robosr.agents.interpreter.agent import Mismatch
from robosr.bench.records import EndReason, EpisodeRecord, StepStatus, episode_from_json
from robosr.bench.runner import run_episode
from robosr.cli.main import main
from robosr.ros.harness import run_ros_episodes
from robosr.sim.observer import Perception
from robosr.tasks.generate import generate_tasks
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from tests.ros.helpers import QUICK_SIM, key
from tests.ros.test_cli_ros import ROOT, _free_port

pytestmark = [pytest.mark.ros, pytest.mark.timeout(240)]
SIM = dataclasses.replace(QUICK_SIM, episode_timeout=300.0)  # a render + perceive burst per turn
SAMPLE = load_gsr_tasks(sample_configs_path())
# under heavy noise: perceived graphs differ from the truth, a command the world refuses, and a repeated
# turn (it never reaches the simulator, so the evaluator asks for its frame on /robosr/frame_request)
HARD = [SAMPLE[3], generate_tasks(1, 7)[3]]


def _full(rec: EpisodeRecord) -> tuple[Any, ...]:
    return key(rec) + (tuple((s.corruption, s.perturbation) for s in rec.steps),)


def _subset(tmp_path: Path, numbers: tuple[int, ...]) -> Path:
    doc = yaml.safe_load(sample_configs_path().read_text(encoding="utf-8"))
    doc["configs"] = [c for c in doc["configs"] if c["number"] in numbers]
    path = tmp_path / "configs.yaml"
    path.write_text(yaml.safe_dump(doc, allow_unicode=True), encoding="utf-8")
    return path


def test_perceived_records_over_rosbridge_equal_the_in_process_perception_runner() -> None:
    ref = [run_episode(t, build_agent("interpreter"), observe=Perception("heavy")) for t in HARD]
    recs, logs, latencies = run_ros_episodes(HARD, build_agent("interpreter"), observe=Perception("heavy"),
                                             sim_timing=SIM)
    assert [_full(r) for r in recs] == [_full(r) for r in ref]
    steps = [s for r in ref for s in r.steps]
    assert any(s.corruption is not None for s in steps)  # the agent was shown perceived graphs, not the truth
    assert {StepStatus.REFUSED, StepStatus.REPEATED} <= {s.status for s in steps}
    assert [s.status.value for s in logs] == ["over"] * len(HARD)
    # the simulator was sent the agent's own text (perceived names) for exactly the accepted commands
    assert [[c.command for c in s.steps] for s in logs] == [[st.command for st in r.steps if st.status.accepted]
                                                            for r in ref]
    assert len(latencies) == sum(r.executed for r in ref)


@pytest.mark.parametrize(("agent", "number"), [("interpreter", 61), ("planner", 1)])
def test_bench_gsr_env_ros_observe_perception_writes_the_in_process_episodes(tmp_path: Path, agent: str,
                                                                               number: int) -> None:
    configs = str(_subset(tmp_path, (number,)))
    a, b = tmp_path / "in-process", tmp_path / "ros"
    common = ["bench", "gsr", "-a", agent, "--configs", configs, "--no-plots", "--observe", "perception",
              "--noise", "moderate"]
    assert main([*common, "-o", str(a)]) == 0
    assert main([*common, "-o", str(b), "--env", "ros"]) == 0

    def load(d: Path) -> list[EpisodeRecord]:
        return [episode_from_json(json.loads(ln)) for ln in (d / "episodes.jsonl").read_text().splitlines()]

    assert [_full(r) for r in load(b)] == [_full(r) for r in load(a)]
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    assert sa["overall"]["task_progress"] == sb["overall"]["task_progress"]
    run = json.loads((b / "run.json").read_text())
    assert (run["observe"], run["noise"], run["env"]) == ("perception", "moderate", "ros:rosbridge")
    assert json.loads((b / "ros_latency.json").read_text())["commands"] == sum(r.executed for r in load(a))


def test_displacements_published_over_ros_make_the_agent_replan_and_the_episode_completes() -> None:
    agent = build_agent("interpreter")
    recs, logs, _ = run_ros_episodes(SAMPLE[:1], agent, observe=Perception("moderate"), perturb_p=0.5,
                                     sim_timing=SIM)
    rec = recs[0]
    assert rec.finished and rec.end_reason is EndReason.AGENT_END and rec.official_success
    assert rec.perturbations  # recorded on the steps whose observation followed them
    assert logs[0].status.value == "over"
    states = [c for c in agent.corrections if c.kind is Mismatch.STATE]  # type: ignore[attr-defined]
    assert states and all(c.differences for c in states)
    moved = {p.command.split()[1] for p in rec.perturbations}
    assert moved & {d.split(":")[0] for c in states for d in c.differences}
    assert any("re-planned after a mismatch" in s.reply for s in rec.steps)


def test_two_terminals_with_a_perceiving_simulator(tmp_path: Path) -> None:
    """``robosr ros sim --perceive --noise heavy`` and ``robosr ros agent --ground-truth`` as two processes."""
    configs = str(_subset(tmp_path, (59,)))
    url = f"ws://127.0.0.1:{_free_port()}"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]))
    base = [sys.executable, "-m", "robosr.cli.main", "ros"]
    sim = subprocess.Popen(base + ["sim", "--configs", configs, "--url", url, "--perceive", "--noise", "heavy",
                                   "--start-delay", "0.2", "--next-delay", "0", "--wait-agent", "120"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    records = tmp_path / "episodes.jsonl"
    try:
        agent = subprocess.run(base + ["agent", "-a", "interpreter", "--configs", configs, "--url", url,
                                       "--ground-truth", "--episodes", "1", "--out", str(records)],
                               capture_output=True, text=True, env=env, timeout=200)
        sim_out, sim_err = sim.communicate(timeout=20)
    finally:
        if sim.poll() is None:
            sim.kill()
    assert agent.returncode == 0, agent.stderr[-3000:]
    assert sim.returncode == 0, sim_err[-3000:]
    got = [episode_from_json(json.loads(ln)) for ln in records.read_text().splitlines()]
    ref = run_episode(SAMPLE[2], build_agent("interpreter"), observe=Perception("heavy"))
    assert [_full(r) for r in got] == [_full(ref)]
    assert json.loads(sim_out.strip().splitlines()[-1]) == {"configs": 1, "over": 1}
