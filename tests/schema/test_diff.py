"""Scene diffs: apply(a, diff(a, b)) == b, JSON round trip, strictness, conflicts."""

from __future__ import annotations

import json
import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosr.errors import DiffConflictError, SchemaError, VersionError
from robosr.schema.diff import SceneDiff, StateChange, apply_diff, diff
from robosr.schema.graph import Edge, SceneGraph
from robosr.schema.wire import from_wire, make_node
from robosr.world.model import World
from tests.scenes import all_actions, random_scene

SETTINGS = settings(max_examples=60, deadline=None)


def same(a: SceneGraph, b: SceneGraph) -> bool:
    """Equal as node set (with states) and edge set."""
    return set(a.nodes) == set(b.nodes) and set(a.edges) == set(b.edges) and len(a.nodes) == len(b.nodes)


def walk(graph: SceneGraph, rng: random.Random, steps: int) -> SceneGraph:
    world = World(graph)
    acts = all_actions(world)
    state = world.initial
    for _ in range(steps):
        valid = [a for a in acts if world.apply(state, a).ok]
        if valid:
            state = world.apply(state, rng.choice(valid)).state
    return world.to_graph(state)


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(0, 12))
def test_apply_diff_of_action_sequences(seed: int, steps: int) -> None:
    rng = random.Random(seed)
    a = random_scene(rng)
    b = walk(a, rng, steps)
    d = diff(a, b)
    assert same(apply_diff(a, d), b)
    assert SceneDiff.from_json_dict(json.loads(d.dumps())) == d
    assert diff(a, a).empty and diff(a, a).render() == "(no change)"


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(0, 2**32 - 1))
def test_apply_diff_between_unrelated_graphs(seed_a: int, seed_b: int) -> None:
    a = random_scene(random.Random(seed_a))
    b = random_scene(random.Random(seed_b))
    d = diff(a, b)
    assert same(apply_diff(a, d), b)
    assert SceneDiff.from_json_dict(d.to_json_dict()) == d


def test_diff_of_one_move_is_the_edge_change() -> None:
    a = from_wire(["table", "blue_lid_box(closed)", "red_cube1"], ["blue_lid_box(on)table", "red_cube1(on)table"])
    b = from_wire(["table", "blue_lid_box(open)", "red_cube1"], ["blue_lid_box(on)table", "red_cube1(in)blue_lid_box"])
    d = diff(a, b)
    assert d.removed_edges == (Edge("red_cube1", "on", "table"),)
    assert d.added_edges == (Edge("red_cube1", "in", "blue_lid_box"),)
    assert d.state_changes == (StateChange("blue_lid_box", "closed", "open"),)
    assert d.edges_only == d  # no node changes
    assert d.render() == "- red_cube1(on)table\n+ red_cube1(in)blue_lid_box\n~ blue_lid_box: closed -> open"


def test_node_changes_and_edges_only() -> None:
    a = from_wire(["table", "milk"], ["milk(on)table"])
    b = from_wire(["table", "ketchup"], ["ketchup(on)table"])
    d = diff(a, b)
    assert [n.id for n in d.added_nodes] == ["ketchup"] and d.removed_nodes == ("milk",)
    assert d.edges_only.added_nodes == () and d.edges_only.removed_nodes == ()
    assert "+ node ketchup" in d.render() and "- node milk" in d.render()


BASE = from_wire(["table", "blue_lid_box(closed)", "red_cube1"], ["blue_lid_box(on)table", "red_cube1(on)table"])


@pytest.mark.parametrize(
    ("d", "fragment"),
    [
        (SceneDiff(removed_nodes=("ghost",)), "removes node 'ghost'"),
        (SceneDiff(added_nodes=(make_node("red_cube1"),)), "adds node 'red_cube1'"),
        (SceneDiff(removed_edges=(Edge("red_cube1", "in", "blue_lid_box"),)), "removes edge red_cube1(in)blue_lid_box"),
        (SceneDiff(added_edges=(Edge("red_cube1", "on", "table"),)), "adds edge red_cube1(on)table"),
        (SceneDiff(state_changes=(StateChange("blue_lid_box", "open", "closed"),)), "expects 'blue_lid_box' to be 'open'"),
        (SceneDiff(state_changes=(StateChange("ghost", None, "open"),)), "state of 'ghost'"),
    ],
)
def test_conflicting_diffs_raise(d: SceneDiff, fragment: str) -> None:
    with pytest.raises(DiffConflictError) as info:
        apply_diff(BASE, d)
    assert fragment in str(info.value)


def test_a_diff_does_not_apply_twice() -> None:
    after = from_wire(["table", "blue_lid_box(open)", "red_cube1"], ["blue_lid_box(on)table", "red_cube1(on)table"])
    d = diff(BASE, after)
    once = apply_diff(BASE, d)
    with pytest.raises(DiffConflictError):
        apply_diff(once, d)


def _diff_doc() -> dict:  # type: ignore[type-arg]
    a = from_wire(["table", "milk", "blue_lid_box(open)"], ["milk(on)table", "blue_lid_box(on)table"])
    b = from_wire(["table", "ketchup", "blue_lid_box(closed)"], ["ketchup(in)blue_lid_box", "blue_lid_box(on)table"])
    return diff(a, b).to_json_dict()


@pytest.mark.parametrize(
    ("mutate", "error", "fragment"),
    [
        (lambda d: d.update(extra=[]), SchemaError, "$: unknown key(s) ['extra']"),
        (lambda d: d.pop("state_changes"), SchemaError, "missing required key(s) ['state_changes']"),
        (lambda d: d.update(version=2), VersionError, "$.version"),
        (lambda d: d.update(version=True), VersionError, "$.version"),
        (lambda d: d.update(format="robosr.scene_graph"), SchemaError, "$.format"),
        (lambda d: d["added_edges"].append(["a", "b"]), SchemaError, "$.added_edges[1]"),
        (lambda d: d["removed_edges"].append("a(on)b"), SchemaError, "$.removed_edges[1]"),
        (lambda d: d["state_changes"].append(["x", 1, "open"]), SchemaError, "$.state_changes[1]"),
        (lambda d: d["removed_nodes"].append(3), SchemaError, "$.removed_nodes[1]"),
        (lambda d: d.update(added_nodes={}), SchemaError, "$.added_nodes: expected a list"),
        (lambda d: d["added_nodes"][0].update(shape="box"), SchemaError, "$.added_nodes[0]: unknown key(s)"),
    ],
)
def test_diff_json_is_strict(mutate, error: type[Exception], fragment: str) -> None:  # type: ignore[no-untyped-def]
    doc = _diff_doc()
    mutate(doc)
    with pytest.raises(error) as info:
        SceneDiff.from_json_dict(doc)
    assert fragment in str(info.value)
