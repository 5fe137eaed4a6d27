"""The domain closed loop: environment outcomes, the planner and goal-planner agents, and the interpreter."""

from __future__ import annotations

from functools import cache

import pytest

from robosr.bench.env import DomainReason, Environment, Outcome
from robosr.domains import Domain, DomainTask, load_domain, load_tasks, shipped_tasks
from robosr.domains.env import DomainEnvironment, run_suite, summarize
from robosr.domains.interpret import interpret
from robosr.errors import InstructionError


@cache
def household() -> Domain:
    return load_domain("household")


@cache
def tasks() -> dict[str, DomainTask]:
    return {t.id: t for t in load_tasks(shipped_tasks("household"), household())}


def test_environment_outcomes() -> None:
    env = DomainEnvironment(household())
    assert isinstance(env, Environment) and env.profile == "domain:household"
    g0 = env.reset(tasks()["household/lid_box"])
    assert env.observe() == g0
    out = env.step("put red_cube in lid_box")
    assert out.status is Outcome.REFUSED and out.message == "'lid_box' is closed; open it first"
    assert out.reason == DomainReason("target_closed")
    assert env.last_reason == "target_closed" and out.graph == g0
    assert env.step("fly red_cube to the moon").status is Outcome.UNPARSEABLE
    assert env.step("Action: open the lid_box.").status is Outcome.EXECUTED
    assert env.observe().node("lid_box").state == "open"
    env.close()


@pytest.mark.parametrize("agent", ["planner", "goal-planner"])
def test_agents_complete_every_demo_optimally(agent: str) -> None:
    episodes = run_suite(household(), list(tasks().values()), agent)
    assert all(e.success for e in episodes), [(e.task, e.unmet, e.agent_error) for e in episodes]
    summary = summarize(episodes)
    assert summary["success_rate"] == 1.0 and summary["efficiency"] == 1.0 and summary["refused"] == 0


def test_random_agent_is_a_floor() -> None:
    episodes = run_suite(household(), list(tasks().values()), "random", seed=1, max_steps=10)
    assert summarize(episodes)["success_rate"] < 1.0  # type: ignore[operator]
    assert all(e.to_json()["format"] == "robosr.domain_episode" for e in episodes)


@pytest.mark.parametrize("task_id", sorted(tasks()))
def test_instructions_read_as_the_evaluator_goal(task_id: str) -> None:
    task = tasks()[task_id]
    w = task.world(household())
    assert interpret(task.instruction, w) == task.goal(w)


def test_interpreter_refuses_what_it_cannot_read() -> None:
    w = tasks()["household/basket_shelf"].world(household())
    with pytest.raises(InstructionError, match="no object or category of the scene is called 'spoon'"):
        interpret("put the spoon in the basket", w)
    with pytest.raises(InstructionError, match="ambiguous"):
        interpret("put the cup in the basket", w)
    with pytest.raises(InstructionError, match="expected put/move/place"):
        interpret("juggle the plates", w)
    assert interpret("put the white cup in the basket and close the lid box", w).describe() == \
        "in(cup1, basket) & not open(lid_box)"
