"""``robosr ros sim`` and ``robosr ros agent`` as two processes over rosbridge (the README's two terminals),
plus the small CLI commands."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from robosr.agents.base import build_agent
from robosr.bench.records import episode_from_json
from robosr.bench.runner import run_episode
from robosr.cli.main import main
from robosr.tasks.generate import generate_tasks
from tests.ros.helpers import key

ROOT = Path(__file__).resolve().parents[2]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.ros
@pytest.mark.timeout(60)
def test_two_terminals_over_rosbridge_on_a_generated_suite(tmp_path: Path) -> None:
    url = f"ws://127.0.0.1:{_free_port()}"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]))
    base = [sys.executable, "-m", "robosr.cli.main", "ros"]
    sim = subprocess.Popen(base + ["sim", "--generate", "1", "--seed", "4", "--url", url, "--start-delay", "0.2",
                                   "--next-delay", "0", "--wait-agent", "30", "--log", str(tmp_path / "sim.jsonl")],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    records = tmp_path / "episodes.jsonl"
    try:
        agent = subprocess.run(base + ["agent", "-a", "interpreter", "--generate", "1", "--seed", "4", "--url", url,
                                       "--episodes", "9", "--out", str(records), "--trigger-timeout", "5"],
                               capture_output=True, text=True, env=env, timeout=50)
        sim_out, sim_err = sim.communicate(timeout=20)
    finally:
        if sim.poll() is None:
            sim.kill()
    assert agent.returncode == 0, agent.stderr[-3000:]
    assert sim.returncode == 0, sim_err[-3000:]
    got = [episode_from_json(json.loads(ln)) for ln in records.read_text().splitlines()]
    ref = [run_episode(t, build_agent("interpreter")) for t in generate_tasks(1, 4)]
    assert [key(r) for r in got] == [key(r) for r in ref]
    assert json.loads(sim_out.strip().splitlines()[-1]) == {"configs": 9, "over": 9}
    sim_log = [json.loads(ln) for ln in (tmp_path / "sim.jsonl").read_text().splitlines()]
    assert [s["status"] for s in sim_log] == ["over"] * 9


def test_schema_and_env_commands(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ros", "schema"]) == 0
    assert json.loads(capsys.readouterr().out)["$id"] == "robosr/skill/1"
    assert main(["ros", "env"]) == 0
    assert "export ROS_AUTOMATIC_DISCOVERY_RANGE=" in capsys.readouterr().out


def test_bad_options_are_config_errors(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "gsr", "-a", "planner", "--env", "gazebo"]) == 2
    assert "--env must be symbolic or ros" in capsys.readouterr().err
    assert main(["bench", "gsr", "-a", "planner", "--env", "ros", "-j", "2"]) == 2
    assert "--workers must be 1" in capsys.readouterr().err
    assert main(["bench", "gsr", "-a", "planner", "--env", "ros", "--mode", "perturb"]) == 2
    assert "perturb mode" in capsys.readouterr().err
    assert main(["ros", "sim", "--configs", "x.yaml", "--generate", "1"]) == 2
    assert "either --configs or --generate" in capsys.readouterr().err
    assert main(["ros", "sim", "--profile", "mujoco"]) == 2
    assert "unknown semantics profile" in capsys.readouterr().err
    assert main(["ros", "agent", "-a", "planner", "--mode", "perturb"]) == 2
    assert "reference or feedback" in capsys.readouterr().err
    assert main(["ros", "agent", "-a", "planner", "--profile", "robosr"]) == 2  # reference mode is gsr's
    assert "gsr" in capsys.readouterr().err
