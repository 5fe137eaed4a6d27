"""PDDL export of domains: the text is what gets planned, and Fast Downward agrees with robosr's A*."""

from __future__ import annotations

import importlib.util
from functools import cache

import pytest

from robosr.domains import Domain, DomainTask, load_domain, load_tasks, shipped_tasks
from robosr.domains.pddl import export_domain_pddl, solve_fd
from robosr.domains.search import plan
from robosr.errors import PlanningError

HAVE_FD = all(importlib.util.find_spec(m) is not None for m in ("unified_planning", "up_fast_downward"))
needs_fd = pytest.mark.skipif(not HAVE_FD, reason="needs unified-planning + up-fast-downward (robosr[planning])")


@cache
def household() -> Domain:
    return load_domain("household")


@cache
def tasks() -> tuple[DomainTask, ...]:
    return tuple(load_tasks(shipped_tasks("household"), household()))


def test_export_is_complete_pddl(tmp_path) -> None:  # type: ignore[no-untyped-def]
    task = next(t for t in tasks() if t.id == "household/set_table")
    w = task.world(household())
    pddl = export_domain_pddl(w, task.goal(w), name=task.id)
    assert "(:requirements :adl)" in pddl.domain and "(:action place_on" in pddl.domain
    assert "(after cup1 plate1)" in pddl.problem and "(after cup2 plate2)" in pddl.problem
    dp, pp = pddl.write(tmp_path, task.id)
    assert dp.read_text() == pddl.domain and pp.read_text() == pddl.problem
    assert pddl.domain.count("(") == pddl.domain.count(")") and pddl.problem.count("(") == pddl.problem.count(")")


def test_unexpressible_rules_are_refused() -> None:
    robosr = load_domain("robosr")
    task = tasks()[0]
    from robosr.domains import DomainWorld, ground_goal
    from robosr.schema.wire import from_wire

    w = DomainWorld(robosr, from_wire(["table", "red_box", "red_cube1"], ["red_box(on)table", "red_cube1(on)table"]))
    with pytest.raises(PlanningError, match="cannot be written in PDDL"):
        export_domain_pddl(w, ground_goal("in(red_cube1, red_box)", w), name=task.id)


@pytest.mark.planning
@needs_fd
@pytest.mark.parametrize("index", range(6))
def test_fast_downward_agrees_on_plan_length(index: int) -> None:
    task = tasks()[index]
    w = task.world(household())
    goal = task.goal(w)
    fd = solve_fd(w, goal, timeout=120)
    ours = plan(w, goal)
    assert fd.solved and ours.solved
    assert len(fd.actions) == ours.length == task.optimal
    s = w.initial
    for a in fd.actions:  # Fast Downward's plan is valid under the domain's own semantics
        out = w.apply(s, a)
        assert out.ok, (w.text(a), out.message)
        s = out.state
    assert goal.satisfied(w, s)
