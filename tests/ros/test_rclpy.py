"""Real ROS 2 (rclpy wheels, Fast DDS) inside a loopback-only network namespace: records equal the in-process
runner's, in one process (two nodes) and across two processes (the README's two-terminal commands)."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from robosr.ros.rclpy_transport import netns_available, netns_command, ros_environment

pytestmark = [pytest.mark.ros, pytest.mark.timeout(90)]
ROOT = Path(__file__).resolve().parents[2]


def _skip_reason() -> str | None:
    if importlib.util.find_spec("rclpy") is None:
        return "the ROS 2 wheels are not installed (pip install 'robosr[ros2]')"
    return netns_available()


SKIP = _skip_reason()
needs_ros = pytest.mark.skipif(SKIP is not None, reason=SKIP or "")


def _env() -> dict[str, str]:
    env = ros_environment()
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), str(ROOT), env.get("PYTHONPATH", "")])
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return env


SCRIPT = """
import json
from robosr.agents.base import build_agent
from robosr.bench.runner import run_episode
from robosr.ros.harness import latency_summary, run_ros_episodes
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from tests.ros.helpers import QUICK_AGENT, QUICK_SIM, key
tasks = load_gsr_tasks(sample_configs_path())
ref = [run_episode(t, build_agent("interpreter")) for t in tasks]
recs, logs, lat = run_ros_episodes(tasks, build_agent("interpreter"), transport="rclpy", sim_timing=QUICK_SIM,
                                   agent_timing=QUICK_AGENT)
print(json.dumps({"equal": [key(a) == key(b) for a, b in zip(ref, recs)], "n": len(recs),
                  "sim": [s.status.value for s in logs], "latency": latency_summary(lat)}))
"""


@needs_ros
def test_two_rclpy_nodes_in_one_process_give_the_in_process_records() -> None:
    out = subprocess.run(netns_command([sys.executable, "-c", SCRIPT]), capture_output=True, text=True, timeout=80,
                         env=_env(), cwd=ROOT)
    assert out.returncode == 0, out.stderr[-3000:]
    doc = json.loads(out.stdout.strip().splitlines()[-1])
    assert doc["n"] == 9 and all(doc["equal"]) and doc["sim"] == ["over"] * 9
    assert doc["latency"]["commands"] > 0


@needs_ros
def test_two_terminals_over_ros2(tmp_path: Path) -> None:
    """``robosr ros sim --transport rclpy`` and ``robosr ros agent --transport rclpy`` as separate processes."""
    records = tmp_path / "episodes.jsonl"
    py = sys.executable
    cmd = (f"{py} -m robosr.cli.main ros sim --transport rclpy --start-delay 0.1 --next-delay 0 --wait-agent 30 & "
           f"{py} -m robosr.cli.main ros agent --transport rclpy -a planner --configs "
           f"{ROOT / 'src/robosr/tasks/gsr/data/saved_configs_sample.yaml'} --episodes 9 --out {records} "
           f"--trigger-timeout 5; rc=$?; wait; exit $rc")
    out = subprocess.run(netns_command(["sh", "-c", cmd]), capture_output=True, text=True, timeout=80, env=_env(),
                         cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    from robosr.agents.base import build_agent
    from robosr.bench.records import episode_from_json
    from robosr.bench.runner import run_episode
    from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
    from tests.ros.helpers import key

    got = [episode_from_json(json.loads(ln)) for ln in records.read_text().splitlines()]
    ref = [run_episode(t, build_agent("planner")) for t in load_gsr_tasks(sample_configs_path())]
    assert [key(r) for r in got] == [key(r) for r in ref]
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    assert summary["episodes"] == 9 and summary["official_progress"] == 1.0
