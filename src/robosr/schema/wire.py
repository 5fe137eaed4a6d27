"""GSR-bench wire format: node strings ``name(state)`` and edge strings ``A(rel)B``.

Reading then writing gives back the exact same ``nodes``/``edges`` lists: node
and edge order are kept, and the ``part_of`` edges the reader derives from
``parent/part`` names are implicit again on the way out.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from typing import Any

from robosr.errors import WireFormatError
from robosr.schema.graph import STATES, Edge, Geometry, Node, SceneGraph, make_attributes
from robosr.schema.vocab import DEFAULT_CATEGORIES, CategoryVocabulary

_NODE = re.compile(r"(?P<name>[^()\s]+)(?:\((?P<state>[a-z_]+)\))?")
_EDGE = re.compile(r"(?P<s>[^()\s]+)\((?P<rel>[a-z_]+)\)(?P<o>[^()\s]+)")


def parse_node_string(text: str) -> tuple[str, str | None]:
    """``'blue_lid_box(closed)'`` -> ``('blue_lid_box', 'closed')``."""
    if not isinstance(text, str):
        raise WireFormatError(f"node entry {text!r} must be a string like 'red_box' or 'blue_lid_box(open)'")
    m = _NODE.fullmatch(text)  # not match(): '$' would accept (and drop) a trailing newline
    if not m:
        raise WireFormatError(f"node string {text!r} is not 'name' or 'name(open|closed)'")
    state = m["state"]
    if state is not None and state not in STATES:
        raise WireFormatError(f"node string {text!r} has state {state!r}; expected one of {list(STATES)}")
    return m["name"], state


def parse_edge_string(text: str) -> Edge:
    """``'red_cube1(in)blue_box'`` -> ``Edge('red_cube1', 'in', 'blue_box')``."""
    if not isinstance(text, str):
        raise WireFormatError(f"edge entry {text!r} must be a string like 'red_cube1(in)blue_box'")
    m = _EDGE.fullmatch(text)
    if not m:
        raise WireFormatError(f"edge string {text!r} is not 'A(relation)B' without spaces")
    return Edge(m["s"], m["rel"], m["o"])


def node_string(node: Node) -> str:
    return f"{node.id}({node.state})" if node.state is not None else node.id


def make_node(
    name: str,
    state: str | None = None,
    *,
    categories: CategoryVocabulary = DEFAULT_CATEGORIES,
    geometry: Geometry | None = None,
    extra_attributes: Mapping[str, str] | None = None,
) -> Node:
    """A typed node from a GSR-bench name, with category, colour and affordances inferred."""
    info = categories.infer(name)
    attrs: dict[str, str] = {"family": info.family}
    if info.colours:
        attrs["colour"] = "+".join(info.colours)
    attrs.update(extra_attributes or {})
    return Node(
        id=name,
        category=info.category,
        attributes=make_attributes(attrs),
        state=state,
        affordances=categories.defaults(info.category),
        geometry=geometry,
    )


def from_wire(
    nodes: Sequence[str],
    edges: Sequence[str],
    *,
    categories: CategoryVocabulary = DEFAULT_CATEGORIES,
    geometry: Mapping[str, Geometry] | None = None,
) -> SceneGraph:
    """Build a typed scene graph from GSR-bench node and edge strings."""
    if isinstance(nodes, str) or not isinstance(nodes, Sequence):
        raise WireFormatError(f"'nodes' must be a list of strings, got {type(nodes).__name__}")
    if isinstance(edges, str) or not isinstance(edges, Sequence):
        raise WireFormatError(f"'edges' must be a list of strings, got {type(edges).__name__}")
    geometry = geometry or {}
    built: list[Node] = []
    for i, text in enumerate(nodes):
        try:
            name, state = parse_node_string(text)
        except WireFormatError as exc:
            raise WireFormatError(f"nodes[{i}]: {exc}") from None
        built.append(make_node(name, state, categories=categories, geometry=geometry.get(name)))
    parsed: list[Edge] = []
    for i, text in enumerate(edges):
        try:
            parsed.append(parse_edge_string(text))
        except WireFormatError as exc:
            raise WireFormatError(f"edges[{i}]: {exc}") from None
    ids = {n.id for n in built}
    derived = [Edge(n.id, "part_of", n.id.rsplit("/", 1)[0]) for n in built if "/" in n.id]
    derived = [e for e in derived if e.object in ids and e not in parsed]
    return SceneGraph(tuple(built), tuple(parsed) + tuple(derived))


def _implicit(edge: Edge) -> bool:
    return edge.relation == "part_of" and edge.subject.rsplit("/", 1)[0] == edge.object


def to_wire(graph: SceneGraph) -> tuple[list[str], list[str]]:
    """GSR-bench ``(nodes, edges)`` string lists; ``part_of`` implied by names is left out."""
    nodes = [node_string(n) for n in graph.nodes]
    edges = [str(e) for e in graph.edges if not _implicit(e)]
    return nodes, edges


def to_wire_json(graph: SceneGraph, timestamp: int | None = None) -> str:
    """The ``/scene_graph`` topic payload (compact JSON)."""
    nodes, edges = to_wire(graph)
    doc: dict[str, Any] = {}
    if timestamp is not None:
        doc["timestamp"] = timestamp
    doc["nodes"] = nodes
    doc["edges"] = edges
    return json.dumps(doc, ensure_ascii=False)


def from_wire_doc(doc: Mapping[str, Any], *, categories: CategoryVocabulary = DEFAULT_CATEGORIES) -> SceneGraph:
    """Read ``{"timestamp"?, "nodes": [...], "edges": [...]}`` (unknown keys rejected)."""
    if not isinstance(doc, Mapping):
        raise WireFormatError(f"wire scene graph must be a JSON object, got {type(doc).__name__}")
    unknown = set(doc) - {"timestamp", "nodes", "edges"}
    if unknown:
        raise WireFormatError(f"wire scene graph has unknown keys {sorted(unknown)}; expected nodes, edges, timestamp")
    for key in ("nodes", "edges"):
        if key not in doc:
            raise WireFormatError(f"wire scene graph is missing {key!r}")
    return from_wire(doc["nodes"], doc["edges"], categories=categories)
