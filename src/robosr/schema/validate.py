"""Scene-graph validation that reports *every* problem, each naming its object."""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from collections.abc import Iterator
from dataclasses import dataclass
from enum import StrEnum

from robosr.errors import SceneGraphInvalid
from robosr.schema.graph import PSEUDO_NODES, STATES, Node, SceneGraph
from robosr.schema.vocab import DEFAULT_RELATIONS, RelationKind, RelationVocabulary
from robosr.textio import unsafe_character


class ProblemCode(StrEnum):
    DUPLICATE_NODE = "duplicate_node"
    EMPTY_ID = "empty_id"
    UNKNOWN_NODE = "unknown_node"
    UNKNOWN_RELATION = "unknown_relation"
    SELF_EDGE = "self_edge"
    DUPLICATE_EDGE = "duplicate_edge"
    MULTIPLE_LOCATIONS = "multiple_locations"
    LOCATION_CYCLE = "location_cycle"
    NOT_A_CONTAINER = "not_a_container"
    INVALID_STATE = "invalid_state"
    STATE_NOT_ALLOWED = "state_not_allowed"
    MISSING_STATE = "missing_state"
    MULTIPLE_PARENTS = "multiple_parents"
    PART_CYCLE = "part_cycle"
    OVER_CAPACITY = "over_capacity"
    UNSAFE_ID = "unsafe_id"
    NON_FINITE_GEOMETRY = "non_finite_geometry"


@dataclass(frozen=True, slots=True)
class Problem:
    code: ProblemCode
    subject: str
    message: str

    def __str__(self) -> str:
        return f"[{self.code.value}] {self.subject}: {self.message}"


@dataclass(frozen=True, slots=True)
class ValidationReport:
    problems: tuple[Problem, ...]

    @property
    def ok(self) -> bool:
        return not self.problems

    def raise_if_invalid(self) -> None:
        if self.problems:
            raise SceneGraphInvalid(list(self.problems))


def validate(graph: SceneGraph, relations: RelationVocabulary = DEFAULT_RELATIONS) -> ValidationReport:
    """Check ``graph`` and return every problem found (empty report when valid)."""
    problems: list[Problem] = []
    add = problems.append

    counts = Counter(n.id for n in graph.nodes)
    for node_id, k in counts.items():
        if k > 1:
            add(Problem(ProblemCode.DUPLICATE_NODE, node_id, f"node id defined {k} times; ids must be unique"))
    for n in graph.nodes:
        if not n.id or n.id != n.id.strip():
            add(Problem(ProblemCode.EMPTY_ID, repr(n.id), "node id must be non-empty without surrounding spaces"))
        elif (bad := unsafe_character(n.id)) is not None:
            add(Problem(ProblemCode.UNSAFE_ID, repr(n.id), f"node id contains {bad}; control, line-break and "
                        "bidirectional-override characters make an id print as another one"))
        for where, values in _geometry_values(n):
            if not all(math.isfinite(v) for v in values):
                add(Problem(ProblemCode.NON_FINITE_GEOMETRY, n.id, f"{where} {tuple(values)} is not finite"))
        if n.state is not None and n.state not in STATES:
            add(Problem(ProblemCode.INVALID_STATE, n.id, f"state {n.state!r} is not one of {list(STATES)}"))
        elif n.state is not None and not n.affordances.openable:
            add(Problem(ProblemCode.STATE_NOT_ALLOWED, n.id,
                        f"has state {n.state!r} but a {n.category!r} is not openable"))
        elif n.state is None and n.affordances.openable:
            add(Problem(ProblemCode.MISSING_STATE, n.id, f"a {n.category!r} is openable but has no open/closed state"))

    known = set(counts) | PSEUDO_NODES
    seen_edges: Counter[tuple[str, str, str]] = Counter()
    locations: dict[str, list[str]] = defaultdict(list)
    parents: dict[str, list[str]] = defaultdict(list)
    contents: Counter[str] = Counter()
    for e in graph.edges:
        key = (e.subject, e.relation, e.object)
        seen_edges[key] += 1
        if seen_edges[key] == 2:
            add(Problem(ProblemCode.DUPLICATE_EDGE, e.subject, f"edge {e} appears more than once"))
        for end, role in ((e.subject, "subject"), (e.object, "object")):
            if end not in known:
                add(Problem(ProblemCode.UNKNOWN_NODE, end, f"edge {e} names unknown {role} {end!r}"))
        spec = relations.get(e.relation)
        if spec is None:
            add(Problem(ProblemCode.UNKNOWN_RELATION, e.subject,
                        f"edge {e} uses unknown relation {e.relation!r}; known: {list(relations.names())}"))
            continue
        if e.subject == e.object:
            add(Problem(ProblemCode.SELF_EDGE, e.subject, f"edge {e} relates an object to itself"))
            continue
        if spec.kind is RelationKind.LOCATION:
            locations[e.subject].append(str(e))
        elif spec.kind is RelationKind.STRUCTURAL:
            parents[e.subject].append(e.object)
        if spec.containment:
            contents[e.object] += 1
            target = graph.get(e.object)
            if target is not None and not target.affordances.container:
                add(Problem(ProblemCode.NOT_A_CONTAINER, e.subject,
                            f"edge {e}: {e.object!r} is a {target.category!r}, which cannot contain objects"))

    for subject, edges in locations.items():
        if len(edges) > 1:
            add(Problem(ProblemCode.MULTIPLE_LOCATIONS, subject,
                        f"is in/on several places at once ({', '.join(edges)}); an object has one support or container"))
    for subject, ps in parents.items():
        if len(ps) > 1:
            add(Problem(ProblemCode.MULTIPLE_PARENTS, subject, f"is part of several objects ({', '.join(ps)})"))
    for node_id, k in contents.items():
        node = graph.get(node_id)
        if node is not None and node.affordances.capacity is not None and k > node.affordances.capacity:
            add(Problem(ProblemCode.OVER_CAPACITY, node_id,
                        f"contains {k} objects but holds at most {node.affordances.capacity}"))

    loc_parent = {
        e.subject: e.object
        for e in graph.edges
        if (spec := relations.get(e.relation)) is not None and spec.kind is RelationKind.LOCATION
    }
    for cycle in _cycles(loc_parent):
        add(Problem(ProblemCode.LOCATION_CYCLE, cycle[0],
                    "support/containment cycle: " + " -> ".join(cycle + [cycle[0]])))
    part_parent = {s: ps[0] for s, ps in parents.items()}
    for cycle in _cycles(part_parent):
        add(Problem(ProblemCode.PART_CYCLE, cycle[0], "part_of cycle: " + " -> ".join(cycle + [cycle[0]])))
    return ValidationReport(tuple(problems))


def _geometry_values(n: Node) -> Iterator[tuple[str, tuple[float, ...]]]:
    g = n.geometry
    if g is not None and g.pose is not None:
        yield "geometry.pose.position", tuple(g.pose.position)
        yield "geometry.pose.yaw", (g.pose.yaw,)
    if g is not None and g.aabb is not None:
        yield "geometry.aabb.min", tuple(g.aabb.min)
        yield "geometry.aabb.max", tuple(g.aabb.max)
    for k in n.affordances.keypoints:
        yield f"affordances.keypoints.{k.name}", tuple(k.position)


def _cycles(parent: dict[str, str]) -> list[list[str]]:
    """Each cycle of a functional graph once, starting at its smallest member."""
    state: dict[str, int] = {}
    found: list[list[str]] = []
    for start in parent:
        path: list[str] = []
        node: str | None = start
        while node is not None and node in parent and state.get(node, 0) == 0:
            state[node] = 1
            path.append(node)
            node = parent[node]
        if node is not None and state.get(node) == 1 and node in path:
            cyc = path[path.index(node):]
            i = cyc.index(min(cyc))
            found.append(cyc[i:] + cyc[:i])
        for p in path:
            state[p] = 2
    return found
