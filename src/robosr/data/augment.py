"""Scene-level augmentation and noise injection.

A :class:`View` is one consistent transformation of a trajectory's scenes: renumbering within a
family (``red_cube1`` <-> ``red_cube3``), recolouring of cubes/mugs (names, colour and family
attributes), shuffled node and edge order and added table-top distractors.  It is applied to
every graph, command, goal and text of a sample, so labels stay correct; none of these changes
what the world model allows (names keep their kind, distractors stand alone on the table).

Noise (:func:`corrupt`, from :mod:`robosr.schema.noise`, shared with the corrupted benchmark) is different: it damages only the graph shown in the prompt (dropped,
spurious or wrong edges, flipped states) while the target and the ``scene_graph`` column stay
clean, as in the paper's denoised training.
"""

from __future__ import annotations

import random
import re
from dataclasses import dataclass, replace

from robosr.schema.graph import Edge, Node, SceneGraph, make_attributes
from robosr.schema.noise import corrupt
from robosr.schema.vocab import COLOURS
from robosr.schema.wire import make_node
from robosr.world.goals import AnyOf, Assignment, Condition, Goal, HasState, Located, NotLocated, Selector

_COUNTED = re.compile(r"^(?P<colour>[a-z]+)_(?P<kind>cube|mug)(?P<k>\d+)$")
_TOKEN = re.compile(r"[A-Za-z0-9_/]+")


@dataclass(frozen=True, slots=True)
class AugmentConfig:
    renumber_rate: float = 0.5
    recolour_rate: float = 0.2
    shuffle_rate: float = 0.5
    distractor_rate: float = 0.25
    max_distractors: int = 2
    noise_rate: float = 0.1  # share of samples whose prompt graph is corrupted
    noise_edges: float = 0.15  # share of edges/states corrupted in such a graph


@dataclass(frozen=True, slots=True)
class View:
    """A consistent renaming + reordering + distractor set for one scene."""

    mapping: tuple[tuple[str, str], ...] = ()
    recoloured: tuple[tuple[str, str], ...] = ()  # new name -> new colour
    order: tuple[tuple[str, int], ...] = ()
    distractors: tuple[Node, ...] = ()
    ops: tuple[str, ...] = ()

    @property
    def identity(self) -> bool:
        return not (self.mapping or self.order or self.distractors)

    def name(self, n: str) -> str:
        return dict(self.mapping).get(n, n)

    def text(self, s: str) -> str:
        if not self.mapping:
            return s
        m = dict(self.mapping)
        return _TOKEN.sub(lambda t: m.get(t.group(0), t.group(0)), s)

    def graph(self, g: SceneGraph) -> SceneGraph:
        if self.identity:
            return g
        m = dict(self.mapping)
        colour = dict(self.recoloured)
        nodes = []
        for n in g.nodes:
            new = m.get(n.id, n.id)
            if new != n.id:
                attrs = dict(n.attributes)
                if new in colour:
                    attrs["colour"] = colour[new]
                    attrs["family"] = new.rstrip("0123456789")
                n = replace(n, id=new, attributes=make_attributes(attrs))
            nodes.append(n)
        edges = [Edge(m.get(e.subject, e.subject), e.relation, m.get(e.object, e.object)) for e in g.edges]
        if self.distractors:
            nodes.extend(self.distractors)
            edges.extend(Edge(d.id, "on", "table") for d in self.distractors)
        if self.order:
            key = dict(self.order)
            nodes.sort(key=lambda n: key.get(n.id, 0))
            edges.sort(key=lambda e: (key.get(e.subject, 0), e.relation))
        return SceneGraph(tuple(nodes), tuple(edges))

    def goal(self, goal: Goal) -> Goal:
        if not self.mapping:
            return goal
        return Goal(tuple(self._cond(c) for c in goal.conditions), self.text(goal.description))

    def _subj(self, s: str | Selector) -> str | Selector:
        if isinstance(s, str):
            return self.name(s)
        names = tuple(self.name(n) for n in s.names) if s.names is not None else None
        return replace(s, names=names, exclude=tuple(self.name(n) for n in s.exclude),
                       located=(s.located[0], self.name(s.located[1])) if s.located else None)

    def _cond(self, c: Condition) -> Condition:
        if isinstance(c, Located | NotLocated):
            t = self.name(c.target) if isinstance(c.target, str) else tuple(self.name(x) for x in c.target)
            return type(c)(self._subj(c.subject), c.relation, t)
        if isinstance(c, HasState):
            return HasState(self.name(c.obj), c.state)
        if isinstance(c, Assignment):
            return Assignment(tuple(self._subj(g) for g in c.groups), c.relation,
                              tuple(self.name(t) for t in c.targets), c.distinct)
        return AnyOf(tuple(self.goal(a) for a in c.alternatives))


def random_view(g: SceneGraph, rng: random.Random, cfg: AugmentConfig, *, allow_recolour: bool) -> View:
    """Draw a view for ``g`` (recolouring only where no text refers to colours)."""
    mapping: dict[str, str] = {}
    recoloured: dict[str, str] = {}
    ops: list[str] = []
    ids = [n.id for n in g.nodes]
    taken = set(ids)
    if rng.random() < cfg.renumber_rate:
        fams: dict[str, list[str]] = {}
        for i in ids:
            m = _COUNTED.match(i)
            if m:
                fams.setdefault(f"{m['colour']}_{m['kind']}", []).append(i)
        for fam, members in fams.items():
            nums = rng.sample(range(1, 10), len(members)) if len(members) < 9 else list(range(1, len(members) + 1))
            for old, k in zip(sorted(members), nums):
                mapping[old] = f"{fam}{k}"
        ops.append("renumber")
    if allow_recolour and rng.random() < cfg.recolour_rate:
        present = sorted({m["colour"] for i in ids if (m := _COUNTED.match(i))})
        if present:
            a = rng.choice(present)
            b = rng.choice([c for c in COLOURS if c != a])
            swap = {a: b, b: a}
            for old in ids:
                cur = mapping.get(old, old)
                m = _COUNTED.match(cur)
                if m and m["colour"] in swap:
                    new = f"{swap[m['colour']]}_{m['kind']}{m['k']}"
                    mapping[old] = new
                    recoloured[new] = swap[m["colour"]]
            ops.append(f"recolour:{a}<->{b}")
    if len(set(mapping.values())) != len(mapping) or any(
            v in taken and v not in mapping for v in mapping.values()):
        mapping, recoloured = {}, {}  # a collision with an unmapped name: keep the original names
        ops = [o for o in ops if o == "shuffle"]
    distractors: list[Node] = []
    if rng.random() < cfg.distractor_rate and "table" in taken:
        final_names = {mapping.get(i, i) for i in ids}
        for _ in range(rng.randint(1, cfg.max_distractors)):
            for _try in range(5):
                name = f"{rng.choice(COLOURS)}_{rng.choice(('cube', 'mug'))}{rng.randint(1, 9)}"
                if name not in final_names:
                    final_names.add(name)
                    distractors.append(make_node(name))
                    break
        if distractors:
            ops.append(f"distractors:{len(distractors)}")
    order: dict[str, int] = {}
    if rng.random() < cfg.shuffle_rate:
        names = [mapping.get(i, i) for i in ids] + [d.id for d in distractors]
        perm = list(range(len(names)))
        rng.shuffle(perm)
        order = dict(zip(names, perm))
        ops.append("shuffle")
    return View(tuple(sorted(mapping.items())), tuple(sorted(recoloured.items())), tuple(sorted(order.items())),
                tuple(distractors), tuple(ops))


__all__ = ["AugmentConfig", "View", "corrupt", "random_view"]
