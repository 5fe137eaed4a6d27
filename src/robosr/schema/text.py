"""Compact, deterministic text rendering of a scene graph for language models.

One line of objects (with ``(open)``/``(closed)`` states, GSR style) and one line
of relations, both in the graph's own order.  Same graph -> same string, always.
The prompt module (:mod:`robosr.prompts`) is the only place that wraps it in
instructions; agents and the data engine both go through it.
"""

from __future__ import annotations

from robosr.schema.graph import SceneGraph
from robosr.schema.wire import node_string


def render_compact(graph: SceneGraph, *, include_parts: bool = False) -> str:
    objects = ", ".join(node_string(n) for n in graph.nodes)
    rels = "; ".join(
        f"{e.subject} {e.relation} {e.object}"
        for e in graph.edges
        if include_parts or e.relation != "part_of"
    )
    return f"Objects: {objects}\nRelations: {rels}"


def render_edges(graph: SceneGraph) -> str:
    """The GSR-bench edge strings, one per line."""
    return "\n".join(str(e) for e in graph.edges if e.relation != "part_of")
