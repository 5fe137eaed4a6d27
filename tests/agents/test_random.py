"""The random floor agent: seeded, valid-looking commands over observed names."""

from __future__ import annotations

import pytest

from robosr.agents.base import AGENTS, Observation, build_agent
from robosr.agents.random import command_space
from robosr.bench.runner import run_episode
from robosr.errors import ConfigError
from robosr.world.commands import extract_command, parse_command
from tests.bench.tiny import tiny_task


def _replies(agent, task, n):  # type: ignore[no-untyped-def]
    agent.reset(task.instruction, task.graph)
    return [agent.act(Observation(task.id, task.instruction, task.graph, i, "feedback")) for i in range(n)]


def test_commands_look_valid_and_use_only_observed_names() -> None:
    task = tiny_task()
    names = set(task.graph.ids)
    agent = build_agent("random", seed=3, end_probability=0.0)
    assert not AGENTS.get("random").privileged
    for reply in _replies(agent, task, 200):
        cmd = parse_command(extract_command(reply))
        assert cmd.obj in names and (cmd.target is None or cmd.target in names)
    space = command_space(task.graph)
    assert "move red_cube1 to table" in space and "move table to red_box" not in space
    assert len(space) == len(set(space)) == 5 * (1 + 4 * 2) + 6 * 2  # per object: to table, in|on 4 others; toggles


def test_seeded_and_uniform() -> None:
    task = tiny_task()
    a = _replies(build_agent("random", seed=1, end_probability=0.0), task, 300)
    b = _replies(build_agent("random", seed=1, end_probability=0.0), task, 300)
    c = _replies(build_agent("random", seed=2, end_probability=0.0), task, 300)
    assert a == b and a != c
    assert len(set(a)) > 0.6 * len(command_space(task.graph))  # 300 draws over 57 commands cover most


def test_end_probability_and_a_floor_score() -> None:
    assert all(r == "Action: END" for r in _replies(build_agent("random", end_probability=1.0), tiny_task(), 5))
    rec = run_episode(tiny_task(), build_agent("random", seed=0), mode="feedback", max_steps=10)
    assert len(rec.steps) <= 10
    with pytest.raises(ConfigError, match="end_probability"):
        build_agent("random", end_probability=2.0)
