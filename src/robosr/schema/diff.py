"""Scene-graph diffs (ΔSG): added/removed nodes and edges and changed states.

The paper's forward-prediction target is exactly :attr:`SceneDiff.edges_only`
of ``diff(SG_t, apply(SG_t, A_t))``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from robosr.errors import DiffConflictError, SchemaError, VersionError
from robosr.schema.graph import Edge, Node, SceneGraph
from robosr.schema.jsonio import _check_keys, node_from_json, node_to_json

DIFF_FORMAT = "robosr.scene_diff"
DIFF_VERSION = 1


@dataclass(frozen=True, slots=True)
class StateChange:
    node: str
    before: str | None
    after: str | None

    def __str__(self) -> str:
        return f"{self.node}: {self.before} -> {self.after}"


@dataclass(frozen=True, slots=True)
class SceneDiff:
    added_nodes: tuple[Node, ...] = ()
    removed_nodes: tuple[str, ...] = ()
    added_edges: tuple[Edge, ...] = ()
    removed_edges: tuple[Edge, ...] = ()
    state_changes: tuple[StateChange, ...] = ()

    @property
    def empty(self) -> bool:
        return not (self.added_nodes or self.removed_nodes or self.added_edges or self.removed_edges
                    or self.state_changes)

    @property
    def edges_only(self) -> SceneDiff:
        """The edge part (plus state changes, which GSR encodes in node names)."""
        return SceneDiff(added_edges=self.added_edges, removed_edges=self.removed_edges,
                         state_changes=self.state_changes)

    def render(self) -> str:
        """Deterministic text form: ``+ A(rel)B`` / ``- A(rel)B`` / ``~ X: closed -> open``."""
        lines = [f"+ node {n.id}" for n in self.added_nodes]
        lines += [f"- node {n}" for n in self.removed_nodes]
        lines += [f"- {e}" for e in self.removed_edges]
        lines += [f"+ {e}" for e in self.added_edges]
        lines += [f"~ {c}" for c in self.state_changes]
        return "\n".join(lines) if lines else "(no change)"

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "format": DIFF_FORMAT,
            "version": DIFF_VERSION,
            "added_nodes": [node_to_json(n) for n in self.added_nodes],
            "removed_nodes": list(self.removed_nodes),
            "added_edges": [[e.subject, e.relation, e.object] for e in self.added_edges],
            "removed_edges": [[e.subject, e.relation, e.object] for e in self.removed_edges],
            "state_changes": [[c.node, c.before, c.after] for c in self.state_changes],
        }

    def dumps(self) -> str:
        return json.dumps(self.to_json_dict(), ensure_ascii=False)

    @classmethod
    def from_json_dict(cls, doc: Any) -> SceneDiff:
        keys = {"format", "version", "added_nodes", "removed_nodes", "added_edges", "removed_edges",
                "state_changes"}
        d = _check_keys(doc, "$", keys)
        if d["format"] != DIFF_FORMAT:
            raise SchemaError(f"expected format {DIFF_FORMAT!r}, got {d['format']!r}", path="$.format")
        if type(d["version"]) is not int or d["version"] != DIFF_VERSION:  # True == 1 and 1.0 == 1 are not versions
            raise VersionError(f"unsupported version {d['version']!r}", path="$.version")

        def edges(key: str) -> tuple[Edge, ...]:
            out = []
            for i, e in enumerate(d[key]):
                if not isinstance(e, list) or len(e) != 3 or not all(isinstance(x, str) for x in e):
                    raise SchemaError(f"expected [subject, relation, object], got {e!r}", path=f"$.{key}[{i}]")
                out.append(Edge(*e))
            return tuple(out)

        for key in ("added_nodes", "removed_nodes", "added_edges", "removed_edges", "state_changes"):
            if not isinstance(d[key], list):
                raise SchemaError(f"expected a list, got {type(d[key]).__name__}", path=f"$.{key}")
        changes = []
        for i, c in enumerate(d["state_changes"]):
            if (not isinstance(c, list) or len(c) != 3 or not isinstance(c[0], str)
                    or not all(s is None or isinstance(s, str) for s in c[1:])):
                raise SchemaError(f"expected [node, before, after] (states: string or null), got {c!r}",
                                  path=f"$.state_changes[{i}]")
            changes.append(StateChange(c[0], c[1], c[2]))
        for i, x in enumerate(d["removed_nodes"]):
            if not isinstance(x, str):
                raise SchemaError(f"expected a node id string, got {x!r}", path=f"$.removed_nodes[{i}]")
        return cls(
            added_nodes=tuple(node_from_json(n, f"$.added_nodes[{i}]") for i, n in enumerate(d["added_nodes"])),
            removed_nodes=tuple(d["removed_nodes"]),
            added_edges=edges("added_edges"),
            removed_edges=edges("removed_edges"),
            state_changes=tuple(changes),
        )


def diff(before: SceneGraph, after: SceneGraph) -> SceneDiff:
    """What changed from ``before`` to ``after`` (orders follow the graphs' own orders)."""
    after_ids = {n.id for n in after.nodes}
    before_ids = {n.id for n in before.nodes}
    after_edges = set(after.edges)
    before_edges = set(before.edges)
    changes = tuple(
        StateChange(n.id, n.state, a.state)
        for n in before.nodes
        if (a := after.get(n.id)) is not None and a.state != n.state
    )
    return SceneDiff(
        added_nodes=tuple(n for n in after.nodes if n.id not in before_ids),
        removed_nodes=tuple(n.id for n in before.nodes if n.id not in after_ids),
        added_edges=tuple(e for e in after.edges if e not in before_edges),
        removed_edges=tuple(e for e in before.edges if e not in after_edges),
        state_changes=changes,
    )


def apply_diff(graph: SceneGraph, d: SceneDiff) -> SceneGraph:
    """Apply ``d`` to ``graph``; raises :class:`DiffConflictError` when it does not fit."""
    ids = {n.id for n in graph.nodes}
    for node_id in d.removed_nodes:
        if node_id not in ids:
            raise DiffConflictError(f"diff removes node {node_id!r}, which is not in the graph")
    for n in d.added_nodes:
        if n.id in ids and n.id not in d.removed_nodes:
            raise DiffConflictError(f"diff adds node {n.id!r}, which already exists")
    edges = set(graph.edges)
    for e in d.removed_edges:
        if e not in edges:
            raise DiffConflictError(f"diff removes edge {e}, which is not in the graph")
    for e in d.added_edges:
        if e in edges and e not in d.removed_edges:
            raise DiffConflictError(f"diff adds edge {e}, which is already in the graph")
    by_id = {c.node: c for c in d.state_changes}
    removed = set(d.removed_nodes)
    nodes: list[Node] = []
    for n in graph.nodes:
        if n.id in removed:
            continue
        c = by_id.get(n.id)
        if c is not None:
            if n.state != c.before:
                raise DiffConflictError(f"diff expects {n.id!r} to be {c.before!r}, but it is {n.state!r}")
            n = n.with_state(c.after)
        nodes.append(n)
    for node_id in by_id:
        if node_id not in ids:
            raise DiffConflictError(f"diff changes the state of {node_id!r}, which is not in the graph")
    nodes.extend(d.added_nodes)
    drop = set(d.removed_edges)
    new_edges = [e for e in graph.edges if e not in drop] + list(d.added_edges)
    return SceneGraph(tuple(nodes), tuple(new_edges))
