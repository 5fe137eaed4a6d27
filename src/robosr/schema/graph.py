"""The RoBoSR scene graph: typed object nodes and relation edges.

A :class:`SceneGraph` is an immutable value.  Node and edge order is kept
exactly as given so the GSR-bench wire form round-trips byte for byte.
Articulated parts (drawers, lids, doors) are nodes of their own linked to the
parent by a ``part_of`` edge; the wire form encodes that link in the name
(``short_cabinet/drawer_low``).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field, replace

from robosr.errors import SceneGraphError
from robosr.schema.vocab import HAND, TABLE, Affordances

OPEN = "open"
CLOSED = "closed"
STATES = (OPEN, CLOSED)


@dataclass(frozen=True, slots=True)
class Pose:
    """Position (x, y, z) in the scene frame and yaw about the vertical axis (radians)."""

    position: tuple[float, float, float]
    yaw: float = 0.0


@dataclass(frozen=True, slots=True)
class AABB:
    """Axis-aligned bounding box in the scene frame."""

    min: tuple[float, float, float]
    max: tuple[float, float, float]

    def contains_point(self, p: tuple[float, float, float]) -> bool:
        return all(lo <= v <= hi for lo, v, hi in zip(self.min, p, self.max, strict=True))


@dataclass(frozen=True, slots=True)
class Geometry:
    pose: Pose | None = None
    aabb: AABB | None = None


@dataclass(frozen=True, slots=True)
class Node:
    """An object (or an articulated part) in the scene.

    ``attributes`` is a sorted tuple of ``(key, value)`` pairs so nodes stay
    hashable; use :meth:`attr` to read one.  ``state`` is ``"open"`` /
    ``"closed"`` for openable objects and ``None`` otherwise.
    """

    id: str
    category: str
    attributes: tuple[tuple[str, str], ...] = ()
    state: str | None = None
    affordances: Affordances = field(default_factory=Affordances)
    geometry: Geometry | None = None

    def attr(self, key: str, default: str | None = None) -> str | None:
        for k, v in self.attributes:
            if k == key:
                return v
        return default

    @property
    def colours(self) -> tuple[str, ...]:
        value = self.attr("colour")
        return tuple(value.split("+")) if value else ()

    @property
    def is_open(self) -> bool:
        return self.state == OPEN

    def with_state(self, state: str | None) -> Node:
        return replace(self, state=state)


def make_attributes(mapping: Mapping[str, str]) -> tuple[tuple[str, str], ...]:
    return tuple(sorted((str(k), str(v)) for k, v in mapping.items()))


@dataclass(frozen=True, slots=True, order=True)
class Edge:
    """``subject (relation) object``, e.g. ``red_cube1 (in) blue_box``."""

    subject: str
    relation: str
    object: str

    def __str__(self) -> str:
        return f"{self.subject}({self.relation}){self.object}"


@dataclass(frozen=True, slots=True)
class SceneGraph:
    nodes: tuple[Node, ...]
    edges: tuple[Edge, ...]
    _index: Mapping[str, Node] = field(init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        if not isinstance(self.nodes, tuple):
            object.__setattr__(self, "nodes", tuple(self.nodes))
        if not isinstance(self.edges, tuple):
            object.__setattr__(self, "edges", tuple(self.edges))
        # Last definition wins in the index; validation reports duplicates.
        object.__setattr__(self, "_index", {n.id: n for n in self.nodes})

    # -- lookup -------------------------------------------------------------
    def __contains__(self, node_id: object) -> bool:
        return node_id in self._index

    def __iter__(self) -> Iterator[Node]:
        return iter(self.nodes)

    def __len__(self) -> int:
        return len(self.nodes)

    def node(self, node_id: str) -> Node:
        try:
            return self._index[node_id]
        except KeyError:
            raise SceneGraphError(
                f"no node {node_id!r} in the scene graph (has {len(self.nodes)} nodes)"
            ) from None

    def get(self, node_id: str) -> Node | None:
        return self._index.get(node_id)

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(n.id for n in self.nodes)

    def edges_from(self, subject: str, relation: str | None = None) -> tuple[Edge, ...]:
        return tuple(
            e for e in self.edges if e.subject == subject and (relation is None or e.relation == relation)
        )

    def edges_to(self, obj: str, relation: str | None = None) -> tuple[Edge, ...]:
        return tuple(e for e in self.edges if e.object == obj and (relation is None or e.relation == relation))

    def location(self, subject: str) -> Edge | None:
        """The first ``on``/``in``/``out`` edge of ``subject`` (its support or container)."""
        for e in self.edges:
            if e.subject == subject and e.relation in ("on", "in", "out"):
                return e
        return None

    def parent_of(self, part: str) -> str | None:
        for e in self.edges:
            if e.subject == part and e.relation == "part_of":
                return e.object
        return None

    def parts_of(self, obj: str) -> tuple[str, ...]:
        return tuple(e.subject for e in self.edges if e.object == obj and e.relation == "part_of")

    # -- functional updates ---------------------------------------------------
    def with_nodes(self, nodes: Iterable[Node]) -> SceneGraph:
        return SceneGraph(tuple(nodes), self.edges)

    def with_edges(self, edges: Iterable[Edge]) -> SceneGraph:
        return SceneGraph(self.nodes, tuple(edges))

    def with_state(self, node_id: str, state: str | None) -> SceneGraph:
        self.node(node_id)
        return SceneGraph(tuple(n.with_state(state) if n.id == node_id else n for n in self.nodes), self.edges)

    def without_nodes(self, ids: Iterable[str]) -> SceneGraph:
        drop = set(ids)
        return SceneGraph(
            tuple(n for n in self.nodes if n.id not in drop),
            tuple(e for e in self.edges if e.subject not in drop and e.object not in drop),
        )

    def renamed(self, mapping: Mapping[str, str]) -> SceneGraph:
        """Consistently rename nodes (and every edge that mentions them)."""
        m = dict(mapping)
        return SceneGraph(
            tuple(replace(n, id=m.get(n.id, n.id)) for n in self.nodes),
            tuple(Edge(m.get(e.subject, e.subject), e.relation, m.get(e.object, e.object)) for e in self.edges),
        )


PSEUDO_NODES = frozenset({HAND})
"""Names an edge may mention without a node: the robot's hand."""

__all__ = [
    "AABB",
    "CLOSED",
    "OPEN",
    "PSEUDO_NODES",
    "STATES",
    "TABLE",
    "Edge",
    "Geometry",
    "Node",
    "Pose",
    "SceneGraph",
    "make_attributes",
]
