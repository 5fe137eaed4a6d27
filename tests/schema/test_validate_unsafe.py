"""validate() rejects non-finite geometry and ids that print as something else; wire strings match whole."""

from __future__ import annotations

import math

import pytest

from robosr.errors import WireFormatError
from robosr.schema.graph import AABB, Edge, Geometry, Node, Pose, SceneGraph
from robosr.schema.validate import ProblemCode, validate
from robosr.schema.wire import from_wire, parse_edge_string, parse_node_string


def _graph(node: Node) -> SceneGraph:
    return SceneGraph((Node("table", "table"), node), (Edge(node.id, "on", "table"),))


@pytest.mark.parametrize("geometry", [
    Geometry(Pose((math.nan, 0.0, 0.0))), Geometry(Pose((0.0, math.inf, 0.0))), Geometry(Pose((0.0, 0.0, 0.0), -math.inf)),
    Geometry(aabb=AABB((0.0, 0.0, 0.0), (1.0, math.nan, 1.0))),
])
def test_non_finite_geometry(geometry: Geometry) -> None:
    (p,) = validate(_graph(Node("red_cube1", "cube", geometry=geometry))).problems
    assert p.code is ProblemCode.NON_FINITE_GEOMETRY and p.subject == "red_cube1" and "not finite" in p.message


@pytest.mark.parametrize(("node_id", "shown"), [("red\x00cube", "U+0000"), ("red\ncube", "U+000A"),
                                                 ("red\u202ecube", "U+202E"), ("red\u2066cube", "U+2066")])
def test_unsafe_ids(node_id: str, shown: str) -> None:
    codes = {p.code for p in validate(_graph(Node(node_id, "cube"))).problems}
    assert codes == {ProblemCode.UNSAFE_ID}
    assert shown in str(validate(_graph(Node(node_id, "cube"))).problems[0])


def test_finite_graph_with_plain_ids_is_valid() -> None:
    assert validate(_graph(Node("配置_cube", "cube", geometry=Geometry(Pose((1.0, 2.0, 3.0), 0.5))))).ok


@pytest.mark.parametrize("text", ["red_cube1\n", "red_cube1(open)\n"])
def test_wire_node_with_trailing_newline_is_refused(text: str) -> None:
    with pytest.raises(WireFormatError):
        parse_node_string(text)


def test_wire_edge_with_trailing_newline_is_refused() -> None:
    with pytest.raises(WireFormatError):
        parse_edge_string("red_cube1(on)table\n")
    with pytest.raises(WireFormatError, match=r"nodes\[1\]"):
        from_wire(["table", "red_cube1\n"], ["red_cube1(on)table"])
