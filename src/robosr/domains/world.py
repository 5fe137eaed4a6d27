"""A compiled domain world: relational states, schema-driven ``apply``, command parsing and rendering.

:class:`DomainWorld` is compiled once from a :class:`~robosr.domains.spec.Domain`
and a scene graph.  A :class:`DState` is a frozenset of facts (``("on", x, y)``,
``("open", z)``, ``("after", x, z)``); static facts (``part_of``, derived relations)
and object properties (category, affordances, capacity, names) live in the world.
:meth:`DomainWorld.apply` is pure: the first failing precondition refuses the
action with that precondition's reason code and message, else the effects build
the next state.  It offers the surface the planner and runner use on
:class:`~robosr.world.model.World`: ``initial``, ``apply``, ``resolve``, ``text``,
``to_graph``, ``state_of``.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, replace

from robosr.domains import spec as S
from robosr.domains.commands import SUFFIX, normalize_command, syntax_regex
from robosr.domains.hooks import HOOKS
from robosr.errors import CommandParseError, DomainError, SceneGraphError
from robosr.schema.graph import Edge, Node, SceneGraph
from robosr.schema.vocab import HAND

Fact = tuple[str, ...]
Binding = dict[str, str]
_AFF_FIELDS = ("container", "support", "openable", "movable")


@dataclass(frozen=True, slots=True)
class DState:
    facts: frozenset[Fact]
    _by_rel: dict[str, list[Fact]] | None = field(default=None, compare=False, hash=False, repr=False)

    def by_rel(self) -> dict[str, list[Fact]]:
        """The facts grouped by relation (built on first use; states are immutable)."""
        idx = self._by_rel
        if idx is None:
            idx = {}
            for f in self.facts:
                idx.setdefault(f[0], []).append(f)
            object.__setattr__(self, "_by_rel", idx)
        return idx


@dataclass(frozen=True, slots=True)
class DAction:
    """An action schema applied to object names (in parameter order)."""

    schema: str
    args: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class DOutcome:
    ok: bool
    state: DState
    reason: str | None = None
    message: str = "ok"
    note: str | None = None


class _Fmt(dict[str, str]):
    def __missing__(self, key: str) -> str:
        return "$" + key


def _fmt(template: str, binding: Mapping[str, str]) -> str:
    return template.format_map(_Fmt(binding))


class DomainWorld:
    """Static facts of one scene under one domain, compiled for fast rule checks."""

    def __init__(self, domain: S.Domain, graph: SceneGraph) -> None:
        self.domain = domain
        self.profile = domain.profile
        self.base = graph
        self.nodes = graph.nodes
        self.names = tuple(n.id for n in graph.nodes)
        if len(set(self.names)) != len(self.names):
            raise SceneGraphError("cannot compile a domain world from a graph with duplicate node ids")
        self.index = {name: i for i, name in enumerate(self.names)}
        self.index.setdefault(HAND, len(self.names))
        self.n = len(self.names)
        self.schemas = {a.name: a for a in domain.actions}
        self._loc = domain.location_relations
        self._symmetric = frozenset(r.name for r in domain.relations.values() if r.symmetric)
        self._syntax = tuple((a, syntax_regex(s, domain.reader)) for a in domain.actions for s in a.syntax)
        static: set[Fact] = set()
        for e in graph.edges:
            decl = domain.relations.get(e.relation)
            if decl is not None and decl.kind == S.STATIC:
                static.add((e.relation, e.subject, e.object))
        for r in domain.relations.values():
            if r.kind == S.DERIVED:
                assert r.hook is not None
                static.update((r.name, a, b) for a, b in HOOKS.get("relation", r.hook)(graph))
        self.static = frozenset(static)
        self._static_by_rel: dict[str, list[Fact]] = {}
        for f in sorted(self.static):
            self._static_by_rel.setdefault(f[0], []).append(f)
        self.initial = DState(self._facts_of(graph))

    # -- reading graphs ---------------------------------------------------------------
    def _facts_of(self, graph: SceneGraph) -> frozenset[Fact]:
        facts: set[Fact] = set()
        located: set[str] = set()
        dom = self.domain
        for e in graph.edges:
            decl = dom.relations.get(e.relation)
            if e.relation == S.AFTER:
                facts.add((S.AFTER, e.subject, e.object))
                continue
            if decl is None or decl.kind in (S.STATIC, S.DERIVED):
                continue
            if e.subject not in self.index or e.object not in self.index:
                raise SceneGraphError(f"edge {e} names an object that is not in the scene")
            if decl.kind == S.LOCATION:
                if e.subject in located:
                    continue  # first location edge wins, as in the official scorer
                located.add(e.subject)
            facts.add((e.relation, e.subject, e.object))
            if decl.symmetric:
                facts.add((e.relation, e.object, e.subject))
        for nd in graph.nodes:
            for st in dom.states.values():
                if st.graph_state is not None and nd.state == st.graph_state[0]:
                    facts.add((st.name, nd.id))
            for flag in filter(None, (nd.attr("flags") or "").split("+")):
                if flag not in dom.states:
                    raise DomainError(f"node {nd.id!r}: flag {flag!r} is not a state of domain {dom.name!r} "
                                      f"(declared: {sorted(dom.states)})")
                facts.add((flag, nd.id))
        return frozenset(facts)

    def state_of(self, graph: SceneGraph) -> DState:
        """The state of ``graph`` over this world's objects (same node ids required)."""
        if set(graph.ids) != set(self.names):
            raise SceneGraphError(f"graph has different objects than this world: "
                                  f"{sorted(set(graph.ids) ^ set(self.names))}")
        return DState(self._facts_of(graph))

    # -- object properties ----------------------------------------------------------------
    def node(self, name: str) -> Node | None:
        i = self.index.get(name)
        return self.nodes[i] if i is not None and i < self.n else None

    def category(self, name: str) -> str | None:
        nd = self.node(name)
        return None if nd is None else nd.category

    def affords(self, name: str, affordance: str) -> bool:
        nd = self.node(name)
        if nd is None:
            return False
        if affordance in _AFF_FIELDS:
            return bool(getattr(nd.affordances, affordance))
        return affordance in (nd.attr("affords") or "").split("+")

    def capacity(self, name: str) -> int | None:
        nd = self.node(name)
        return None if nd is None else nd.affordances.capacity

    def location(self, state: DState, name: str) -> tuple[str, str] | None:
        for f in state.facts:
            if f[0] in self._loc and f[1] == name:
                return f[0], f[2]
        return None

    def holds(self, state: DState, fact: Fact) -> bool:
        return fact in state.facts or fact in self.static

    # -- conditions ---------------------------------------------------------------------------
    @staticmethod
    def _val(term: str, b: Mapping[str, str]) -> str | None:
        return b.get(term[1:]) if term.startswith("$") else term

    def _bound(self, term: str, b: Mapping[str, str]) -> str:
        v = self._val(term, b)
        if v is None:
            raise DomainError(f"{self.domain.source}: variable {term} is used before a condition binds it")
        return v

    def solutions(self, cond: S.Cond, b: Binding, st: DState) -> Iterator[Binding]:
        """Every extension of ``b`` that makes ``cond`` true, witnesses in scene order."""
        if isinstance(cond, S.Fact):
            yield from self._fact_solutions(cond, b, st)
        elif isinstance(cond, S.Not):
            if self.first(cond.cond, b, st) is None:
                yield b
        elif isinstance(cond, S.AnyOf):
            for c in cond.conds:
                yield from self.solutions(c, b, st)
        elif isinstance(cond, S.AllOf):
            yield from self._conj(cond.conds, b, st)
        elif isinstance(cond, S.Eq):
            va, vb = self._val(cond.a, b), self._val(cond.b, b)
            if va is None and vb is not None:
                yield {**b, cond.a[1:]: vb}
            elif vb is None and va is not None:
                yield {**b, cond.b[1:]: va}
            elif va is not None and va == vb:
                yield b
        elif isinstance(cond, S.CategoryIs):
            if self.category(self._bound(cond.term, b)) in cond.categories:
                yield b
        elif isinstance(cond, S.Affords):
            if self.affords(self._bound(cond.term, b), cond.affordance):
                yield b
        elif isinstance(cond, S.NameHas):
            v = self._bound(cond.term, b)
            if any(p in v for p in cond.parts):
                yield b
        elif isinstance(cond, S.Path):
            if self._path(cond.rels, self._bound(cond.a, b), self._bound(cond.b, b), st):
                yield b
        elif isinstance(cond, S.Fewer):
            limit = cond.limit
            if limit is None:
                limit = self.capacity(self._bound(cond.match.terms[-1], b))
            if limit is None:
                yield b
                return
            count = sum(1 for _ in itertools.islice(self._conj((cond.match, *cond.where), b, st), limit))
            if count < limit:
                yield b
        elif isinstance(cond, S.HookCond) and \
                HOOKS.get("condition", cond.name)(self, st, tuple(self._bound(t, b) for t in cond.args)):
            yield b

    def first(self, cond: S.Cond, b: Binding, st: DState) -> Binding | None:
        return next(self.solutions(cond, b, st), None)

    def _conj(self, conds: tuple[S.Cond, ...], b: Binding, st: DState) -> Iterator[Binding]:
        if not conds:
            yield b
            return
        head, rest = conds[0], conds[1:]
        for b1 in self.solutions(head, b, st):
            yield from self._conj(rest, b1, st)

    def _fact_solutions(self, cond: S.Fact, b: Binding, st: DState) -> Iterator[Binding]:
        vals = [b.get(k) if k is not None else t for k, t in zip(cond.keys, cond.terms)]
        if None not in vals:
            f = (cond.rel, *vals)
            if f in st.facts or f in self.static:
                yield b
            return
        hits: list[tuple[tuple[int, ...], Binding]] = []
        index, n = self.index, self.n
        arity = len(vals)
        for f in itertools.chain(st.by_rel().get(cond.rel, ()), self._static_by_rel.get(cond.rel, ())):
            if len(f) != arity + 1:
                continue
            nb = dict(b)
            ok = True
            for k, v, got in zip(cond.keys, vals, f[1:]):
                if v is not None:
                    if v != got:
                        ok = False
                        break
                elif nb.setdefault(k, got) != got:  # type: ignore[arg-type]
                    ok = False
                    break
            if ok:
                hits.append((tuple(index.get(got, n + 1) for v, got in zip(vals, f[1:]) if v is None), nb))
        if len(hits) > 1:
            hits.sort(key=lambda h: h[0])
        for _, nb in hits:
            yield nb

    def _path(self, rels: frozenset[str], a: str, b: str, st: DState) -> bool:
        seen = {a}
        frontier = [a]
        while frontier:
            nxt: list[str] = []
            for cur in frontier:
                for f in st.facts:
                    if f[0] in rels and f[1] == cur and len(f) == 3:
                        if f[2] == b:
                            return True
                        if f[2] not in seen:
                            seen.add(f[2])
                            nxt.append(f[2])
            frontier = nxt
        return False

    # -- actions --------------------------------------------------------------------------
    def binding(self, action: DAction) -> Binding:
        sch = self.schemas[action.schema]
        return {p.name: v for p, v in zip(sch.params, action.args)}

    def apply(self, state: DState, action: DAction) -> DOutcome:
        sch = self.schemas.get(action.schema)
        if sch is None or len(action.args) != len(sch.params):
            raise DomainError(f"{self.domain.source}: no action {action.schema!r} with {len(action.args)} arguments")
        b = self.binding(action)
        for p in sch.params:
            v = b[p.name]
            if (p.categories and self.category(v) not in p.categories) or \
                    not all(self.affords(v, a) for a in p.affordances):
                return DOutcome(False, state, p.reason, _fmt(p.message, b))
        for pre in sch.pre:
            if pre.when:
                for w in self._conj(pre.when, b, state):
                    ok, wit = self._require(pre.require, w, state)
                    if not ok:
                        return DOutcome(False, state, pre.reason, _fmt(pre.message, wit))
            else:
                ok, wit = self._require(pre.require, b, state)
                if not ok:
                    return DOutcome(False, state, pre.reason, _fmt(pre.message, wit))
                b = wit
        facts = set(state.facts)
        notes: list[str] = []
        self._effects(sch.effects, b, state, facts, notes)
        return DOutcome(True, DState(frozenset(facts)), note=notes[0] if notes else None,
                        message="ok" if not notes else f"ok ({notes[0]})")

    def _require(self, cond: S.Cond, b: Binding, st: DState) -> tuple[bool, Binding]:
        if isinstance(cond, S.Not):
            w = self.first(cond.cond, b, st)
            return (True, b) if w is None else (False, w)
        s = self.first(cond, b, st)
        return (False, b) if s is None else (True, s)

    def _effects(self, effects: tuple[S.Effect, ...], b: Binding, st: DState, facts: set[Fact],
                 notes: list[str]) -> None:
        for eff in effects:
            if isinstance(eff, S.Place):
                self._place(facts, self._bound(eff.obj, b), eff.rel, self._bound(eff.target, b), eff.ordered)
            elif isinstance(eff, S.Add):
                vals = tuple(self._bound(t, b) for t in eff.fact.terms)
                facts.add((eff.fact.rel, *vals))
                if eff.fact.rel in self._symmetric:
                    facts.add((eff.fact.rel, *reversed(vals)))
            elif isinstance(eff, S.Del):
                pat = [self._val(t, b) for t in eff.fact.terms]
                sym = eff.fact.rel in self._symmetric
                for f in [f for f in facts if f[0] == eff.fact.rel and len(f) == len(pat) + 1]:
                    args = f[1:]
                    if all(p is None or p == a for p, a in zip(pat, args)) or \
                            (sym and all(p is None or p == a for p, a in zip(pat, reversed(args)))):
                        facts.discard(f)
            elif isinstance(eff, S.Unrelate):
                objs = {self._bound(eff.obj, b)}
                if eff.carried:
                    objs |= self._carried(facts, next(iter(objs)))
                for f in [f for f in facts if f[0] in eff.rels and (f[1] in objs or f[-1] in objs)]:
                    facts.discard(f)
            elif isinstance(eff, S.ForAll):
                for w in list(self._conj(eff.where, b, st)):
                    self._effects(eff.do, w, st, facts, notes)
            elif isinstance(eff, S.Cases):
                for case in eff.cases:
                    hit: Binding | None = next(self._conj(case.when, b, st), None)
                    if hit is not None:
                        if case.note:
                            notes.append(case.note)
                        self._effects(case.do, hit, st, facts, notes)
                        break
            elif isinstance(eff, S.HookEffect):
                HOOKS.get("effect", eff.name)(self, facts, tuple(self._bound(t, b) for t in eff.args))

    def _place(self, facts: set[Fact], x: str, rel: str, y: str, ordered: bool) -> None:
        for f in [f for f in facts if (f[0] in self._loc and f[1] == x) or (f[0] == S.AFTER and x in f[1:])]:
            facts.discard(f)
        if ordered:
            for f in [f for f in facts if f[0] == rel and f[2] == y and f[1] != x]:
                facts.add((S.AFTER, x, f[1]))
        facts.add((rel, x, y))

    def _carried(self, facts: set[Fact], x: str) -> set[str]:
        out: set[str] = set()
        frontier = [x]
        while frontier:
            cur = frontier.pop()
            for f in facts:
                if f[0] in self._loc and f[2] == cur and f[1] not in out and f[1] != x:
                    out.add(f[1])
                    frontier.append(f[1])
        return out

    # -- commands ---------------------------------------------------------------------------
    def parse(self, text: str) -> tuple[S.ActionSchema, tuple[str, ...]]:
        """The schema and argument names a command text names; :class:`CommandParseError` if none."""
        s = normalize_command(text, self.domain.reader)
        if not s:
            raise CommandParseError(text, "empty command")
        for sch, rx in self._syntax:
            m = rx.match(s)
            if m:
                return sch, tuple(SUFFIX.sub("", m[p.name]) for p in sch.params)
        forms = "; ".join(f"'{syn}'" for a in self.domain.actions for syn in a.syntax)
        raise CommandParseError(text, f"expected one of the {self.domain.name} domain's commands: {forms}")

    def resolve(self, command: str, state: DState | None = None) -> DAction | DOutcome:
        """A :class:`DAction`, or a refusing outcome for names that are not in the scene."""
        sch, args = self.parse(command)
        st = self.initial if state is None else state
        for k, (p, name) in enumerate(zip(sch.params, args)):
            unknown = name not in self.index or name == HAND
            if unknown or name in p.not_found:
                rule = p.if_unknown
                if rule is not None and unknown and \
                        next(self._conj(rule.when, {p.name: name}, st), None) is not None:
                    return DOutcome(False, st, rule.reason, _fmt(rule.message, {p.name: name}))
                if k == 0:
                    return DOutcome(False, st, S.UNKNOWN_OBJECT, _fmt(self.domain.unknown_object, {"x": name}))
                return DOutcome(False, st, S.UNKNOWN_TARGET,
                                _fmt(self.domain.unknown_target, {"x": args[0], "y": name}))
        return DAction(sch.name, args)

    def text(self, action: DAction) -> str:
        sch = self.schemas[action.schema]
        b = self.binding(action)
        for r in sch.render:
            if next(self._conj(r.when, b, self.initial), None) is not None:
                return r.text.format(**b)
        words = [tok.split("|")[0] for tok in sch.syntax[0].split()]
        return " ".join(words).format(**b)

    def ground_actions(self) -> tuple[DAction, ...]:
        """Every grounding of every schema whose parameter types and static preconditions hold."""
        out: list[DAction] = []
        objs = self.names
        for sch in self.domain.actions:
            pools = [[o for o in objs if (not p.categories or self.category(o) in p.categories)
                      and all(self.affords(o, a) for a in p.affordances)] for p in sch.params]
            names = {p.name for p in sch.params}
            static_pre = [pre.require for pre in sch.pre if not pre.when and _static(pre.require, self.domain)
                          and S._vars((pre.require,)) <= names]
            for args in itertools.product(*pools):
                b = {p.name: v for p, v in zip(sch.params, args)}
                if all(self._require(c, b, self.initial)[0] for c in static_pre):
                    out.append(DAction(sch.name, tuple(args)))
        return tuple(out)

    # -- back to a graph ------------------------------------------------------------------
    def to_graph(self, state: DState) -> SceneGraph:
        """The scene graph of ``state``: location edges updated in place, relations that no longer
        hold dropped, new ones appended in scene order, states as node states or ``flags``."""
        dom = self.domain
        loc_of: dict[str, Fact] = {f[1]: f for f in state.facts if f[0] in self._loc}
        edges: list[Edge] = []
        placed: set[str] = set()
        emitted: set[Fact] = set()
        for e in self.base.edges:
            decl = dom.relations.get(e.relation)
            if e.relation != S.AFTER and (decl is None or decl.kind in (S.STATIC, S.DERIVED)):
                edges.append(e)
                continue
            if decl is not None and decl.kind == S.LOCATION:
                if e.subject in placed:
                    continue
                placed.add(e.subject)
                f = loc_of.get(e.subject)
                if f is not None:
                    edges.append(Edge(f[1], f[0], f[2]))
                continue
            f = (e.relation, e.subject, e.object)
            if f in state.facts and f not in emitted:
                edges.append(e)
                emitted.update({f, (f[0], f[2], f[1])} if e.relation in self._symmetric else {f})
        key = self.index.get
        for name in sorted(loc_of, key=lambda s: key(s, self.n + 1)):
            if name not in placed:
                f = loc_of[name]
                edges.append(Edge(f[1], f[0], f[2]))
        rest = sorted((f for f in state.facts if len(f) == 3 and f[0] not in self._loc and f not in emitted),
                      key=lambda f: (f[0], key(f[1], self.n + 1), key(f[2], self.n + 1)))
        for f in rest:
            if f[0] in self._symmetric and (key(f[1], 0), f[1]) > (key(f[2], 0), f[2]):
                continue
            if f[0] in self._symmetric and f in emitted:
                continue
            edges.append(Edge(f[1], f[0], f[2]))
        return SceneGraph(tuple(self._node(state, nd) for nd in self.nodes), tuple(edges))

    def _node(self, state: DState, nd: Node) -> Node:
        out = nd
        flags: list[str] = []
        for st in self.domain.states.values():
            on = (st.name, nd.id) in state.facts
            if st.graph_state is not None and (nd.affordances.openable or nd.state in st.graph_state):
                out = out.with_state(st.graph_state[0] if on else st.graph_state[1])
            elif on:
                flags.append(st.name)
        attrs = tuple((k, v) for k, v in nd.attributes if k != "flags")
        if flags:
            attrs = tuple(sorted((*attrs, ("flags", "+".join(sorted(flags))))))
        return out if attrs == nd.attributes else replace(out, attributes=attrs)


def _static(cond: S.Cond, domain: S.Domain) -> bool:
    """Whether ``cond`` depends on object properties and static relations only."""
    if isinstance(cond, S.CategoryIs | S.Affords | S.NameHas | S.Eq):
        return True
    if isinstance(cond, S.Fact):
        decl = domain.relations.get(cond.rel)
        return decl is not None and decl.kind in (S.STATIC, S.DERIVED)
    if isinstance(cond, S.Not):
        return _static(cond.cond, domain)
    if isinstance(cond, S.AnyOf | S.AllOf):
        return all(_static(c, domain) for c in cond.conds)
    return False


__all__ = ["DAction", "DOutcome", "DState", "DomainWorld", "normalize_command"]
