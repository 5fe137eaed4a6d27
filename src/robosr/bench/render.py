"""Fast observation rendering: the graph and GSR wire form of a world state, per step.

:meth:`World.to_graph` re-derives everything from the base graph on each call
(~25 µs on GSR scenes), which alone would use half the runner's per-step
budget.  :class:`StateRenderer` precomputes, once per episode, the edge
template of :meth:`World.to_graph` (which base edges are location edges to
update, which spatial edges go stale when objects move, which are kept, which
location edges are appended) and caches the per-(object, location) edges and
per-open-mask node tuples, so a step costs a few dictionary look-ups.  The
result equals ``World.to_graph(state)`` exactly (same nodes, same edges, same
order); ``tests/bench/test_render.py`` checks that on random walks.
"""

from __future__ import annotations

from robosr.schema.graph import CLOSED, OPEN, Edge, Node, SceneGraph
from robosr.schema.vocab import DEFAULT_RELATIONS, HAND, RelationKind
from robosr.schema.wire import node_string
from robosr.world.model import REL_NAMES, State, World

_LOC, _SPATIAL, _STATIC = 0, 1, 2


class StateRenderer:
    __slots__ = ("_edge_cache", "_node_cache", "_spatial", "_tail", "_template", "world")

    def __init__(self, world: World) -> None:
        self.world = world
        template: list[tuple[int, int, Edge | None, int, int, bool]] = []
        placed: set[int] = set()
        base_loc = world._base_loc_edges
        index = world.index
        spatial = False
        for e in world.base.edges:
            k = index.get(e.subject)
            spec = DEFAULT_RELATIONS.get(e.relation)
            if k is not None and spec is not None and spec.kind is RelationKind.LOCATION:
                if base_loc[k] is e and k not in placed:
                    template.append((_LOC, k, None, -1, -1, False))
                    placed.add(k)
                continue
            implicit = e.relation == "part_of" and e.subject.rsplit("/", 1)[0] == e.object
            if spec is not None and spec.kind is RelationKind.SPATIAL:
                spatial = True
                template.append((_SPATIAL, -1, e, index.get(e.subject, -1), index.get(e.object, -1), implicit))
            else:
                template.append((_STATIC, -1, e, -1, -1, implicit))
        self._template = tuple(template)
        self._tail = tuple(i for i in range(world.n) if i not in placed)
        self._spatial = spatial
        self._edge_cache: dict[int, tuple[Edge, str]] = {}
        self._node_cache: dict[int, tuple[tuple[Node, ...], tuple[str, ...]]] = {}

    def _loc_edge(self, i: int, code: int) -> tuple[Edge, str]:
        key = code * (self.world.n + 1) + i
        hit = self._edge_cache.get(key)
        if hit is None:
            w = self.world
            p = code >> 2
            e = Edge(w.names[i], REL_NAMES[code & 3], HAND if p == w.n else w.names[p])
            hit = self._edge_cache[key] = (e, str(e))
        return hit

    def _moved(self, state: State) -> set[int]:
        base = self.world.initial.loc
        loc = state.loc
        moved = {i for i in range(self.world.n) if loc[i] != base[i]}
        changed = bool(moved)
        while changed:
            changed = False
            for i in range(self.world.n):
                if i not in moved and loc[i] >= 0 and (loc[i] >> 2) in moved:
                    moved.add(i)
                    changed = True
        return moved

    def _nodes(self, opened: int) -> tuple[tuple[Node, ...], tuple[str, ...]]:
        hit = self._node_cache.get(opened)
        if hit is None:
            w = self.world
            nodes = tuple(nd if not w.openable[i] else nd.with_state(OPEN if opened >> i & 1 else CLOSED)
                          for i, nd in enumerate(w.nodes))
            hit = self._node_cache[opened] = (nodes, tuple(node_string(n) for n in nodes))
        return hit

    def render(self, state: State) -> tuple[SceneGraph, tuple[str, ...], tuple[str, ...]]:
        """``(graph, wire nodes, wire edges)`` of ``state``; equal to ``World.to_graph`` + ``to_wire``."""
        loc = state.loc
        moved = self._moved(state) if self._spatial else set()
        edges: list[Edge] = []
        wire: list[str] = []
        for kind, k, e, si, oi, implicit in self._template:
            if kind == _LOC:
                c = loc[k]
                if c >= 0:
                    edge, text = self._loc_edge(k, c)
                    edges.append(edge)
                    wire.append(text)
                continue
            assert e is not None
            if kind == _SPATIAL and (si in moved or oi in moved):
                continue
            edges.append(e)
            if not implicit:
                wire.append(str(e))
        for i in self._tail:
            c = loc[i]
            if c >= 0:
                edge, text = self._loc_edge(i, c)
                edges.append(edge)
                wire.append(text)
        nodes, node_strings = self._nodes(state.opened)
        return SceneGraph(nodes, tuple(edges)), node_strings, tuple(wire)
