"""Perceived graph vs ground truth: edge precision / recall / F1 per relation, states, exact graphs.

Perceived objects are matched to true ones by optimal assignment on 3D centroids (family mismatches
cost extra, so a colour swap still matches by place) and renamed before edges are compared.  Recall
and exactness are measured against the **observable** graph — edges whose subject has at least
``min_pixels`` visible pixels in the view (an object inside a closed or covered container has none)
— and recall of the full graph is reported beside it.  A perceived edge is a false positive only when
the full graph lacks it.  Pure functions of their inputs; :func:`summarise` pools frames.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from robosr.perception.objects import ObjectGeometry
from robosr.perception.track import assignment, family
from robosr.schema.graph import Edge, SceneGraph
from robosr.schema.vocab import DEFAULT_RELATIONS, TABLE

MATCH_GATE = 8.0
FAMILY_PENALTY = 4.0


def _key(e: Edge) -> tuple[str, str, str]:
    spec = DEFAULT_RELATIONS.get(e.relation)
    if spec is not None and spec.symmetric:
        a, b = sorted((e.subject, e.object))
        return (a, e.relation, b)
    return (e.subject, e.relation, e.object)


def _edges(g: SceneGraph) -> set[tuple[str, str, str]]:
    return {_key(e) for e in g.edges if e.relation != "part_of"}


def match_names(perceived: Sequence[ObjectGeometry], truth: Sequence[ObjectGeometry]) -> dict[str, str]:
    """Perceived name -> true name (unmatched perceived objects are left out)."""
    pairs = assignment([o.centre for o in perceived], [o.centre for o in truth], [family(o) for o in perceived],
                       [family(o) for o in truth], MATCH_GATE, FAMILY_PENALTY)
    return {perceived[i].name: truth[j].name for i, j in pairs}


@dataclass(frozen=True, slots=True)
class FrameScore:
    tp: Mapping[str, int]  # per relation, against the observable graph
    fp: Mapping[str, int]
    fn: Mapping[str, int]
    full_tp: int
    full_total: int
    states_right: int
    states_total: int
    missing: tuple[str, ...] = ()  # observable true edges not perceived
    spurious: tuple[str, ...] = ()  # perceived edges not in the full graph
    wrong_states: tuple[str, ...] = ()

    @property
    def exact(self) -> bool:
        return not self.missing and not self.spurious and not self.wrong_states

    def to_json(self) -> dict[str, Any]:
        return {"exact": self.exact, "missing": list(self.missing), "spurious": list(self.spurious),
                "wrong_states": list(self.wrong_states), "full_recall": self.full_tp / self.full_total
                if self.full_total else 1.0}


def _fmt(k: tuple[str, str, str]) -> str:
    return f"{k[0]}({k[1]}){k[2]}"


def score_frame(perceived: SceneGraph, perceived_objs: Sequence[ObjectGeometry], truth: SceneGraph,
                truth_objs: Sequence[ObjectGeometry], observable: Iterable[str]) -> FrameScore:
    """Compare one perceived graph with the truth (``observable``: names of objects visible enough)."""
    names = match_names(perceived_objs, truth_objs)
    mapping = dict(names)
    for o in perceived_objs:
        mapping.setdefault(o.name, f"?{o.name}")
    for n in perceived.nodes:  # parts follow their parent
        if "/" in n.id:
            parent, part = n.id.split("/", 1)
            if parent in mapping:
                mapping[n.id] = f"{mapping[parent]}/{part}"
    renamed = perceived.renamed(mapping)
    obs = set(observable) | {TABLE}
    full = _edges(truth)
    seen = {k for k in full if k[0] in obs}
    got = _edges(renamed)
    rels = sorted({k[1] for k in full | got})
    tp = {r: sum(1 for k in got & seen if k[1] == r) for r in rels}
    fp = {r: sum(1 for k in got - full if k[1] == r) for r in rels}
    fn = {r: sum(1 for k in seen - got if k[1] == r) for r in rels}
    right = total = 0
    wrong: list[str] = []
    for n in truth.nodes:
        if n.state is None or n.id not in obs:
            continue
        total += 1
        p = renamed.get(n.id)
        if p is not None and p.state == n.state:
            right += 1
        else:
            wrong.append(f"{n.id}: {n.state} perceived {p.state if p is not None else 'missing'}")
    return FrameScore(tp, fp, fn, len(got & full), len(full), right, total,
                      tuple(sorted(_fmt(k) for k in seen - got)), tuple(sorted(_fmt(k) for k in got - full)),
                      tuple(wrong))


def _prf(tp: int, fp: int, fn: int) -> dict[str, float]:
    p = tp / (tp + fp) if tp + fp else 1.0
    r = tp / (tp + fn) if tp + fn else 1.0
    return {"precision": p, "recall": r, "f1": 2 * p * r / (p + r) if p + r else 0.0}


@dataclass
class Summary:
    scores: list[FrameScore] = field(default_factory=list)
    ms: list[float] = field(default_factory=list)

    def add(self, s: FrameScore, ms: float) -> None:
        self.scores.append(s)
        self.ms.append(ms)

    def to_json(self, source: str, noise: str) -> dict[str, Any]:
        """The ``summary.json`` document (keys as the issue lists them)."""
        rels = sorted({r for s in self.scores for r in (*s.tp, *s.fp, *s.fn)})
        per = {r: _prf(sum(s.tp.get(r, 0) for s in self.scores), sum(s.fp.get(r, 0) for s in self.scores),
                       sum(s.fn.get(r, 0) for s in self.scores)) for r in rels}
        tot = _prf(sum(sum(s.tp.values()) for s in self.scores), sum(sum(s.fp.values()) for s in self.scores),
                   sum(sum(s.fn.values()) for s in self.scores))
        st_total = sum(s.states_total for s in self.scores)
        n = len(self.scores)
        return {
            "frames": n, "from": source, "noise": noise,
            "exact_graph_rate": sum(s.exact for s in self.scores) / n if n else 0.0,
            "edge_precision": tot["precision"], "edge_recall": tot["recall"], "edge_f1": tot["f1"],
            "state_accuracy": sum(s.states_right for s in self.scores) / st_total if st_total else 1.0,
            "per_relation": per,
            "ms_per_frame": sum(self.ms) / n if n else 0.0,
        }

    def full_graph_recall(self) -> float:
        """Recall against the full graph (hidden objects included), reported beside the observable figures."""
        full_total = sum(s.full_total for s in self.scores)
        return sum(s.full_tp for s in self.scores) / full_total if full_total else 1.0


__all__ = ["FAMILY_PENALTY", "MATCH_GATE", "FrameScore", "Summary", "match_names", "score_frame"]
