"""Validation reports every problem in one pass, each naming its object."""

from __future__ import annotations

import pytest

from robosr.errors import SceneGraphInvalid
from robosr.schema.graph import Edge, Node, SceneGraph
from robosr.schema.validate import ProblemCode, validate
from robosr.schema.vocab import DEFAULT_RELATIONS, RelationKind, RelationSpec
from robosr.schema.wire import from_wire, make_node


def broken() -> SceneGraph:
    nodes = ["table", "red_box", "red_box", "red_cube1", "blue_cube1", "milk(open)", "blue_lid_box",
             "yellow_box", "blue_box", "green_cube1", "yellow_cube1"]
    edges = [
        "red_cube1(in)red_box", "red_cube1(on)table",  # two locations
        "blue_cube1(in)milk",  # in a non-container
        "ghost(on)table",  # unknown subject
        "green_cube1(on)nowhere",  # unknown object
        "yellow_box(on)blue_box", "blue_box(on)yellow_box",  # support cycle
        "yellow_cube1(under)table",  # unknown relation
        "milk(adjacent)milk",  # self edge
        "blue_lid_box(on)table", "blue_lid_box(on)table",  # duplicate edge (and two locations)
    ]
    return from_wire(nodes, edges)


def test_every_problem_reported_in_one_pass() -> None:
    report = validate(broken())
    assert not report.ok
    got = {(p.code, p.subject) for p in report.problems}
    expected = {
        (ProblemCode.DUPLICATE_NODE, "red_box"),
        (ProblemCode.MULTIPLE_LOCATIONS, "red_cube1"),
        (ProblemCode.NOT_A_CONTAINER, "blue_cube1"),
        (ProblemCode.UNKNOWN_NODE, "ghost"),
        (ProblemCode.UNKNOWN_NODE, "nowhere"),
        (ProblemCode.LOCATION_CYCLE, "blue_box"),
        (ProblemCode.UNKNOWN_RELATION, "yellow_cube1"),
        (ProblemCode.SELF_EDGE, "milk"),
        (ProblemCode.STATE_NOT_ALLOWED, "milk"),
        (ProblemCode.MISSING_STATE, "blue_lid_box"),
        (ProblemCode.DUPLICATE_EDGE, "blue_lid_box"),
        (ProblemCode.MULTIPLE_LOCATIONS, "blue_lid_box"),
    }
    assert got == expected
    for p in report.problems:  # each message is about its object
        assert p.subject in str(p)


def test_messages_say_what_is_expected() -> None:
    msgs = {(p.code, p.subject): p.message for p in validate(broken()).problems}
    by_code = {code: m for (code, _), m in msgs.items()}
    assert "(red_cube1(in)red_box, red_cube1(on)table)" in msgs[ProblemCode.MULTIPLE_LOCATIONS, "red_cube1"]
    assert "'milk' is a 'item', which cannot contain objects" in by_code[ProblemCode.NOT_A_CONTAINER]
    assert "blue_box -> yellow_box -> blue_box" in by_code[ProblemCode.LOCATION_CYCLE]
    assert "unknown relation 'under'" in by_code[ProblemCode.UNKNOWN_RELATION]
    assert "defined 2 times" in by_code[ProblemCode.DUPLICATE_NODE]


def test_raise_if_invalid_lists_every_problem() -> None:
    report = validate(broken())
    with pytest.raises(SceneGraphInvalid) as info:
        report.raise_if_invalid()
    assert len(info.value.problems) == len(report.problems)
    assert f"{len(report.problems)} problem(s)" in str(info.value)
    validate(from_wire(["table"], [])).raise_if_invalid()  # no problem, no error


def test_three_cycle_and_part_cycle() -> None:
    g = from_wire(["table", "red_box", "blue_box", "yellow_box"],
                  ["red_box(on)blue_box", "blue_box(on)yellow_box", "yellow_box(on)red_box"])
    cycles = [p for p in validate(g).problems if p.code is ProblemCode.LOCATION_CYCLE]
    assert len(cycles) == 1 and cycles[0].subject == "blue_box"
    parts = SceneGraph((make_node("a"), make_node("b")), (Edge("a", "part_of", "b"), Edge("b", "part_of", "a")))
    assert {p.code for p in validate(parts).problems} == {ProblemCode.PART_CYCLE}


def test_invalid_state_and_over_capacity() -> None:
    g = from_wire(["table", "plate", "red_cube1", "red_cube2"], ["red_cube1(in)plate", "red_cube2(in)plate"])
    g = g.with_nodes([*g.nodes, Node("lamp", "item", state="dim")])
    codes = {(p.code, p.subject) for p in validate(g).problems}
    assert codes == {(ProblemCode.OVER_CAPACITY, "plate"), (ProblemCode.INVALID_STATE, "lamp")}


def test_hand_is_a_pseudo_node_and_spatial_relations_are_free() -> None:
    g = from_wire(["table", "red_cube1", "milk", "ketchup"],
                  ["red_cube1(in)hand", "milk(on)table", "ketchup(on)table", "milk(adjacent)ketchup",
                   "ketchup(partially_occluded)milk", "milk(tilted_against)ketchup"])
    assert validate(g).ok


def test_extended_relation_vocabulary() -> None:
    g = from_wire(["table", "milk", "ketchup"], ["milk(on)table", "ketchup(behind)milk"])
    assert [p.code for p in validate(g).problems] == [ProblemCode.UNKNOWN_RELATION]
    vocab = DEFAULT_RELATIONS.extend(RelationSpec("behind", RelationKind.SPATIAL))
    assert validate(g, vocab).ok


def test_sample_and_corpus_graphs_validate() -> None:
    from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
    from tests.corpus import CORPUS

    graphs = [t.graph for t in load_gsr_tasks(sample_configs_path())] + [t.graph() for t in CORPUS.values()]
    for g in graphs:
        assert validate(g).ok, [str(p) for p in validate(g).problems]
