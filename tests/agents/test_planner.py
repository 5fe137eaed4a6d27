"""The privileged planner agent: optimal plans, replanning from the observed graph, clear refusals."""

from __future__ import annotations

import pytest

from robosr.agents.base import AGENTS, Observation, build_agent
from robosr.agents.planner import PlannerAgent
from robosr.errors import ConfigError
from robosr.planning.search import plan
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.world.commands import extract_command
from robosr.world.goals import Goal, Located, ground
from robosr.world.model import World, apply_command
from tests.bench.tiny import tiny_task

SAMPLE = {t.number: t for t in load_gsr_tasks(sample_configs_path())}


def _obs(task, graph, step=0):  # type: ignore[no-untyped-def]
    return Observation(task.id, task.instruction, graph, step, "perturb")


def test_registered_privileged_and_optimal() -> None:
    assert "planner" in AGENTS and AGENTS.get("planner").privileged
    task = SAMPLE[180]
    agent = build_agent("planner")
    agent.reset(task.instruction, task.graph, task)
    w = World(task.graph)
    optimal = plan(w, ground(task.goal, w)).texts
    graph, got = task.graph, []
    for i in range(20):
        cmd = extract_command(agent.act(_obs(task, graph, i)))
        if cmd is None:
            break
        got.append(cmd)
        out = apply_command(graph, cmd)
        assert out.ok, (cmd, out.message)
        graph = out.graph
    assert tuple(got) == optimal
    assert "END" in agent.act(_obs(task, graph, len(got)))


def test_replans_when_the_observed_graph_differs_from_the_expected_one() -> None:
    task = tiny_task()
    agent = build_agent("planner")
    assert isinstance(agent, PlannerAgent)
    agent.reset(task.instruction, task.graph, task)
    first = extract_command(agent.act(_obs(task, task.graph)))
    g1 = apply_command(task.graph, first).graph
    assert agent.replans == 1
    # the environment drops the cube back on the table: the planner notices and moves it again
    g2 = apply_command(g1, f"move {first.split()[1]} to table").graph
    second = extract_command(agent.act(_obs(task, g2, 1)))
    assert agent.replans == 2 and second == first
    # an unperturbed step follows the plan without replanning
    g3 = apply_command(g2, second).graph
    extract_command(agent.act(_obs(task, g3, 2)))
    assert agent.replans == 2


def test_unsolvable_goal_ends_with_a_reason() -> None:
    task = tiny_task(goal=Goal((Located("red_cube1", "in", "red_box"), Located("red_cube1", "in", "blue_box"))))
    agent = build_agent("planner")
    agent.reset(task.instruction, task.graph, task)
    reply = agent.act(_obs(task, task.graph))
    assert reply.endswith("Action: END") and "no plan" in reply and "unsolvable" in reply


def test_needs_the_task_and_valid_options() -> None:
    agent = build_agent("planner")
    with pytest.raises(ConfigError, match="privileged"):
        agent.reset("x", tiny_task().graph, None)
    with pytest.raises(ConfigError, match="max_expansions"):
        build_agent("planner", max_expansions=0)
