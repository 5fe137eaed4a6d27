"""Every precondition rule of FORMAT.md §3: its reason code, rule number, message and precedence."""

from __future__ import annotations

import pytest

from robosr.errors import CommandParseError, SceneGraphError
from robosr.schema.graph import Edge
from robosr.schema.wire import from_wire, to_wire
from robosr.world.commands import Command, parse_command
from robosr.world.model import IN, ON, Action, Note, Outcome, Reason, World, apply_command
from tests.corpus import CORPUS, replay

CAB = "short_cabinet"
LOW, MID, HIGH = f"{CAB}/drawer_low", f"{CAB}/drawer_middle", f"{CAB}/drawer_high"

RULES = {
    Reason.UNKNOWN_OBJECT: 1, Reason.UNKNOWN_TARGET: 1, Reason.CUBE_IN_COVERED_CONTAINER: 2,
    Reason.OBJECT_COVERED: 3, Reason.SOURCE_CLOSED: 4, Reason.SOURCE_COVERED: 4, Reason.SOURCE_DRAWER_BLOCKED: 4,
    Reason.CONTAINER_INTO_CONTAINER: 5, Reason.TARGET_IS_CUBE_OR_MUG: 6, Reason.TARGET_COVERED: 7,
    Reason.TARGET_CLOSED: 8, Reason.TARGET_DRAWER_BLOCKED: 9, Reason.TARGET_FULL: 10, Reason.ALREADY_THERE: 11,
}


def ten_cubes_world(container: str = "milk") -> World:
    """Hand-built: 10 cubes already (in) ``container`` (unreachable from a valid scene, see corpus)."""
    cubes = [f"white_cube{k}" for k in range(1, 11)]
    nodes = ["table", container, *cubes, "red_cube1", "red_mug1"]
    edges = [f"{container}(on)table", *(f"{c}(in){container}" for c in cubes), "red_cube1(on)table",
             "red_mug1(on)table"]
    return World(from_wire(nodes, edges))


def refusals() -> dict[Reason, tuple[str, Outcome]]:
    """One refused command per reason: from the corpus, plus the hand-built 10-cube rule."""
    found: dict[Reason, tuple[str, Outcome]] = {}
    for task in CORPUS.values():
        for bad in task.invalid:
            run = replay(task.world(), bad.commands)
            found.setdefault(bad.reason, (bad.commands[-1], run.outcomes[-1]))
    w = ten_cubes_world()
    found[Reason.TARGET_FULL] = ("move red_cube1 in milk", w.move(w.initial, w.index["red_cube1"], w.index["milk"], IN))
    return found


REFUSALS = refusals()


def test_every_reason_is_reachable() -> None:
    assert set(REFUSALS) == set(Reason)


@pytest.mark.parametrize("reason", list(Reason), ids=lambda r: r.value)
def test_reason_rule_number_and_message(reason: Reason) -> None:
    text, out = REFUSALS[reason]
    assert not out.ok and out.reason is reason
    assert reason.rule == RULES.get(reason)
    msg = out.message
    if reason.rule is not None:
        assert msg.startswith(f"rule {reason.rule}: ")
    cmd = parse_command(text)
    named = [n for n in (cmd.obj, cmd.target) if n is not None and n in msg]
    assert named, f"message {msg!r} names neither object of {text!r}"
    assert "{" not in msg  # every placeholder filled


def test_reason_classes() -> None:
    assert {r for r in Reason if r.hallucination} == {Reason.UNKNOWN_OBJECT, Reason.UNKNOWN_TARGET}
    assert Reason.CONTAINER_INTO_CONTAINER.common_sense and Reason.TARGET_IS_CUBE_OR_MUG.common_sense
    assert not Reason.TARGET_CLOSED.common_sense and not Reason.SOURCE_DRAWER_BLOCKED.common_sense


def test_ten_cube_rule_counts_only_cubes_in() -> None:
    w = ten_cubes_world()
    s = w.initial
    out = w.move(s, w.index["red_cube1"], w.index["milk"], IN)
    assert out.reason is Reason.TARGET_FULL and out.message == "rule 10: 'milk' already holds 10 cubes"
    assert w.move(s, w.index["red_mug1"], w.index["milk"], IN).ok  # mugs are not counted
    assert w.move(s, w.index["red_cube1"], w.index["milk"], ON).ok  # on is not in
    nine = w.move(s, w.index["white_cube1"], w.index["table"], ON)
    assert w.move(nine.state, w.index["red_cube1"], w.index["milk"], IN).ok


def test_ten_cube_rule_precedes_box_capacity() -> None:
    w = ten_cubes_world("blue_box")  # over capacity: only a hand-built state can look like this
    assert w.move(w.initial, w.index["red_cube1"], w.index["blue_box"], IN).reason is Reason.TARGET_FULL
    out = w.move(w.initial, w.index["red_mug1"], w.index["blue_box"], IN)
    assert out.ok and out.note is Note.OVERFLOW_TO_TABLE and out.state == w.initial  # mug stays on the table


def _world(nodes: list[str], edges: list[str]) -> World:
    return World(from_wire(nodes, edges))


def _move(w: World, x: str, y: str, rel: int = IN) -> Outcome:
    return w.move(w.initial, w.index[x], w.index[y], rel)


def test_first_failing_rule_wins() -> None:
    w = _world(["table", "red_box", "blue_box", "yellow_box", "red_cube1", "milk", "blue_mug1"],
               ["red_box(on)table", "blue_box(on)red_box", "red_cube1(in)red_box", "milk(on)red_cube1",
                "yellow_box(on)table", "blue_mug1(on)yellow_box"])
    assert _move(w, "red_cube1", "yellow_box").reason is Reason.CUBE_IN_COVERED_CONTAINER  # 2 before 3
    assert _move(w, "red_box", "yellow_box").reason is Reason.OBJECT_COVERED  # 3 before 5
    assert _move(w, "yellow_box", "blue_box").reason is Reason.OBJECT_COVERED
    assert _move(w, "blue_box", "yellow_box").reason is Reason.CONTAINER_INTO_CONTAINER  # 5 before 7
    assert _move(w, "blue_box", "blue_mug1").reason is Reason.TARGET_IS_CUBE_OR_MUG
    assert _move(w, "blue_mug1", "red_box").reason is Reason.TARGET_COVERED


def test_rule_six_is_about_the_name() -> None:
    w = _world(["table", "milk", "porcelain_mug", "red_coffee_mug", "yellow_book"],
               ["milk(on)table", "porcelain_mug(on)table", "red_coffee_mug(on)table", "yellow_book(on)table"])
    assert _move(w, "milk", "porcelain_mug", ON).reason is Reason.TARGET_IS_CUBE_OR_MUG
    assert _move(w, "milk", "red_coffee_mug").reason is Reason.TARGET_IS_CUBE_OR_MUG
    assert _move(w, "milk", "yellow_book", ON).ok


@pytest.mark.parametrize(
    ("states", "target", "reason"),
    [
        (("open", "closed", "closed"), LOW, None),
        (("open", "open", "closed"), LOW, Reason.TARGET_DRAWER_BLOCKED),
        (("open", "closed", "open"), LOW, Reason.TARGET_DRAWER_BLOCKED),
        (("closed", "open", "closed"), MID, None),
        (("open", "open", "closed"), MID, None),  # a lower drawer does not block
        (("closed", "open", "open"), MID, Reason.TARGET_DRAWER_BLOCKED),
        (("open", "open", "open"), HIGH, None),
        (("open", "open", "closed"), HIGH, Reason.TARGET_CLOSED),
    ],
)
def test_drawer_rule_on_the_target(states: tuple[str, str, str], target: str, reason: Reason | None) -> None:
    w = _world(["table", CAB, *(f"{d}({s})" for d, s in zip((LOW, MID, HIGH), states)), "milk"],
               [f"{CAB}(on)table", "milk(on)table"])
    out = _move(w, "milk", target)
    assert out.reason is reason
    if reason is Reason.TARGET_DRAWER_BLOCKED:
        assert "drawer rule" in out.message and target in out.message


@pytest.mark.parametrize(
    ("states", "source", "reason"),
    [
        (("open", "closed", "closed"), LOW, None),
        (("open", "closed", "open"), LOW, Reason.SOURCE_DRAWER_BLOCKED),
        (("closed", "closed", "closed"), LOW, Reason.SOURCE_CLOSED),
        (("open", "open", "closed"), MID, None),
        (("closed", "open", "open"), MID, Reason.SOURCE_DRAWER_BLOCKED),
        (("open", "open", "open"), HIGH, None),
    ],
)
def test_drawer_rule_on_the_source(states: tuple[str, str, str], source: str, reason: Reason | None) -> None:
    w = _world(["table", CAB, *(f"{d}({s})" for d, s in zip((LOW, MID, HIGH), states)), "milk"],
               [f"{CAB}(on)table", f"milk(in){source}"])
    assert _move(w, "milk", "table", ON).reason is reason


def test_drawer_order_from_geometry_when_names_do_not_say() -> None:
    from robosr.schema.graph import Geometry, Pose

    geo = {"cab/drawer_a": Geometry(Pose((0, 0.9, 0))), "cab/drawer_b": Geometry(Pose((0, 0.1, 0)))}
    g = from_wire(["table", "cab", "cab/drawer_a(open)", "cab/drawer_b(open)", "milk"], ["cab(on)table", "milk(on)table"],
                  geometry=geo)
    w = World(g)
    assert _move(w, "milk", "cab/drawer_b").reason is Reason.TARGET_DRAWER_BLOCKED  # a is above b
    assert _move(w, "milk", "cab/drawer_a").ok


def test_contents_travel_with_their_box() -> None:
    g = from_wire(["table", "red_box", "blue_box", "red_cube1", "milk"],
                  ["red_box(on)blue_box", "blue_box(on)table", "red_cube1(in)red_box", "milk(on)red_cube1"])
    out = apply_command(g, "move red_box to table")
    assert out.ok
    assert set(out.graph.edges) == {Edge("red_box", "on", "table"), Edge("blue_box", "on", "table"),
                                    Edge("red_cube1", "in", "red_box"), Edge("milk", "on", "red_cube1")}
    # the location edge is updated in place: same order as the input
    assert to_wire(out.graph)[1] == ["red_box(on)table", "blue_box(on)table", "red_cube1(in)red_box",
                                     "milk(on)red_cube1"]


def test_capacities_overflow_to_the_table() -> None:
    g = from_wire(["table", "plate", "red_cube1", "red_cube2", "milk"],
                  ["plate(on)table", "red_cube1(in)plate", "red_cube2(in)milk", "milk(on)table"])
    out = apply_command(g, "move red_cube2 in plate")
    assert out.ok and out.note is Note.OVERFLOW_TO_TABLE and "overflow_to_table" in out.message
    assert Edge("red_cube2", "on", "table") in out.graph.edges
    again = apply_command(out.graph, "move red_cube2 in plate")  # already on the table: valid, no change
    assert again.ok and again.note is Note.OVERFLOW_TO_TABLE and again.graph == out.graph
    assert apply_command(g, "move red_cube2 on plate").note is None  # on is not in: no capacity


def test_drawer_holds_eight() -> None:
    items = [f"red_cube{k}" for k in range(1, 10)]
    g = from_wire(["table", CAB, f"{LOW}(open)", f"{MID}(closed)", f"{HIGH}(closed)", *items],
                  [f"{CAB}(on)table", *(f"{c}(on)table" for c in items)])
    w = World(g)
    s = w.initial
    for c in items[:8]:
        out = w.move(s, w.index[c], w.index[LOW], IN)
        assert out.ok and out.note is None
        s = out.state
    last = w.move(s, w.index[items[8]], w.index[LOW], IN)
    assert last.ok and last.note is Note.OVERFLOW_TO_TABLE and last.state == s


def test_move_in_table_means_on_table() -> None:
    g = from_wire(["table", "red_box", "red_cube1"], ["red_box(on)table", "red_cube1(in)red_box"])
    out = apply_command(g, "move red_cube1 in table")
    assert out.ok and Edge("red_cube1", "on", "table") in out.graph.edges


def test_apply_is_pure() -> None:
    task = CORPUS["stacked_boxes"]
    g = task.graph()
    snapshot = (to_wire(g), tuple(g.nodes), tuple(g.edges))
    w = World(g)
    s = w.initial
    loc, opened = s.loc, s.opened
    out = w.apply(s, Action(0, w.index["yellow_box"], w.index["table"], ON))
    assert out.ok and out.state != s
    assert (s.loc, s.opened) == (loc, opened) and w.initial == s
    res = apply_command(g, "move yellow_box to table")
    assert res.ok and res.graph != g
    assert (to_wire(g), tuple(g.nodes), tuple(g.edges)) == snapshot


def test_apply_command_refusal_and_parse_error() -> None:
    g = CORPUS["stacked_boxes"].graph()
    out = apply_command(g, "move red_cube1 in red_box")
    assert not out.ok and out.graph is g and out.reason is Reason.TARGET_COVERED
    assert out.message == "rule 7: 'blue_box' is on 'red_box'; clear it first"
    with pytest.raises(CommandParseError):
        apply_command(g, "teleport red_cube1")
    hallucinated = apply_command(g, Command.move("purple_cube1", "red_box"))
    assert hallucinated.reason is Reason.UNKNOWN_OBJECT and "'purple_cube1' is not in the scene" in hallucinated.message


def test_lenient_names_resolve_unique_part_suffixes() -> None:
    g = CORPUS["drawer_target"].graph()
    assert apply_command(g, "close drawer_high").reason is Reason.UNKNOWN_OBJECT
    out = apply_command(g, "close drawer_high", lenient=True)
    assert out.ok and out.graph.node(HIGH).state == "closed"
    w = World(g)
    assert w.resolve_name("drawer", lenient=True) is None


def test_spatial_relations_of_moved_objects_are_dropped() -> None:
    g = from_wire(["table", "milk", "ketchup", "red_box"],
                  ["milk(on)table", "ketchup(on)table", "red_box(on)table", "milk(adjacent)ketchup",
                   "red_box(adjacent)ketchup"])
    out = apply_command(g, "move milk in red_box")
    assert Edge("milk", "adjacent", "ketchup") not in out.graph.edges
    assert Edge("red_box", "adjacent", "ketchup") in out.graph.edges


def test_state_of_reordered_graph_and_errors() -> None:
    task = CORPUS["drawer_source"]
    w = task.world()
    g = task.graph()
    shuffled = g.with_nodes(reversed(g.nodes)).with_edges(reversed(g.edges))
    assert w.state_of(shuffled) == w.initial
    with pytest.raises(SceneGraphError, match="different objects"):
        w.state_of(from_wire(["table"], []))
    with pytest.raises(SceneGraphError, match="duplicate node ids"):
        World(from_wire(["table", "milk", "milk"], []))
    with pytest.raises(SceneGraphError, match="unknown node 'ghost'"):
        World(from_wire(["table", "milk"], ["milk(on)ghost"]))


def test_run_time_relations_hand_and_out() -> None:
    g = from_wire(["table", "blue_box", "red_cube1", "milk"],
                  ["blue_box(on)table", "red_cube1(in)hand", "milk(out)table"])
    held = apply_command(g, "move red_cube1 in blue_box")
    assert held.ok and Edge("red_cube1", "in", "blue_box") in held.graph.edges
    fallen = apply_command(g, "move milk to table")  # out is not on: the move is real
    assert fallen.ok and Edge("milk", "on", "table") in fallen.graph.edges
    assert World(g).to_graph(World(g).initial).edges == g.edges


def test_in_something_that_cannot_contain_lands_on_it() -> None:
    """GSR's rules accept ``move X in milk``; the simulator then finds X resting on the milk."""
    from robosr.schema import validate

    w = _world(["table", "red_cube1", "milk"], ["red_cube1(on)table", "milk(on)table"])
    out = _move(w, "red_cube1", "milk")
    assert out.ok
    g = w.to_graph(out.state)
    assert g.location("red_cube1") == Edge("red_cube1", "on", "milk")
    assert validate(g).ok
    # now red_cube1 is on the milk: rule 7 (target covered) fires before rule 11
    assert w.move(out.state, w.index["red_cube1"], w.index["milk"], IN).reason is Reason.TARGET_COVERED
