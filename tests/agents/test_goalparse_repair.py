"""Repairs of a model's answer: the narrowing of the decoding grammar, and answers mended without the model."""

from __future__ import annotations

import pytest

from robosr.agents.goalparse.faithful import left_out, unaccounted
from robosr.agents.goalparse.repair import completed, pruned, retargeted
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.world.goal_ground import ground_names
from robosr.world.goal_text import parse_goal_text, render_goal


@pytest.fixture(scope="module")
def scene():  # type: ignore[no-untyped-def]
    """Red, yellow and blue boxes, one mug and one cube of each colour, a three-drawer cabinet."""
    return load_gsr_tasks(sample_configs_path())[6].graph


def _goal(text: str, graph):  # type: ignore[no-untyped-def]
    return ground_names(parse_goal_text(text), graph)


_BY_COLOUR = "every drawer should end up with the cubes and mugs of just one colour"
_DRAWERS = "{drawer_low, drawer_middle, drawer_high}"


def test_an_object_a_plural_leaves_out_joins_the_group_of_its_colour(scene) -> None:  # type: ignore[no-untyped-def]
    short = _goal(f"each of {{red_mug1, red_cube1}}, {{yellow_mug1, yellow_cube1}}, {{blue_mug1}} in distinct "
                  f"{_DRAWERS} only", scene)
    assert left_out(_BY_COLOUR, short, scene) == ["blue_cube1"] and unaccounted(_BY_COLOUR, short, scene)
    fixed = completed(_BY_COLOUR, short, scene)
    assert fixed is not None and not unaccounted(_BY_COLOUR, fixed, scene)
    right = _goal(f"each of {{red_mug1, red_cube1}}, {{yellow_mug1, yellow_cube1}}, {{blue_mug1, blue_cube1}} in "
                  f"distinct {_DRAWERS} only", scene)
    assert render_goal(fixed) == render_goal(right)  # "only" now lets the blue cube into its drawer too
    # so does a listed subject among located conditions that sort by colour
    spread = "move the cubes and the mugs into the drawers, one colour per drawer"
    fixed = completed(spread, _goal("{red_mug1, red_cube1} in drawer_low\n{yellow_mug1, yellow_cube1} in "
                                    "drawer_middle\n{blue_mug1} in drawer_high", scene), scene)
    assert fixed is not None and not unaccounted(spread, fixed, scene)
    assert "{blue_mug1, blue_cube1} in short_cabinet/drawer_high" in render_goal(fixed)


def test_one_listed_subject_of_the_colour_and_kind_takes_what_its_plural_left_out() -> None:
    from robosr.tasks.generate import generate_tasks

    # five red mugs and a yellow box: "the red cups" answered by one of them
    g = next(t for t in generate_tasks(2, 0) if t.number == 16).graph
    mugs = sorted(n for n in g.ids if n.startswith("red_mug"))
    ins = "the red cups belong in the yellow box"
    fixed = completed(ins, _goal(f"{mugs[0]} in yellow_box", g), g)
    assert len(mugs) == 5 and fixed is not None and not unaccounted(ins, fixed, g)
    assert set(mugs) <= set(fixed.conditions[0].subject.names)  # type: ignore[union-attr]


def test_completion_needs_exactly_one_place_for_what_is_left_out(scene) -> None:  # type: ignore[no-untyped-def]
    assert completed(_BY_COLOUR, _goal(f"each of {{red_mug1, red_cube1}}, {{yellow_mug1, yellow_cube1}}, "
                                       f"{{blue_mug1, blue_cube1}} in distinct {_DRAWERS}", scene), scene) is None
    # no group of the blue cube's colour: nothing to add it to
    assert completed("put the cubes in the red box", _goal("{red_cube1, yellow_cube1} in red_box", scene),
                     scene) is None
    # a goal that does not sort by colour: the blue mug's place is not the blue cube's
    mixed = _goal("{red_cube1, yellow_cube1} in red_box\nblue_mug1 in yellow_box", scene)
    assert left_out("put the cubes in the red box and the blue mug in the yellow box", mixed, scene) == ["blue_cube1"]
    assert completed("put the cubes in the red box and the blue mug in the yellow box", mixed, scene) is None


def test_pruning_leaves_out_each_line_in_turn() -> None:
    assert pruned("a in b") == []
    assert pruned("a in b\nc in d\ne in f") == ["c in d\ne in f", "a in b\ne in f", "a in b\nc in d"]


def test_named_targets_are_those_named_by_colour_level_or_kind(scene) -> None:  # type: ignore[no-untyped-def]
    from robosr.agents.goalparse.repair import named_targets
    from robosr.prompts.goals import scene_roles

    targets = scene_roles(scene)[1]
    assert named_targets("the blue crate should get the red cube", scene, targets) == ["blue_box"]
    assert named_targets("the red cube goes in the second drawer from the bottom", scene, targets) == [
        "short_cabinet/drawer_middle"]
    assert named_targets("put the red cube somewhere", scene, targets) == []  # names none: no narrowing
    assert named_targets("put every cube except the blue ones in the red box", scene, targets) == ["red_box"]
    drawers = [t for t in targets if "/drawer_" in t]  # by id, as levels are
    assert set(named_targets("every drawer should get the cubes of one colour", scene, targets)) == set(drawers)
    assert set(named_targets("put the red cube in the cabinet", scene, targets)) == set(drawers)
    assert named_targets("put the red cube in the top drawer", scene, targets) == ["short_cabinet/drawer_high"]
    assert named_targets("the red lidded box is where the blue cube goes", scene, targets) == ["red_box"]


def test_named_colours_are_those_given_to_objects(scene) -> None:  # type: ignore[no-untyped-def]
    from robosr.agents.goalparse.repair import named_colours

    assert named_colours("the yellow crate should get the red and the blue cubes", scene) == ["red", "blue"]
    assert named_colours("put everything in the yellow box", scene) == []
    assert named_colours("the red lidded box is where the yellow cups belong", scene) == ["yellow"]


def test_an_answer_sent_to_places_never_named_is_sent_to_the_named_ones(scene) -> None:  # type: ignore[no-untyped-def]
    boxes = _goal("every red cube/mug in red_box\nevery yellow cube/mug in yellow_box\nevery blue cube/mug in blue_box",
                  scene)
    assert unaccounted(_BY_COLOUR, boxes, scene)  # one box per colour: no drawer in it
    fixed = retargeted(_BY_COLOUR, boxes, scene)
    assert fixed is not None and not unaccounted(_BY_COLOUR, fixed, scene)
    assert render_goal(fixed) == ("each of {red_mug1, red_cube1}, {yellow_mug1, yellow_cube1}, {blue_mug1, blue_cube1} "
                                  "in distinct {short_cabinet/drawer_low, short_cabinet/drawer_middle, "
                                  "short_cabinet/drawer_high}")
    # one place named: everything goes there
    one = retargeted("put the red cube in the top drawer", _goal("red_cube1 in red_box", scene), scene)
    assert one is not None and render_goal(one) == "red_cube1 in short_cabinet/drawer_high"
    # a goal already using a named place, or naming none, is left alone
    assert retargeted("put the red cube in the top drawer", _goal("red_cube1 in drawer_high", scene), scene) is None
    assert retargeted("put the red cube away", _goal("red_cube1 in red_box", scene), scene) is None
