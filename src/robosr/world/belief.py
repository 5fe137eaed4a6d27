"""A belief graph: what was last seen of every object, merged frame by frame.

Perception sees only what is visible: an object inside a closed lid box or drawer, or behind
another, drops out of the frame.  :class:`Belief` keeps each object's last observed location until a
frame contradicts it (the object is seen somewhere else), keeps part states that the frame marks
unseen (node attribute :data:`UNSEEN`), takes everything observed in the frame as it is, and keeps
spatial relations only among objects seen in the frame.  :meth:`Belief.predict` applies what a
command is known to have done before the next frame arrives (prediction, then correction); with
``confirm`` > 1 a location that contradicts the belief must be seen in that many updates in a row.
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


def vote(frames: list[SceneGraph]) -> SceneGraph:
    """One graph from several frames of the same scene: the objects seen in more than half of them,
    each with its most frequent location edge and state (ties: the latest frame), and the spatial
    edges seen in more than half — sensor noise that flips a relation in one frame is outvoted."""
    if len(frames) == 1:
        return frames[0]
    from collections import Counter

    need = len(frames) / 2
    seen = Counter(n for g in frames for n in g.ids)
    nodes: dict[str, Node] = {}
    states: dict[str, Counter[str | None]] = {}
    locs: dict[str, Counter[Edge]] = {}
    others: Counter[Edge] = Counter()
    for g in frames:
        for n in g.nodes:
            nodes[n.id] = n
            if n.attr(UNSEEN) != "true":
                states.setdefault(n.id, Counter())[n.state] += 1
        for e in g.edges:
            if _is_location(e):
                locs.setdefault(e.subject, Counter())[e] += 1
            else:
                others[e] += 1
    keep = [nodes[i] for i in nodes if seen[i] > need]
    out_nodes = []
    for n in keep:
        c = states.get(n.id)
        out_nodes.append(n.with_state(max(c, key=lambda s: c[s])) if c and n.state is not None else n)
    ids = {n.id for n in keep}
    loc = [max(locs[i], key=lambda e: locs[i][e]) for i in ids if i in locs]
    rest = [e for e, k in others.items() if k > need or e.relation == "part_of"]
    rest = [e for e in rest if e.subject in ids and (e.object in ids or e.object == TABLE)]
    order = {n.id: k for k, n in enumerate(out_nodes)}
    loc.sort(key=lambda e: order.get(e.subject, 0))
    return SceneGraph(tuple(out_nodes), tuple(loc) + tuple(dict.fromkeys(rest)))


@dataclass
class Belief:
    nodes: dict[str, Node] = field(default_factory=dict)  # insertion order = first seen
    location: dict[str, Edge] = field(default_factory=dict)
    structural: dict[tuple[str, str, str], Edge] = field(default_factory=dict)
    spatial: tuple[Edge, ...] = ()
    frames: int = 0
    confirm: int = 1  # updates in a row a changed location must be seen in before it is believed
    pending: dict[str, tuple[Edge, int]] = field(default_factory=dict)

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
                self._locate(e)
            elif e.relation == "part_of":
                self.structural[(e.subject, e.relation, e.object)] = e
            else:
                spatial.append(e)
        self.spatial = tuple(e for e in spatial if e.subject in seen and e.object in seen)
        return self.graph()

    def _locate(self, e: Edge) -> None:
        old = self.location.get(e.subject)
        if old is None or old == e or self.confirm <= 1:
            self.location[e.subject] = e
            self.pending.pop(e.subject, None)
            return
        seen, n = self.pending.get(e.subject, (e, 0))
        n = n + 1 if seen == e else 1
        if n >= self.confirm:
            self.location[e.subject] = e
            self.pending.pop(e.subject, None)
        else:
            self.pending[e.subject] = (e, n)

    def predict(self, graph: SceneGraph) -> None:
        """The motion-model step: take ``graph`` (the belief after an executed command, as the world
        model predicts it) as the belief before the next frame is merged."""
        self.nodes = {n.id: n for n in graph.nodes}
        self.location = {e.subject: e for e in graph.edges if _is_location(e)}

    def graph(self) -> SceneGraph:
        ids = set(self.nodes) | {TABLE}
        loc = [e for n, e in self.location.items() if n in ids and (e.object in ids or e.object == "hand"
                                                                     or e.object.split("/")[0] in ids)]
        return SceneGraph(tuple(self.nodes.values()), tuple(loc) + self.spatial + tuple(self.structural.values()))


__all__ = ["UNSEEN", "Belief", "vote"]
