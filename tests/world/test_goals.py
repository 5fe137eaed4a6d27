"""Goals: selectors, every condition kind, per-condition breakdown and progress, JSON form."""

from __future__ import annotations

import json

import pytest

from robosr.errors import GoalError, SchemaError, UnknownKeyError, VersionError
from robosr.schema.wire import from_wire
from robosr.world.goal_io import goal_dumps, goal_from_json, goal_to_json
from robosr.world.goals import (
    AnyOf,
    Assignment,
    Goal,
    HasState,
    Located,
    NotLocated,
    Selector,
    evaluate,
    goal_objects,
    ground,
)
from robosr.world.model import World, apply_command
from tests.corpus import CORPUS

CAB = "short_cabinet"
LOW, MID, HIGH = f"{CAB}/drawer_low", f"{CAB}/drawer_middle", f"{CAB}/drawer_high"

SCENE = from_wire(
    ["table", "red_box", "blue_box", "blue_lid_box(closed)", "yellow_mug1", "yellow_mug2", "white_yellow_mug",
     "red_cube1", "red_cube2", "blue_cube1", "porcelain_mug", "milk", CAB, f"{LOW}(open)", f"{MID}(closed)",
     f"{HIGH}(closed)"],
    ["red_box(on)table", "blue_box(on)table", "blue_lid_box(on)table", "yellow_mug1(on)table",
     "yellow_mug2(in)red_box", "white_yellow_mug(on)table", "red_cube1(in)blue_box", "red_cube2(on)table",
     "blue_cube1(in)red_box", "porcelain_mug(on)table", f"milk(in){LOW}", f"{CAB}(on)table"],
)


@pytest.mark.parametrize(
    ("selector", "expected"),
    [
        (Selector(family="yellow_mug"), ("yellow_mug1", "yellow_mug2")),
        (Selector(colour="yellow"), ("yellow_mug1", "yellow_mug2")),
        (Selector(colour="white"), ("porcelain_mug",)),
        (Selector(categories=("mug",)), ("yellow_mug1", "yellow_mug2", "white_yellow_mug", "porcelain_mug")),
        (Selector(categories=("cube", "mug"), colour="red"), ("red_cube1", "red_cube2")),
        (Selector(located=("on", "table"), exclude_categories=("box", "lid_box")),
         ("yellow_mug1", "white_yellow_mug", "red_cube2", "porcelain_mug")),
        (Selector(located=("in", "red_box")), ("yellow_mug2", "blue_cube1")),
        (Selector(located=("at", "red_box")), ("yellow_mug2", "blue_cube1")),
        (Selector(names=("milk", "red_cube2")), ("red_cube2", "milk")),
        (Selector(categories=("cube",), exclude=("red_cube1",)), ("red_cube2", "blue_cube1")),
        (Selector(), ("red_box", "blue_box", "blue_lid_box", "yellow_mug1", "yellow_mug2", "white_yellow_mug",
                      "red_cube1", "red_cube2", "blue_cube1", "porcelain_mug", "milk")),  # movable only
    ],
)
def test_selectors(selector: Selector, expected: tuple[str, ...]) -> None:
    assert selector.resolve(SCENE) == expected


def test_white_yellow_mug_is_not_a_yellow_mug() -> None:
    assert not Selector(family="yellow_mug").matches(SCENE, "white_yellow_mug")
    assert not Selector(colour="yellow").matches(SCENE, "white_yellow_mug")
    assert Selector(categories=("mug",)).matches(SCENE, "white_yellow_mug")


def test_selector_naming_unknown_object() -> None:
    with pytest.raises(GoalError, match="'ghost', which is not in the scene"):
        Selector(names=("ghost",)).resolve(SCENE)


def test_object_selected_initially_but_gone_later() -> None:
    goal = Goal((Located(Selector(family="red_cube"), "in", "blue_box"),))
    later = SCENE.without_nodes(["red_cube2"])
    with pytest.raises(GoalError, match=r"goal objects \['red_cube2'\] \(selected on the initial scene\)"):
        evaluate(goal, later, initial=SCENE)


def test_located_breakdown_and_progress() -> None:
    goal = Goal((Located(Selector(family="yellow_mug"), "in", "red_box"),
                 Located(Selector(categories=("cube",)), "at", "blue_box")))
    ev = evaluate(goal, SCENE)
    assert not ev.satisfied
    assert [(c.achieved, c.total, c.satisfied) for c in ev.conditions] == [(1, 2, False), (1, 3, False)]
    assert ev.progress == pytest.approx(2 / 5)
    assert ev.conditions[0].unmet == ("every yellow_mug in red_box: yellow_mug1",)
    assert set(ev.unmet) == {"every yellow_mug in red_box: yellow_mug1",
                             "every cube at blue_box: red_cube2", "every cube at blue_box: blue_cube1"}


def test_in_on_at_relations() -> None:
    g = from_wire(["table", "red_box", "red_cube1", "red_cube2"],
                  ["red_box(on)table", "red_cube1(on)red_box", "red_cube2(in)red_box"])
    assert evaluate(Goal((Located("red_cube1", "on", "red_box"),)), g).satisfied
    assert not evaluate(Goal((Located("red_cube1", "in", "red_box"),)), g).satisfied
    assert evaluate(Goal((Located(Selector(categories=("cube",)), "at", "red_box"),)), g).satisfied
    assert evaluate(Goal((Located("red_box", "in", "table"),)), g).satisfied  # the table is only ever "on"
    assert evaluate(Goal((Located("red_cube2", "in", ("blue_box", "red_box")),)), g.with_nodes(
        [*g.nodes, *from_wire(["blue_box"], []).nodes])).satisfied


def test_selectors_resolve_on_the_initial_scene() -> None:
    goal = Goal((Located(Selector(located=("on", "table"), categories=("cube",)), "in", "blue_box"),))
    g0 = from_wire(["table", "blue_box", "red_cube1", "red_cube2"],
                   ["blue_box(on)table", "red_cube1(on)table", "red_cube2(in)blue_box"])
    g1 = apply_command(g0, "move red_cube1 in blue_box").graph
    assert evaluate(goal, g1, initial=g0).satisfied  # red_cube1 was selected on g0
    assert evaluate(goal, g1).conditions[0].total == 0  # re-selected on g1: nothing on the table


def test_not_located_has_state_and_progress() -> None:
    goal = Goal((NotLocated(Selector(exclude=("red_cube2",)), "at", LOW), HasState(MID, "open"),
                 HasState("blue_lid_box", "closed")))
    ev = evaluate(goal, SCENE)
    assert [(c.satisfied, c.achieved, c.total) for c in ev.conditions] == [
        (False, 9, 10), (False, 0, 1), (True, 1, 1)]
    assert ev.conditions[0].unmet == ("no object except red_cube2 at short_cabinet/drawer_low: milk",)
    assert NotLocated("milk", "in", LOW).describe() == f"no milk in {LOW}"
    assert ev.conditions[1].unmet == (f"{MID} is open",)


def test_assignment_distinct_and_not() -> None:
    g = from_wire(["table", "red_box", "blue_box", "red_cube1", "blue_cube1", "milk"],
                  ["red_box(on)table", "blue_box(on)table", "red_cube1(in)red_box", "blue_cube1(in)red_box",
                   "milk(on)table"])
    groups = (Selector(names=("red_cube1",)), Selector(names=("blue_cube1",)))
    distinct = evaluate(Goal((Assignment(groups, "in", ("red_box", "blue_box"), distinct=True),)), g)
    shared = evaluate(Goal((Assignment(groups, "in", ("red_box", "blue_box"), distinct=False),)), g)
    assert shared.satisfied and shared.progress == 1.0
    assert not distinct.satisfied and distinct.progress == 0.5
    assert distinct.conditions[0].unmet in (("red_cube1 to blue_box",), ("blue_cube1 to blue_box",))
    whole = evaluate(Goal((Assignment((Selector(names=("red_cube1", "blue_cube1")), "milk"), "in",
                                      ("red_box", "blue_box")),)), g)
    assert (whole.conditions[0].achieved, whole.conditions[0].total) == (2, 3)
    assert whole.conditions[0].unmet == ("milk to blue_box",)


def test_more_groups_than_distinct_targets_is_unsatisfiable_but_scored() -> None:
    g = from_wire(["table", "red_box", "blue_box", "red_cube1", "blue_cube1", "milk"],
                  ["red_box(on)table", "blue_box(on)table", "red_cube1(in)red_box", "blue_cube1(in)blue_box",
                   "milk(on)table"])
    goal = Goal((Assignment(("red_cube1", "blue_cube1", "milk"), "in", ("red_box", "blue_box")),))
    ev = evaluate(goal, g)
    assert not ev.satisfied and (ev.conditions[0].achieved, ev.conditions[0].total) == (2, 3)
    assert ev.conditions[0].unmet == ("milk: no distinct target left for its group",)
    from robosr.planning.search import PlanStatus, plan_graph

    assert plan_graph(g, goal).status is PlanStatus.UNSOLVABLE


def test_any_of_takes_the_best_alternative() -> None:
    goal = Goal((AnyOf((Goal((Located("yellow_mug1", "in", "red_box"),)),
                        Goal((Located("yellow_mug2", "in", "red_box"), Located("blue_cube1", "in", "red_box"))))),))
    ev = evaluate(goal, SCENE)
    assert ev.satisfied and ev.progress == 1.0 and ev.conditions[0].total == 2
    miss = evaluate(Goal((AnyOf((Goal((Located("yellow_mug1", "in", "blue_box"),)),
                                 Goal((Located("milk", "on", "table"), Located("red_cube2", "on", "table"))))),)),
                    SCENE)
    assert not miss.satisfied and (miss.conditions[0].achieved, miss.conditions[0].total) == (1, 2)


def test_ground_goal_fast_paths_agree_with_evaluate() -> None:
    for task in CORPUS.values():
        w = task.world()
        gg = task.ground_goal(w)
        ev = gg.evaluate(w.initial)
        assert gg.satisfied(w.initial) == ev.satisfied
        assert (gg.heuristic(w.initial) == 0) == ev.satisfied
        assert 0.0 <= ev.progress <= 1.0


def test_empty_goal_is_satisfied() -> None:
    ev = evaluate(Goal(()), SCENE)
    assert ev.satisfied and ev.progress == 1.0 and ev.conditions == ()


@pytest.mark.parametrize(
    ("goal", "fragment"),
    [
        (Goal((Located("ghost", "in", "red_box"),)), "goal object 'ghost'"),
        (Goal((Located("milk", "in", "ghost_box"),)), "goal target 'ghost_box'"),
        (Goal((Located("milk", "under", "red_box"),)), "relation 'under'"),
        (Goal((HasState("milk", "open"),)), "'milk' to be open, but it has no open/closed state"),
        (Goal((HasState("ghost", "open"),)), "goal object 'ghost'"),
        (Goal((HasState("blue_lid_box", "ajar"),)), "'ajar' must be 'open' or 'closed'"),
        (Goal((AnyOf(()),)), "at least one alternative"),
    ],
)
def test_grounding_errors(goal: Goal, fragment: str) -> None:
    with pytest.raises(GoalError) as info:
        ground(goal, World(SCENE))
    assert fragment in str(info.value)


def test_goal_objects() -> None:
    goal = Goal((Located(Selector(family="yellow_mug"), "in", "red_box"), HasState(MID, "open"),
                 AnyOf((Goal((NotLocated("milk", "at", LOW),)),))))
    assert goal_objects(goal, SCENE) == ("red_box", "yellow_mug1", "yellow_mug2", "milk", LOW, MID)


# -- JSON -----------------------------------------------------------------------------------
ALL_KINDS = Goal(
    (
        Located(Selector(categories=("cube", "mug"), colour="red", family="red_cube", names=("a",),
                         located=("on", "table"), exclude=("b",), exclude_categories=("box",)), "in", "red_box"),
        Located("milk", "at", ("red_box", "blue_box")),
        NotLocated(Selector(exclude=("milk",)), "at", LOW),
        HasState(MID, "closed"),
        Assignment(("milk", Selector(names=("red_cube1", "red_cube2"))), "in", (LOW, MID, HIGH), distinct=False),
        AnyOf((Goal((Located("milk", "on", "table"),), "alt one"), Goal((HasState(LOW, "open"),)))),
    ),
    "every kind of condition",
)


@pytest.mark.parametrize("goal", [ALL_KINDS, *(t.goal for t in CORPUS.values())])
def test_goal_json_round_trip(goal: Goal) -> None:
    assert goal_from_json(json.loads(goal_dumps(goal))) == goal
    assert goal_from_json(goal_to_json(goal)) == goal


@pytest.mark.parametrize(
    ("mutate", "error", "fragment"),
    [
        (lambda d: d.update(extra=1), UnknownKeyError, "$: unknown key(s) ['extra']"),
        (lambda d: d["conditions"][0].update(weight=2), UnknownKeyError, "$.conditions[0]: unknown key(s)"),
        (lambda d: d["conditions"][0]["subject"].update(all=True), UnknownKeyError, "$.conditions[0].subject"),
        (lambda d: d["conditions"][0]["subject"]["select"].update(shape="round"), UnknownKeyError,
         "$.conditions[0].subject.select"),
        (lambda d: d["conditions"][5]["alternatives"][0].update(x=1), UnknownKeyError,
         "$.conditions[5].alternatives[0]"),
        (lambda d: d["conditions"][5]["alternatives"][0]["conditions"][0].update(x=1), UnknownKeyError,
         "$.conditions[5].alternatives[0].conditions[0]"),
        (lambda d: d["conditions"][0].update(type="near"), SchemaError, "$.conditions[0].type: unknown condition"),
        (lambda d: d["conditions"][4].update(distinct="yes"), SchemaError, "$.conditions[4]"),
        (lambda d: d["conditions"][0]["subject"]["select"].update(located=["on"]), SchemaError, "located"),
        (lambda d: d["conditions"][3].update(state=1), SchemaError, "$.conditions[3].state"),
        (lambda d: d.update(version=2), VersionError, "$.version"),
        (lambda d: d.update(version=True), VersionError, "$.version"),
        (lambda d: d.update(format="robosr.task"), SchemaError, "$.format"),
        (lambda d: d.pop("conditions"), SchemaError, "missing required key(s) ['conditions']"),
    ],
)
def test_goal_json_is_strict(mutate, error: type[Exception], fragment: str) -> None:  # type: ignore[no-untyped-def]
    doc = goal_to_json(ALL_KINDS)
    mutate(doc)
    with pytest.raises(error) as info:
        goal_from_json(doc)
    assert fragment in str(info.value)


def test_forbidden_conditions_gate_success_but_earn_no_progress() -> None:
    from robosr.schema import from_wire
    from robosr.world.goals import Goal, Located, NotLocated, Selector, evaluate

    g = from_wire(["table", "red_box", "red_cube1", "milk"],
                  ["red_box(on)table", "red_cube1(on)table", "milk(on)table"])
    goal = Goal((Located("red_cube1", "in", "red_box"), NotLocated(Selector(exclude=("red_cube1",)), "in", "red_box")))
    ev = evaluate(goal, g)
    assert ev.progress == 0.0 and not ev.satisfied  # the untouched scene earns nothing for "nothing else"
    assert ev.conditions[1].constraint and ev.conditions[1].satisfied
    only_forbidden = Goal((NotLocated("milk", "in", "red_box"),))
    assert evaluate(only_forbidden, g).progress == 1.0


def test_an_empty_name_list_selects_nothing_and_round_trips() -> None:
    from robosr.schema import from_wire
    from robosr.world.goal_io import goal_from_json, goal_to_json
    from robosr.world.goals import Goal, Located, Selector

    g = from_wire(["table", "red_box", "red_cube1"], ["red_box(on)table", "red_cube1(on)table"])
    assert Selector(names=()).resolve(g) == ()
    assert Selector().resolve(g) == ("red_box", "red_cube1")
    goal = Goal((Located(Selector(names=()), "in", "red_box"),))
    assert goal_from_json(goal_to_json(goal)) == goal
    assert goal_from_json(goal_to_json(Goal((Located(Selector(), "in", "red_box"),)))).conditions[0].subject.names is None
