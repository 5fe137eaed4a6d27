"""GSR-bench wire format: lossless round trips and precise parse errors."""

from __future__ import annotations

import json

import pytest

from robosr.errors import WireFormatError
from robosr.schema.graph import Edge
from robosr.schema.wire import (
    from_wire,
    from_wire_doc,
    make_node,
    parse_edge_string,
    parse_node_string,
    to_wire,
    to_wire_json,
)
from robosr.tasks.gsr.configs import load_configs, sample_configs_path
from tests.corpus import CORPUS

CONFIGS = load_configs(sample_configs_path())


@pytest.mark.parametrize("cfg", CONFIGS, ids=lambda c: str(c.number))
def test_every_sample_config_round_trips_byte_for_byte(cfg) -> None:  # type: ignore[no-untyped-def]
    nodes, edges = list(cfg.nodes), list(cfg.edges)
    assert to_wire(from_wire(nodes, edges)) == (nodes, edges)
    # and as the /scene_graph payload
    payload = to_wire_json(from_wire(nodes, edges), timestamp=1234)
    assert json.loads(payload) == {"timestamp": 1234, "nodes": nodes, "edges": edges}
    assert to_wire(from_wire_doc(json.loads(payload))) == (nodes, edges)


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_corpus_round_trips(name: str) -> None:
    t = CORPUS[name]
    assert to_wire(t.graph()) == (list(t.nodes), list(t.edges))


def test_drawers_become_parts_of_the_cabinet() -> None:
    g = from_wire(["table", "short_cabinet", "short_cabinet/drawer_low(open)"], ["short_cabinet(on)table"])
    assert Edge("short_cabinet/drawer_low", "part_of", "short_cabinet") in g.edges
    drawer = g.node("short_cabinet/drawer_low")
    assert (drawer.category, drawer.state, drawer.affordances.openable) == ("drawer", "open", True)
    assert g.parts_of("short_cabinet") == ("short_cabinet/drawer_low",)
    assert to_wire(g) == (["table", "short_cabinet", "short_cabinet/drawer_low(open)"], ["short_cabinet(on)table"])


@pytest.mark.parametrize(
    ("name", "category", "colours", "family"),
    [
        ("red_cube3", "cube", ("red",), "red_cube"),
        ("yellow_mug12", "mug", ("yellow",), "yellow_mug"),
        ("blue_box", "box", ("blue",), "blue_box"),
        ("blue_lid_box", "lid_box", ("blue",), "blue_lid_box"),
        ("white_yellow_mug", "mug", ("white", "yellow"), "white_yellow_mug"),
        ("red_coffee_mug", "mug", ("red",), "red_coffee_mug"),
        ("porcelain_mug", "mug", ("white",), "porcelain_mug"),
        ("milk", "item", (), "milk"),
        ("plate", "plate", (), "plate"),
        ("table", "table", (), "table"),
    ],
)
def test_make_node_infers_category_colour_family(name: str, category: str, colours: tuple[str, ...],
                                                 family: str) -> None:
    n = make_node(name)
    assert (n.category, n.colours, n.attr("family")) == (category, colours, family)


@pytest.mark.parametrize(
    ("text", "expected"),
    [("red_box", ("red_box", None)), ("blue_lid_box(closed)", ("blue_lid_box", "closed")),
     ("short_cabinet/drawer_low(open)", ("short_cabinet/drawer_low", "open"))],
)
def test_parse_node_string(text: str, expected: tuple[str, str | None]) -> None:
    assert parse_node_string(text) == expected


@pytest.mark.parametrize(
    ("text", "fragment"),
    [("", "is not 'name'"), ("red box", "is not 'name'"), ("box(open", "is not 'name'"),
     ("box(ajar)", "has state 'ajar'"), ("a(open)(closed)", "is not 'name'")],
)
def test_bad_node_strings(text: str, fragment: str) -> None:
    with pytest.raises(WireFormatError, match=None) as info:
        parse_node_string(text)
    assert fragment in str(info.value) and repr(text) in str(info.value)


def test_bad_node_entry_type() -> None:
    with pytest.raises(WireFormatError, match="must be a string"):
        parse_node_string(3)  # type: ignore[arg-type]


def test_parse_edge_string() -> None:
    assert parse_edge_string("red_cube1(in)blue_box") == Edge("red_cube1", "in", "blue_box")
    assert parse_edge_string("milk(in)short_cabinet/drawer_low") == Edge("milk", "in", "short_cabinet/drawer_low")


@pytest.mark.parametrize("text", ["red_cube1 (in) blue_box", "red_cube1(in)", "(in)blue_box", "red_cube1-in-box",
                                  "a(IN)b", "a(in)b(open)"])
def test_bad_edge_strings(text: str) -> None:
    with pytest.raises(WireFormatError) as info:
        parse_edge_string(text)
    assert repr(text) in str(info.value)


def test_from_wire_errors_name_the_position() -> None:
    with pytest.raises(WireFormatError, match=r"nodes\[1\]: node string 'bad box'"):
        from_wire(["table", "bad box"], [])
    with pytest.raises(WireFormatError, match=r"edges\[0\]: edge string 'x\(on\)'"):
        from_wire(["table"], ["x(on)"])
    with pytest.raises(WireFormatError, match="'nodes' must be a list"):
        from_wire("table", [])  # type: ignore[arg-type]
    with pytest.raises(WireFormatError, match="'edges' must be a list"):
        from_wire(["table"], None)  # type: ignore[arg-type]


def test_wire_doc_is_strict() -> None:
    with pytest.raises(WireFormatError, match=r"unknown keys \['colour'\]"):
        from_wire_doc({"nodes": [], "edges": [], "colour": "red"})
    with pytest.raises(WireFormatError, match="missing 'edges'"):
        from_wire_doc({"nodes": []})
    with pytest.raises(WireFormatError, match="must be a JSON object"):
        from_wire_doc([])  # type: ignore[arg-type]
