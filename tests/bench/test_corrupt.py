"""Corrupted observations: seeded, recorded per step, the world and the scores stay on the true state."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from robosr.agents.base import build_agent
from robosr.bench.corrupt import Corruptor, observation_model
from robosr.bench.records import EpisodeRecord, episode_from_json, episode_to_json
from robosr.bench.runner import run_benchmark, run_episode
from robosr.errors import ConfigError
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from tests.bench.tiny import Scripted, tiny_task

SAMPLE = load_gsr_tasks(sample_configs_path())
SCRIPT = ["Action: move red_cube1 into red_box", "Action: move red_cube2 into red_box", "Action: END"]


def _untimed(r: EpisodeRecord) -> EpisodeRecord:
    return dataclasses.replace(r, seconds=0.0, agent_seconds=0.0, scoring_seconds=0.0)


@pytest.mark.parametrize("mode", ["reference", "feedback", "perturb"])
def test_rate_zero_is_the_symbolic_run(mode: str) -> None:
    agent = build_agent("interpreter")
    for task in SAMPLE[:4]:
        true = run_episode(task, agent, mode=mode, seed=2)
        zero = run_episode(task, agent, mode=mode, seed=2, observe=Corruptor(0.0))
        assert _untimed(zero) == _untimed(true)
        assert all(s.corruption is None for s in zero.steps)


def test_corruption_is_seeded_per_seed_task_and_turn() -> None:
    agent = build_agent("interpreter")
    task = SAMPLE[0]
    a = run_episode(task, agent, mode="feedback", seed=5, observe=Corruptor(0.3))
    b = run_episode(task, agent, mode="feedback", seed=5, observe=Corruptor(0.3))
    c = run_episode(task, agent, mode="feedback", seed=6, observe=Corruptor(0.3))
    assert a.steps == b.steps
    assert [s.corruption for s in a.steps] != [s.corruption for s in c.steps]
    assert all(s.corruption is not None and s.corruption.ops for s in a.steps)


def test_the_world_evolves_on_the_true_state() -> None:
    """A scripted agent's commands give the same states and scores whatever it is shown."""
    task = tiny_task()
    true = run_episode(task, Scripted(SCRIPT), mode="feedback", seed=1)
    agent = Scripted(SCRIPT)
    noisy = run_episode(task, agent, mode="feedback", seed=1, observe=Corruptor(0.6))
    assert (noisy.final_nodes, noisy.final_edges) == (true.final_nodes, true.final_edges)
    assert noisy.strict_success and noisy.strict_progress == true.strict_progress == 1.0
    assert [s.status for s in noisy.steps] == [s.status for s in true.steps]
    for shown, ref in zip(noisy.steps, true.steps):
        assert shown.corruption is not None
        assert (shown.corruption.true_nodes, shown.corruption.true_edges) == (ref.nodes, ref.edges)
        assert (shown.nodes, shown.edges) != (ref.nodes, ref.edges)  # what the agent saw was damaged
    assert agent.reset_args[0][1] == agent.seen[0].graph  # reset shows turn 0's corrupted graph too
    assert agent.seen[0].graph != task.graph


def test_corruption_round_trips_through_the_episode_json() -> None:
    rec = run_episode(SAMPLE[1], build_agent("interpreter"), mode="reference", seed=0, observe=Corruptor(0.4))
    doc = json.loads(json.dumps(episode_to_json(rec)))
    assert episode_from_json(doc) == rec
    assert "corruption" in doc["steps"][0]
    clean = episode_to_json(run_episode(SAMPLE[1], build_agent("interpreter"), mode="reference", seed=0))
    assert all("corruption" not in s for s in clean["steps"])  # records of true runs are unchanged


def test_progress_of_the_interpreter_drops_with_noise() -> None:
    agent = build_agent("interpreter")

    def tp(rate: float) -> float:
        obs = Corruptor(rate) if rate else None
        recs = [run_episode(t, agent, mode="feedback", seed=0, observe=obs) for t in SAMPLE]
        return sum(r.official_progress or 0.0 for r in recs) / len(recs)

    clean, low, high = tp(0.0), tp(0.1), tp(0.4)
    assert clean == 1.0
    assert clean > low >= high


def test_run_folder_pins_the_noise_rate(tmp_path: Path) -> None:
    tasks = SAMPLE[:2]
    summary = run_benchmark(tasks, "interpreter", mode="feedback", out_dir=tmp_path, observe=Corruptor(0.2))
    run = json.loads((tmp_path / "run.json").read_text())
    assert run["observe"] == "corrupted" and run["noise_rate"] == 0.2
    assert summary["episodes"]["finished"] == 2
    with pytest.raises(ConfigError, match="noise_rate"):
        run_benchmark(tasks, "interpreter", mode="feedback", out_dir=tmp_path, observe=Corruptor(0.3))
    assert "observe" not in json.loads((_clean(tmp_path) / "run.json").read_text())


def _clean(tmp: Path) -> Path:
    out = tmp / "clean"
    run_benchmark(SAMPLE[:1], "interpreter", mode="feedback", out_dir=out)
    return out


def test_bad_observation_options_are_config_errors() -> None:
    with pytest.raises(ConfigError, match="noise rate"):
        Corruptor(1.5)
    with pytest.raises(ConfigError, match="unknown observation"):
        observation_model("blurry")
    assert observation_model("true") is None
