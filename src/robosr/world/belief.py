"""A belief graph: what was last seen of every object, merged frame by frame.

Perception sees only what is visible: an object inside a closed lid box or drawer, or behind
another, drops out of the frame.  :class:`Belief` keeps each object's last observed location until a
frame contradicts it (the object is seen somewhere else), keeps part states that the frame marks
unseen (node attribute :data:`UNSEEN`), takes everything observed in the frame as it is, and keeps
spatial relations only among objects seen in the frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from robosr.schema.graph import Edge, Node, SceneGraph
from robosr.schema.vocab import DEFAULT_RELATIONS, TABLE, RelationKind

UNSEEN = "unseen"
"""Node attribute ``unseen=true``: the node's state in this frame is a default, not an observation."""


def _is_location(e: Edge) -> bool:
    spec = DEFAULT_RELATIONS.get(e.relation)
    return spec is not None and spec.kind is RelationKind.LOCATION


@dataclass
class Belief:
    nodes: dict[str, Node] = field(default_factory=dict)  # insertion order = first seen
    location: dict[str, Edge] = field(default_factory=dict)
    structural: dict[tuple[str, str, str], Edge] = field(default_factory=dict)
    spatial: tuple[Edge, ...] = ()
    frames: int = 0

    def update(self, frame: SceneGraph) -> SceneGraph:
        """Merge one perceived frame and return the belief graph."""
        self.frames += 1
        for n in frame.nodes:
            old = self.nodes.get(n.id)
            if n.attr(UNSEEN) == "true" and old is not None:
                continue  # keep the last observed state
            self.nodes[n.id] = n
        seen = set(frame.ids)
        spatial = []
        for e in frame.edges:
            if _is_location(e):
                self.location[e.subject] = e
            elif e.relation == "part_of":
                self.structural[(e.subject, e.relation, e.object)] = e
            else:
                spatial.append(e)
        self.spatial = tuple(e for e in spatial if e.subject in seen and e.object in seen)
        return self.graph()

    def graph(self) -> SceneGraph:
        ids = set(self.nodes) | {TABLE}
        loc = [e for n, e in self.location.items() if n in ids and (e.object in ids or e.object == "hand"
                                                                     or e.object.split("/")[0] in ids)]
        return SceneGraph(tuple(self.nodes.values()), tuple(loc) + self.spatial + tuple(self.structural.values()))


__all__ = ["UNSEEN", "Belief"]
