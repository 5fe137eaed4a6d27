"""Instruction reading (the official judge's classification) on sample and non-sample wordings."""

from __future__ import annotations

import pytest

from robosr.errors import InstructionError, SchemaError
from robosr.schema.wire import from_wire
from robosr.tasks.gsr.judge import JudgeKind, JudgeSpec, evaluator_goal, read_instruction
from robosr.world.goals import evaluate
from tests.tasks.gsr_helpers import CAB, DRAWERS, HIGH, LOW, MID

SCENE = from_wire(
    ["table", "red_box", "blue_box", "yellow_box", "blue_lid_box(closed)", "red_cube1", "red_cube2", "blue_cube1",
     "yellow_mug1", "yellow_mug2", "red_mug1", "white_yellow_mug", "red_coffee_mug", "porcelain_mug", "milk",
     "popcorn", "yellow_book", CAB, f"{LOW}(closed)", f"{MID}(closed)", f"{HIGH}(open)"],
    ["red_box(on)table", "blue_box(on)table", "yellow_box(on)table", "blue_lid_box(on)table", "red_cube1(on)table",
     "red_cube2(in)blue_box", "blue_cube1(on)table", "yellow_mug1(on)table", "yellow_mug2(in)red_box",
     "red_mug1(on)table", "white_yellow_mug(on)table", "red_coffee_mug(on)table", "porcelain_mug(in)red_box",
     "milk(on)table", "popcorn(on)table", "yellow_book(in)yellow_box", f"{CAB}(on)table"],
)
MUGS = ("yellow_mug1", "yellow_mug2", "red_mug1", "white_yellow_mug", "red_coffee_mug", "porcelain_mug")
ON_TABLE = ("red_cube1", "blue_cube1", "yellow_mug1", "red_mug1", "white_yellow_mug", "red_coffee_mug", "milk",
            "popcorn")


@pytest.mark.parametrize(
    ("text", "objects", "target", "relation"),
    [
        ("move all red_cubes into blue_box.", ("red_cube1", "red_cube2"), "blue_box", "in"),
        ("move all red_cubes in blue_box", ("red_cube1", "red_cube2"), "blue_box", "in"),  # "in" for "into"
        ("Move all red_cubes in the blue_box", ("red_cube1", "red_cube2"), "blue_box", "in"),
        ("Put all the red cubes into the blue box", ("red_cube1", "red_cube2"), "blue_box", "in"),
        ("move all red cubes to the blue lid box", ("red_cube1", "red_cube2"), "blue_lid_box", "in"),
        ("move all cubes into blue_lid_box", ("red_cube1", "red_cube2", "blue_cube1"), "blue_lid_box", "in"),
        ("move all mugs into drawer_middle", MUGS, MID, "in"),  # untargeted, LIBERO mugs count
        ("move all the mugs into the middle drawer", MUGS, MID, "in"),
        ("move all yellow_mugs into red_box", ("yellow_mug1", "yellow_mug2"), "red_box", "in"),
        ("move all yellow mugs into red_box", ("yellow_mug1", "yellow_mug2"), "red_box", "in"),
        ("move all items on table into drawer_low", ON_TABLE, LOW, "in"),
        ("move everything on the table into red_box", ON_TABLE, "red_box", "in"),
        ("move all items into drawer_low",
         ("red_cube1", "red_cube2", "blue_cube1", *MUGS[:4], "red_coffee_mug", "porcelain_mug", "milk", "popcorn",
          "yellow_book"), LOW, "in"),
        ("move all yellow objects into blue_box", ("yellow_mug1", "yellow_mug2", "yellow_book"), "blue_box", "in"),
        ("put all the cubes on the table", ("red_cube1", "red_cube2", "blue_cube1"), "table", "on"),
        ("move all mugs to table", MUGS, "table", "on"),
        ("move all red cubes and blue cubes into yellow_box", ("red_cube1", "red_cube2", "blue_cube1"), "yellow_box",
         "in"),
        ("put the milk and the popcorn into red_box", ("milk", "popcorn"), "red_box", "in"),
        ("put the red_cube1 onto the yellow_book", ("red_cube1",), "yellow_book", "on"),
        ("move all red_mugs into blue_box", ("red_mug1",), "blue_box", "in"),  # red_coffee_mug is not a red_mug
        ("put each mug into drawer_low", MUGS, LOW, "in"),  # "each" + one drawer named: still move-all
    ],
)
def test_move_all(text: str, objects: tuple[str, ...], target: str, relation: str) -> None:
    spec = read_instruction(text, SCENE)
    assert spec.kind is JudgeKind.MOVE_ALL
    assert set(spec.objects) == set(objects), spec.objects
    assert (spec.target, spec.relation) == (target, relation)
    goal = evaluator_goal(spec, SCENE, text)
    assert goal.description == text
    ev = evaluate(goal, SCENE)
    assert ev.conditions[0].total == len(objects)


def test_yellow_mugs_never_select_white_yellow_mug() -> None:
    for text in ("move all yellow_mugs into red_box", "move all yellow mugs into the red box",
                 "move all yellow objects into blue_box"):
        assert "white_yellow_mug" not in read_instruction(text, SCENE).objects


@pytest.mark.parametrize(
    ("text", "kind"),
    [
        ("Put all the mugs and cubes into their corresponding colored boxes", JudgeKind.COLOUR_BOX),
        ("put every cube and mug into the box of the matching colour", JudgeKind.COLOUR_BOX),
        ("Sort the cubes and mugs into the boxes by colour", JudgeKind.COLOUR_BOX),
        ("place the milk, the popcorn, and the book into different drawer layers of the cabinet.",
         JudgeKind.DISTINCT_DRAWER),
        ("put the milk, the popcorn and the yellow_book in separate drawers", JudgeKind.DISTINCT_DRAWER),
        ("Put all the cubes and mugs into the drawers by color—one color per drawer level",
         JudgeKind.COLOUR_PER_DRAWER),
        ("put the cubes and mugs in the drawers, one colour per drawer", JudgeKind.COLOUR_PER_DRAWER),
    ],
)
def test_other_judges(text: str, kind: JudgeKind) -> None:
    spec = read_instruction(text, SCENE)
    assert spec.kind is kind
    if kind is JudgeKind.DISTINCT_DRAWER:
        assert spec.objects == ("milk", "popcorn", "yellow_book") and spec.drawers == DRAWERS
    elif kind is JudgeKind.COLOUR_PER_DRAWER:
        assert spec.drawers == DRAWERS
        assert set(spec.objects) == {"red_cube1", "red_cube2", "blue_cube1", "yellow_mug1", "yellow_mug2", "red_mug1"}
    else:  # GSR-named cubes and mugs whose colour has a box
        assert set(spec.objects) == {"red_cube1", "red_cube2", "blue_cube1", "yellow_mug1", "yellow_mug2", "red_mug1"}


@pytest.mark.parametrize(
    ("text", "fragment"),
    [("dance with the robot", "no destination"), ("move all red_cubes", "no destination"),
     ("put the cubes into different drawers", "names no items"),
     ("move all the stuff into red_box", "cannot tell which objects")],
)
def test_unreadable_instructions(text: str, fragment: str) -> None:
    with pytest.raises(InstructionError) as info:
        read_instruction(text, SCENE)
    assert fragment in str(info.value) and text in str(info.value)


def test_judge_spec_json() -> None:
    spec = read_instruction("move all mugs into drawer_middle", SCENE)
    assert JudgeSpec.from_json(spec.to_json()) == spec
    with pytest.raises(SchemaError, match="unknown judge kind 'vibes'"):
        JudgeSpec.from_json({**spec.to_json(), "kind": "vibes"})
    with pytest.raises(SchemaError, match=r"unknown key\(s\) \['extra'\]"):
        JudgeSpec.from_json({**spec.to_json(), "extra": 1})


def test_colours_pair_with_the_kind_that_follows_them() -> None:
    from robosr.schema import from_wire
    from robosr.tasks.gsr.judge import read_instruction

    nodes = ["table", "red_box", "red_cube1", "blue_cube1", "red_mug1", "blue_mug1"]
    g = from_wire(nodes, [f"{n}(on)table" for n in nodes[1:]])
    spec = read_instruction("move the red cubes and blue mugs into red_box", g)
    assert set(spec.objects) == {"red_cube1", "blue_mug1"}
