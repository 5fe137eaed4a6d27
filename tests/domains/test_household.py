"""The shipped household domain: every demo task is solved optimally (A* = BFS = the task's ``optimal``)."""

from __future__ import annotations

from functools import cache

import pytest

from robosr.domains import DAction, Domain, DomainTask, load_domain, load_tasks, shipped_tasks
from robosr.domains.search import bfs, plan


@cache
def household() -> Domain:
    return load_domain("household")


@cache
def tasks() -> dict[str, DomainTask]:
    return {t.id: t for t in load_tasks(shipped_tasks("household"), household())}


DEMOS = ["household/adjacent", "household/basket_shelf", "household/coffee", "household/lid_box",
         "household/set_table", "household/stacking"]


def test_every_demo_ships() -> None:
    assert sorted(tasks()) == DEMOS
    assert all(t.instruction and t.optimal for t in tasks().values())


@pytest.mark.parametrize("task_id", DEMOS)
def test_demo_solved_optimally(task_id: str) -> None:
    task = tasks()[task_id]
    w = task.world(household())
    goal = task.goal(w)
    assert not goal.satisfied(w, w.initial)
    result = plan(w, goal)
    assert result.solved and result.length == task.optimal, result.texts
    s = w.initial
    for text in result.texts:  # the rendered commands parse back and replay to the goal
        act = w.resolve(text, s)
        assert isinstance(act, DAction)
        out = w.apply(s, act)
        assert out.ok, out.message
        s = out.state
    assert goal.satisfied(w, s)
    assert w.state_of(w.to_graph(s)) == s  # the graph carries every fact (order, flags, hand)
    if task_id != "household/basket_shelf":  # BFS needs ~40 s there; benchmarks/domains.py checks it
        assert bfs(w, goal).length == result.length


def test_refusals_have_reasons_and_messages() -> None:
    task = tasks()["household/coffee"]
    w = task.world(household())
    s = w.initial

    def step(text: str) -> tuple[bool, str | None, str]:
        nonlocal s
        act = w.resolve(text, s)
        out = act if not isinstance(act, DAction) else w.apply(s, act)
        if out.ok:
            s = out.state
        return out.ok, out.reason, out.message

    assert step("pour carafe into white_mug") == (False, "not_held",
                                                 "'carafe' is not in the hand; grasp it by its handle first")
    assert step("pour carafe into table")[1] == "not_a_cup"
    assert step("grasp white_mug")[1] == "not_graspable"
    assert step("grasp carafe/handle")[0]
    assert step("put white_mug on table") == (False, "hand_busy", "the hand holds 'carafe'; put it down first")
    assert step("pour carafe into white_mug") == (False, "vessel_empty", "'carafe' is empty")
    assert step("press the espresso_button") == (False, "unknown_object", "'espresso_button' is not in the scene")
    # the carafe must stand on the machine when it runs: pressing now leaves it empty
    assert step("press coffee_machine/button")[0]
    assert step("pour carafe into white_mug")[1] == "vessel_empty"


def test_stacking_and_adjacency_effects() -> None:
    task = tasks()["household/adjacent"]
    w = task.world(household())
    act = w.resolve("move the blue_block next to green_cube")
    assert isinstance(act, DAction)
    out = w.apply(w.initial, act)
    assert (out.ok, out.reason) == (False, "object_covered")  # the red cube is stacked on it
    s = w.apply(w.initial, DAction("place_on", ("red_cube", "table"))).state
    s = w.apply(s, DAction("place_next_to", ("blue_block", "green_cube"))).state
    assert ("adjacent", "blue_block", "green_cube") in s.facts and ("on", "blue_block", "shelf") in s.facts
    g = w.to_graph(s)
    assert sum(e.relation == "adjacent" for e in g.edges) == 1
    s2 = w.apply(s, DAction("place_on", ("blue_block", "table"))).state
    assert not any(f[0] == "adjacent" for f in s2.facts)  # moving away forgets neighbours


def test_random_walks_round_trip_through_graphs() -> None:
    """Every reachable state survives to_graph -> state_of; refusals never change the state."""
    import random

    rng = random.Random(7)
    for task in tasks().values():
        w = task.world(household())
        acts = w.ground_actions()
        s = w.initial
        for _ in range(40):
            a = rng.choice(acts)
            out = w.apply(s, a)
            if not out.ok:
                assert out.state == s and out.reason and out.message
                continue
            s = out.state
            assert w.state_of(w.to_graph(s)) == s, (task.id, w.text(a))


@pytest.mark.parametrize("task_id", DEMOS)
def test_goal_text_round_trips(task_id: str) -> None:
    from robosr.domains import ground_goal
    from robosr.domains.goals import goal_text

    task = tasks()[task_id]
    w = task.world(household())
    goal = task.goal(w)
    assert ground_goal(goal_text(goal), w) == goal
