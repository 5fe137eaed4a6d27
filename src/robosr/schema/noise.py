"""Pure scene-graph noise: the one damage model of the data engine and the corrupted benchmark.

:func:`corrupt` damages edges and states (dropped, spurious and wrong location edges, flipped
open/closed states); :func:`corrupt_objects` damages objects (renamed to another instance of the
same family, or missing with every edge that touches them).  Both return a new graph plus a list
of what was damaged; the input graph is never modified.  They live here, below ``data`` and
``bench``, so training-time noise injection (:mod:`robosr.data.augment`) and evaluation on
corrupted observations (:mod:`robosr.bench.corrupt`) apply the same model.
"""

from __future__ import annotations

import random
import re
from dataclasses import replace

from robosr.schema.graph import CLOSED, OPEN, Edge, SceneGraph
from robosr.schema.vocab import TABLE

_NUMBERED = re.compile(r"^(?P<stem>.*?)(?P<k>\d+)$")


def corrupt(g: SceneGraph, rng: random.Random, rate: float) -> tuple[SceneGraph, tuple[str, ...]]:
    """A damaged copy of ``g`` and the list of what was damaged (at least one change is attempted:
    ``max(1, round(rate * location edges))`` draws)."""
    edges = list(g.edges)
    nodes = list(g.nodes)
    ids = [n.id for n in nodes]
    ops: list[str] = []
    loc_idx = [i for i, e in enumerate(edges) if e.relation in ("on", "in")]
    k = max(1, round(rate * len(loc_idx)))
    for _ in range(k):
        kind = rng.random()
        if kind < 0.35 and loc_idx:
            i = loc_idx.pop(rng.randrange(len(loc_idx)))
            ops.append(f"drop:{edges[i]}")
            edges[i] = Edge("", "", "")
        elif kind < 0.6 and len(ids) > 2:
            s, o = rng.sample(ids, 2)
            e = Edge(s, rng.choice(("on", "in", "adjacent")), o)
            if e not in edges:
                edges.append(e)
                ops.append(f"spurious:{e}")
        elif kind < 0.85 and loc_idx:
            i = loc_idx.pop(rng.randrange(len(loc_idx)))
            old = edges[i]
            others = [x for x in ids if x not in (old.subject, old.object)]
            if others:
                edges[i] = Edge(old.subject, old.relation, rng.choice(others))
                ops.append(f"wrong:{old}->{edges[i]}")
        else:
            openable = [j for j, n in enumerate(nodes) if n.state in (OPEN, CLOSED)]
            if openable:
                j = rng.choice(openable)
                nodes[j] = nodes[j].with_state(CLOSED if nodes[j].state == OPEN else OPEN)
                ops.append(f"flip:{nodes[j].id}")
    return SceneGraph(tuple(nodes), tuple(e for e in edges if e.subject)), tuple(ops)


def _renamed(name: str, taken: set[str], rng: random.Random) -> str | None:
    """Another instance name of ``name``'s family (``red_cube1`` -> ``red_cube4``) not in ``taken``."""
    m = _NUMBERED.match(name)
    stem = m["stem"] if m else name
    choices = [f"{stem}{k}" for k in range(1, 10) if f"{stem}{k}" not in taken]
    return rng.choice(choices) if choices else None


def corrupt_objects(g: SceneGraph, rng: random.Random, rate: float) -> tuple[SceneGraph, tuple[str, ...]]:
    """Each object but the table is, with probability ``rate``, renamed (half of the draws) or
    missing (the other half: the node and every edge touching it are gone)."""
    if rate <= 0.0:
        return g, ()
    taken = {n.id for n in g.nodes}
    mapping: dict[str, str] = {}
    missing: set[str] = set()
    ops: list[str] = []
    for n in g.nodes:
        if n.id == TABLE or rng.random() >= rate:
            continue
        if rng.random() < 0.5:
            new = _renamed(n.id, taken, rng)
            if new is not None:
                taken.add(new)
                mapping[n.id] = new
                ops.append(f"rename:{n.id}->{new}")
        else:
            missing.add(n.id)
            ops.append(f"missing:{n.id}")
    if not ops:
        return g, ()
    nodes = tuple(replace(n, id=mapping.get(n.id, n.id)) for n in g.nodes if n.id not in missing)
    edges = tuple(Edge(mapping.get(e.subject, e.subject), e.relation, mapping.get(e.object, e.object))
                  for e in g.edges if e.subject not in missing and e.object not in missing)
    return SceneGraph(nodes, edges), tuple(ops)


__all__ = ["corrupt", "corrupt_objects"]
