"""The domain closed loop through the standard runner: environment outcomes, the domain agents, the interpreter."""

from __future__ import annotations

from functools import cache

import pytest

from robosr.agents.base import agent_config
from robosr.bench.env import DomainReason, Environment, Outcome
from robosr.bench.metrics import summarise
from robosr.bench.records import EndReason, EpisodeRecord, StepStatus, episode_from_json, episode_to_json
from robosr.bench.runner import run_episode
from robosr.domains import Domain, DomainTask, load_domain, load_tasks, shipped_tasks
from robosr.domains.env import DomainEnvironment
from robosr.domains.interpret import interpret
from robosr.errors import ConfigError, InstructionError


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


def _run(agent: str, **options: object) -> list[EpisodeRecord]:
    cfg = agent_config(agent, options)
    out = []
    for t in tasks().values():
        out.append(run_episode(t, cfg.build(), mode="feedback", max_steps=30, env=DomainEnvironment(household())))
    return out


@pytest.mark.parametrize("agent", ["domain-planner", "domain-goal-planner"])
def test_agents_complete_every_demo_optimally_through_the_runner(agent: str) -> None:
    records = _run(agent)
    assert all(r.strict_success and r.official_success for r in records), \
        [(r.task_id, r.end_reason, r.error) for r in records]
    for r in records:
        assert r.executed == tasks()[r.task_id].optimal and r.profile == "domain:household"
        assert r.suite == "household" and r.end_reason is EndReason.AGENT_END
        assert not any(s.status is StepStatus.REFUSED for s in r.steps)
        assert episode_from_json(episode_to_json(r)) == r  # the standard, strict record format
    if agent == "domain-goal-planner":
        assert {r.goal_match for r in records} == {"exact"}
    agg = summarise(records)["overall"]
    assert agg["success_rate"] == 1.0 and agg["task_progress"] == 1.0


def test_random_agent_is_a_floor_and_refusals_carry_the_domain_reason() -> None:
    records = _run("domain-random", seed=1)
    assert summarise(records)["overall"]["success_rate"] < 1.0
    refused = [s for r in records for s in r.steps if s.status is StepStatus.REFUSED]
    codes = household().reason_codes
    assert refused and all(isinstance(s.reason, DomainReason) and s.reason.code in codes for s in refused)


def test_flag_states_are_in_the_record() -> None:
    r = next(r for r in _run("domain-planner") if r.task_id == "household/coffee")
    assert "white_mug[filled]" in r.final_nodes


def test_only_feedback_mode() -> None:
    t = tasks()["household/lid_box"]
    with pytest.raises(ConfigError, match="feedback mode only"):
        run_episode(t, agent_config("domain-planner").build(), mode="perturb", env=DomainEnvironment(household()))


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
