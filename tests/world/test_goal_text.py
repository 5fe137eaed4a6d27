"""Goal text: strict parsing, deterministic rendering, JSON round trips, grounding problems."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosr.tasks.generate import generate_tasks
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.world.goal_ground import compact_goal, ground_names
from robosr.world.goal_io import goal_from_json, goal_to_json
from robosr.world.goal_text import (
    GoalGroundingError,
    GoalSyntaxError,
    ProblemKind,
    parse_goal_text,
    render_goal,
)
from robosr.world.goals import AnyOf, Assignment, Goal, HasState, Located, NotLocated, Selector, ground
from robosr.world.model import World

NAMES = st.sampled_from(["red_cube1", "blue_box", "milk", "short_cabinet/drawer_low", "drawer_high", "a", "b-2",
                         "x.y", "table", "Plate3", "in_box", "nothing", "onion"])
KINDS = st.sampled_from(["cube", "mug", "lid_box", "book", "drawer"])
COLOURS = st.sampled_from(["red", "yellow", "blue", "green", "white"])
RELS = st.sampled_from(["in", "on", "at"])
name_lists = st.lists(NAMES, max_size=3, unique=True).map(tuple)

selectors = st.one_of(
    name_lists.map(lambda ns: Selector(names=ns)),
    st.builds(Selector, categories=st.lists(KINDS, max_size=2, unique=True).map(tuple),
              colour=st.none() | COLOURS, family=st.none() | st.sampled_from(["red_mug", "blue_cube"]),
              located=st.none() | st.tuples(RELS, NAMES), exclude=name_lists,
              exclude_categories=st.lists(KINDS, max_size=2, unique=True).map(tuple),
              exclude_colours=st.lists(COLOURS, max_size=2, unique=True).map(tuple)),
)
subjects = st.one_of(NAMES, selectors)
targets = st.one_of(NAMES, st.lists(NAMES, min_size=1, max_size=3, unique=True).map(tuple))
simple = st.one_of(
    st.builds(Located, subjects, RELS, targets),
    st.builds(NotLocated, subjects, RELS, targets),
    st.builds(HasState, NAMES, st.sampled_from(["open", "closed"])),
    st.builds(Assignment, st.lists(subjects, min_size=1, max_size=3).map(tuple), RELS, name_lists, st.booleans()),
)
conditions = st.one_of(simple, st.lists(st.lists(simple, min_size=1, max_size=2).map(lambda cs: Goal(tuple(cs))),
                                        min_size=2, max_size=3).map(lambda gs: AnyOf(tuple(gs))))
goals = st.lists(conditions, min_size=1, max_size=4).map(lambda cs: Goal(tuple(cs)))


@settings(max_examples=300, deadline=None)
@given(goals)
def test_text_round_trips_through_json(goal: Goal) -> None:
    text = render_goal(goal)
    back = parse_goal_text(text)
    assert back == goal
    assert goal_from_json(goal_to_json(back)) == goal
    assert render_goal(back) == text  # deterministic


@pytest.mark.parametrize("text, token, expected", [
    ("red_cube1 into blue_box", "into", "in|on|at"),
    ("red_cube1 in", "", "a name"),
    ("{a, b in c", "in", "'}'"),
    ("drawer_low opened", "opened", "open|closed"),
    ("every red in box", "in", "a category"),
    ("each of a, b in distinct c", "c", "'{'"),
])
def test_syntax_errors_name_the_token_and_what_was_expected(text: str, token: str, expected: str) -> None:
    with pytest.raises(GoalSyntaxError) as e:
        parse_goal_text(text)
    assert e.value.token == token
    assert expected in e.value.expected
    assert "expected one of" in str(e.value)


def test_grounded_lines_are_the_goal_interp_answers() -> None:
    g = parse_goal_text("red_cube1 in blue_box\nmilk not in drawer_low\ndrawer_low open")
    assert g.conditions == (Located("red_cube1", "in", "blue_box"), NotLocated("milk", "in", "drawer_low"),
                            HasState("drawer_low", "open"))


def test_only_expands_to_nothing_else_in_the_targets() -> None:
    g = parse_goal_text("each of milk, popcorn in distinct {d1, d2} only")
    assert len(g.conditions) == 3
    assert isinstance(g.conditions[1], NotLocated) and g.conditions[1].target == "d1"
    assert render_goal(g) == "each of milk, popcorn in distinct {d1, d2} only"


def test_except_colour_keeps_the_other_colours_and_the_multi_coloured() -> None:
    t = next(t for t in generate_tasks(2, 3) if len({n.colours for n in t.graph.nodes if n.category == "cube"}) > 2)
    g = parse_goal_text("every cube except yellow in red_box")
    sel = g.conditions[0].subject  # type: ignore[union-attr]
    assert isinstance(sel, Selector) and sel.exclude_colours == ("yellow",)
    cubes = [n for n in t.graph.nodes if n.category == "cube" and n.affordances.movable]
    assert set(sel.resolve(t.graph)) == {n.id for n in cubes if n.colours != ("yellow",)}
    assert render_goal(g) == "every cube except yellow in red_box"
    # compaction writes a complement with one colour left out as the exclusion, not as a name list
    checked = 0
    for c in sorted({n.colours[0] for n in cubes if len(n.colours) == 1}):
        rest = tuple(n.id for n in cubes if n.colours != (c,))
        if len({n.colours for n in cubes if n.id in rest}) < 2:
            continue  # one colour left: "every red cube" is shorter
        text = render_goal(compact_goal(Goal((Located(Selector(names=rest), "in", "red_box"),)), t.graph))
        assert text == f"every cube except {c} in red_box"
        checked += 1
    assert checked  # the scene has three cube colours, so at least one complement spans two


def _tasks():  # type: ignore[no-untyped-def]
    return load_gsr_tasks(sample_configs_path()) + generate_tasks(1, 5)


def test_every_task_goal_renders_parses_and_compacts_to_the_same_objects() -> None:
    for t in _tasks():
        assert parse_goal_text(render_goal(t.goal)) == Goal(t.goal.conditions)
        compact = render_goal(compact_goal(t.goal, t.graph))
        assert len(compact) < len(render_goal(t.goal)) or t.suite == "GCG"
        grounded = ground_names(parse_goal_text(compact), t.graph)
        w = World(t.graph)
        a, b = ground(grounded, w, t.graph), ground(t.goal, w, t.graph)
        assert {tuple(sorted(p.objs)) for p in a.parts if hasattr(p, "objs")} == \
               {tuple(sorted(p.objs)) for p in b.parts if hasattr(p, "objs")}


def test_grounding_reports_every_problem() -> None:
    t = next(t for t in _tasks() if t.suite == "SAS" and t.level == "complex")
    g = parse_goal_text("red_cube9 in drawer_low\nmilk_box open\nevery green lid_box in drawer_low\ndrawer_low open")
    with pytest.raises(GoalGroundingError) as e:
        ground_names(g, t.graph)
    kinds = {(p.kind, p.name) for p in e.value.problems}
    assert (ProblemKind.UNKNOWN_NAME, "red_cube9") in kinds
    assert (ProblemKind.UNKNOWN_NAME, "milk_box") in kinds
    assert any(k is ProblemKind.EMPTY_SELECTION for k, _ in kinds)
    ok = ground_names(parse_goal_text("drawer_low open"), t.graph)
    assert ok.conditions == (HasState("short_cabinet/drawer_low", "open"),)


def test_more_distinct_groups_than_places_cannot_be_met() -> None:
    t = next(t for t in _tasks() if t.suite == "GCG" and t.level == "complex")
    groups = "each of {red_mug1, red_cube1}, {yellow_mug1, yellow_cube1}, {blue_mug1, blue_cube1} in distinct"
    with pytest.raises(GoalGroundingError) as e:
        ground_names(parse_goal_text(f"{groups} {{drawer_low, drawer_high}} only"), t.graph)
    assert [p.kind for p in e.value.problems] == [ProblemKind.TOO_FEW_TARGETS]
    assert "3 groups must go to distinct places" in str(e.value)
    ground_names(parse_goal_text(f"{groups} {{drawer_low, drawer_middle, drawer_high}} only"), t.graph)
    ground_names(parse_goal_text(groups.replace("distinct", "one of {drawer_low, drawer_high}")), t.graph)  # shared: fine
    with pytest.raises(GoalGroundingError, match="empty"):  # nowhere to go
        ground_names(parse_goal_text("red_mug1 in one of {}"), t.graph)
