"""Official scoring reproduces GSR-bench's judges, flaws included; the strict scorer fixes them."""

from __future__ import annotations

import pytest

from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.tasks.gsr.judge import official_score
from robosr.tasks.scoring import score_final
from tests.tasks.gsr_helpers import HIGH, LOW, MID, cabinet, final, gsr_task

# -- move-all -------------------------------------------------------------------------------
MOVE = gsr_task(["table", "blue_box", "red_cube1", "red_cube2", "yellow_cube1"],
                ["blue_box(on)table", "red_cube1(on)table", "red_cube2(on)table", "yellow_cube1(on)table"],
                "move all red_cubes into blue_box.")


def test_move_all_progress() -> None:
    s = score_final(MOVE, final(MOVE, {"red_cube1": "in blue_box"}))
    assert (s.official.progress, s.official.success) == (0.5, False)
    assert (s.strict.progress, s.strict.success) == (0.5, False)
    done = score_final(MOVE, final(MOVE, {"red_cube1": "in blue_box", "red_cube2": "in blue_box"}))
    assert done.official.success and done.strict.success and done.evaluation.satisfied
    assert done.official.detail == "2/2 at blue_box"


def test_flaw_on_the_target_counts_as_in() -> None:
    on_top = final(MOVE, {"red_cube1": "on blue_box", "red_cube2": "on blue_box"})
    s = score_final(MOVE, on_top)
    assert (s.official.progress, s.official.success) == (1.0, True)  # the official flaw
    assert (s.strict.progress, s.strict.success) == (0.0, False)  # fixed
    assert "red_cube1" in s.strict.detail


def test_first_location_edge_is_what_counts() -> None:
    from robosr.schema.wire import from_wire, to_wire

    nodes, edges = to_wire(final(MOVE, {"red_cube1": "in blue_box", "red_cube2": "in blue_box"}))
    stale = from_wire(nodes, ["red_cube1(on)table", *edges])  # a duplicate, earlier edge wins
    assert official_score(MOVE.judge, stale).progress == 0.5  # type: ignore[arg-type]


EMPTY = gsr_task(["table", "red_box", *cabinet("open"), "milk", "red_cube1"],
                 ["red_box(on)table", "short_cabinet(on)table", "milk(in)red_box", "red_cube1(in)red_box"],
                 "move all items on table into drawer_low", number=100)


def test_flaw_empty_selection_is_success() -> None:
    assert EMPTY.judge is not None and EMPTY.judge.objects == ()
    s = score_final(EMPTY, EMPTY.graph)
    assert (s.official.progress, s.official.success) == (None, True)  # 0/0: a success, progress undefined
    assert (s.strict.progress, s.strict.success) == (0.0, False)
    assert "empty selection" in s.official.detail and s.strict.detail == "empty selection"


# -- colour box -----------------------------------------------------------------------------
def test_colour_box_counts_out_of_six() -> None:
    task = load_gsr_tasks(sample_configs_path())[6]
    assert task.number == 131
    start = score_final(task, task.graph)
    assert start.official.progress == 0.0 and not start.official.success
    half = final(task, {"red_cube1": "in red_box", "blue_cube1": "in blue_box", "yellow_cube1": "in yellow_box"})
    s = score_final(task, half)
    assert s.official.progress == 0.5 and s.strict.progress == 0.5
    wrong = final(task, {"red_cube1": "in blue_box"})
    assert score_final(task, wrong).official.progress == 0.0
    small = gsr_task(["table", "red_box", "red_cube1"], ["red_box(on)table", "red_cube1(in)red_box"],
                     "put the cubes into their corresponding colored boxes", number=130)
    s = score_final(small, small.graph)  # GSR divides by 6 whatever the scene holds
    assert (s.official.progress, s.official.success) == (pytest.approx(1 / 6), False)
    assert s.strict.success


# -- distinct drawers -----------------------------------------------------------------------
DISTINCT = gsr_task(["table", *cabinet(), "milk", "popcorn", "yellow_book", "ketchup"],
                    ["short_cabinet(on)table", "milk(on)table", "popcorn(on)table", "yellow_book(on)table",
                     "ketchup(on)table"],
                    "place the milk, the popcorn, and the book into different drawer layers of the cabinet.",
                    number=141)


@pytest.mark.parametrize(
    ("moves", "points", "strict_ok"),
    [
        ({"milk": f"in {LOW}", "popcorn": f"in {MID}", "yellow_book": f"in {HIGH}"}, 3.0, True),
        ({"milk": f"in {LOW}", "popcorn": f"in {LOW}", "yellow_book": f"in {MID}"}, 1.5, False),  # 0.5 + 1
        ({"milk": f"in {LOW}", "popcorn": f"in {LOW}", "yellow_book": f"in {LOW}"}, 0.8, False),  # all share
        ({"milk": f"in {LOW}", "ketchup": f"in {LOW}", "popcorn": f"in {MID}", "yellow_book": f"in {HIGH}"}, 0.0,
         False),  # J2: one unrelated object in any drawer zeroes the whole score
        ({"milk": f"in {LOW}", "popcorn": f"in {LOW}", "yellow_book": f"in {LOW}", "ketchup": f"in {LOW}"}, 0.0,
         False),
        ({"milk": f"in {LOW}"}, 1.0, False),
        ({}, 0.0, False),
    ],
)
def test_distinct_drawer_points(moves: dict[str, str], points: float, strict_ok: bool) -> None:
    s = score_final(DISTINCT, final(DISTINCT, moves))
    assert s.official.progress == pytest.approx(points / 3)
    assert s.official.success is (points == 3.0)
    assert s.strict.success is strict_ok
    assert s.official.detail.startswith(f"{points:g}/3 drawer points")


def test_distinct_drawer_on_a_drawer_is_in_it_officially_only() -> None:
    moves = {"milk": f"on {LOW}", "popcorn": f"in {MID}", "yellow_book": f"in {HIGH}"}
    s = score_final(DISTINCT, final(DISTINCT, moves))
    assert s.official.success and not s.strict.success


# -- colour per drawer ----------------------------------------------------------------------
PER = gsr_task(["table", *cabinet(), "red_cube1", "red_mug1", "blue_cube1", "blue_mug1", "yellow_cube1",
                "yellow_mug1", "milk"],
               ["short_cabinet(on)table", "red_cube1(on)table", "red_mug1(on)table", "blue_cube1(on)table",
                "blue_mug1(on)table", "yellow_cube1(on)table", "yellow_mug1(on)table", "milk(on)table"],
               "Put all the cubes and mugs into the drawers by color—one color per drawer level", number=180)
SORTED = {"red_cube1": f"in {LOW}", "red_mug1": f"in {LOW}", "blue_cube1": f"in {MID}", "blue_mug1": f"in {MID}",
          "yellow_cube1": f"in {HIGH}", "yellow_mug1": f"in {HIGH}"}


def test_colour_per_drawer_success() -> None:
    s = score_final(PER, final(PER, SORTED))
    assert s.official.success and s.official.progress == 1.0 and s.strict.success


def test_flaw_colour_never_checked_per_drawer() -> None:
    mixed = {"red_cube1": f"in {LOW}", "blue_mug1": f"in {LOW}", "blue_cube1": f"in {MID}", "yellow_mug1": f"in {MID}",
             "yellow_cube1": f"in {HIGH}", "red_mug1": f"in {HIGH}"}
    s = score_final(PER, final(PER, mixed))
    assert (s.official.progress, s.official.success) == (1.0, True)  # the official flaw
    assert not s.strict.success and s.strict.progress < 1.0  # fixed


@pytest.mark.parametrize(
    ("moves", "points", "ok"),
    [
        ({**SORTED, "milk": f"in {LOW}"}, 4, False),  # an unrelated object zeroes its drawer
        ({k: v for k, v in SORTED.items() if k != "yellow_mug1"}, 5, False),  # 2 + 2 + 1
        ({**SORTED, "yellow_cube1": f"in {LOW}"}, 3, False),  # three in low -> 0, high holds one -> 1
        ({}, 0, False),
    ],
)
def test_colour_per_drawer_points(moves: dict[str, str], points: int, ok: bool) -> None:
    s = score_final(PER, final(PER, moves))
    assert s.official.progress == pytest.approx(points / 6)
    assert s.official.success is ok
    assert s.official.detail == f"{points}/6 drawer points"


def test_official_success_needs_every_cube_and_mug_in_a_drawer() -> None:
    extra = gsr_task(["table", *cabinet(), "red_cube1", "red_mug1", "blue_cube1", "blue_mug1", "yellow_cube1",
                      "yellow_mug1", "green_cube1"],
                     ["short_cabinet(on)table", *(f"{x}(on)table" for x in ("red_cube1", "red_mug1", "blue_cube1",
                                                                             "blue_mug1", "yellow_cube1",
                                                                             "yellow_mug1", "green_cube1"))],
                     "put the cubes and mugs in the drawers, one colour per drawer", number=179)
    s = score_final(extra, final(extra, SORTED))
    assert s.official.progress == 1.0 and not s.official.success  # green_cube1 is left out


def test_sample_initial_scores_are_not_success() -> None:
    for task in load_gsr_tasks(sample_configs_path()):
        s = score_final(task, task.graph)
        assert not s.official.success and not s.strict.success, task.number


def test_score_state_agrees_with_score_final_along_every_plan() -> None:
    from robosr.planning.search import plan
    from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
    from robosr.tasks.scoring import score_final, score_state
    from robosr.world.goals import ground
    from robosr.world.model import World

    for task in load_gsr_tasks(sample_configs_path()):
        world = World(task.graph)
        goal = ground(task.goal, world)
        state = world.initial
        for action in (None, *plan(world, goal).actions):
            if action is not None:
                state = world.apply(state, action).state
            graph = world.to_graph(state)
            a, b = score_state(task, goal, state, graph), score_final(task, graph)
            assert (a.official, a.strict, a.evaluation) == (b.official, b.strict, b.evaluation), task.id
