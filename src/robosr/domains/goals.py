"""Goals over any relation or state of a domain, including ordering, with an admissible heuristic.

Written forms (task files): JSON — ``["on", "a", "b"]``, ``{"not": ["open", "box"]}``,
``{"all": [...]}``, ``{"any": [...]}``, ``{"each": {"select": {"category": "cup"},
"fact": ["in", "*", "basket"]}}`` and ``{"sequence": {"rel": "on", "target": "mat",
"order": [{"category": "plate"}, {"category": "cup"}]}}`` (every plate placed on the mat
before every cup) — or text: ``on(a, b) & !open(box) & in(*cup, basket) &
seq(on, mat: *plate < *cup)``.  Selectors resolve once on the task's initial scene.

The heuristic is admissible by construction from the action schemas: every
unsatisfied location literal needs its object placed (an action places at most
``K_loc`` objects), every unsatisfied literal of predicate ``p`` needs an add (or
delete) of ``p`` (an action makes at most ``K_p`` of them), and the maximum of such
lower bounds is a lower bound.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from robosr.domains import spec as S
from robosr.domains.world import DomainWorld, DState
from robosr.errors import GoalError

INF = 10**6


@dataclass(frozen=True, slots=True)
class Lit:
    fact: tuple[str, ...]
    negated: bool = False

    def describe(self) -> str:
        return ("not " if self.negated else "") + f"{self.fact[0]}({', '.join(self.fact[1:])})"


@dataclass(frozen=True, slots=True)
class Seq:
    rel: str
    target: str
    groups: tuple[tuple[str, ...], ...]

    def describe(self) -> str:
        return f"{self.rel} {self.target} in order: " + " < ".join("{" + ", ".join(g) + "}" for g in self.groups)


@dataclass(frozen=True, slots=True)
class Alt:
    options: tuple[DGoal, ...]

    def describe(self) -> str:
        return "any of: " + " | ".join(o.describe() for o in self.options)


Part = Lit | Seq | Alt


@dataclass(frozen=True, slots=True)
class ConditionResult:
    description: str
    met: bool


@dataclass(frozen=True, slots=True)
class DGoal:
    """A ground goal: a conjunction of literals, sequence constraints and alternatives."""

    parts: tuple[Part, ...]

    def describe(self) -> str:
        return " & ".join(p.describe() for p in self.parts)

    def satisfied(self, world: DomainWorld, state: DState) -> bool:
        return all(_met(world, state, p) for p in self.parts)

    def evaluate(self, world: DomainWorld, state: DState) -> tuple[ConditionResult, ...]:
        """Per-condition breakdown."""
        return tuple(ConditionResult(p.describe(), _met(world, state, p)) for p in self.parts)

    def progress(self, world: DomainWorld, state: DState) -> float:
        ev = self.evaluate(world, state)
        return sum(c.met for c in ev) / len(ev) if ev else 1.0


def _met(world: DomainWorld, st: DState, p: Part) -> bool:
    if isinstance(p, Lit):
        return world.holds(st, p.fact) != p.negated
    if isinstance(p, Seq):
        if not all(world.holds(st, (p.rel, o, p.target)) for g in p.groups for o in g):
            return False
        for i, early in enumerate(p.groups):
            for late in p.groups[i + 1:]:
                if not all((S.AFTER, b, a) in st.facts for a in early for b in late):
                    return False
        return True
    return any(o.satisfied(world, st) for o in p.options)


# -- parsing ------------------------------------------------------------------------------
def _select(world: DomainWorld, sel: Any, where: str) -> tuple[str, ...]:
    if isinstance(sel, list):
        for name in sel:
            if name not in world.names:
                raise GoalError(f"{where}: {name!r} is not in the scene")
        return tuple(sel)
    out = tuple(n.id for n in world.nodes
                if ("category" not in sel or n.category == sel["category"])
                and ("colour" not in sel or sel["colour"] in n.colours))
    if not out:
        raise GoalError(f"{where}: selector {sel} picks no object of the scene")
    return out


def _lit(world: DomainWorld, atom: list[str], negated: bool, where: str) -> Lit:
    rel, *args = atom
    if rel not in world.domain.predicate_names():
        raise GoalError(f"{where}: unknown relation or state {rel!r}; the domain has "
                        f"{sorted(world.domain.predicate_names())}")
    arity = 1 if rel in world.domain.states else 2
    if len(args) != arity:
        raise GoalError(f"{where}: {rel!r} takes {arity} argument(s), got {args}")
    for a in args:
        if a not in world.index:
            raise GoalError(f"{where}: {a!r} is not in the scene")
    decl = world.domain.relations.get(rel)
    if decl is not None and decl.symmetric:
        args = sorted(args)  # one literal per unordered pair (both orientations are stored)
    return Lit((rel, *args), negated)


def ground_goal(doc: Any, world: DomainWorld, where: str = "goal") -> DGoal:
    """Ground a goal document (JSON form or text) on ``world``'s initial scene."""
    if isinstance(doc, str):
        doc = parse_goal_text(doc, where)
    return DGoal(tuple(dict.fromkeys(_ground(doc, world, where))))


def _ground(doc: Any, world: DomainWorld, where: str) -> list[Part]:
    if isinstance(doc, list):
        return [_lit(world, doc, False, where)]
    if not isinstance(doc, dict) or len(doc) != 1:
        raise GoalError(f"{where}: expected a fact list or a one-key mapping, got {doc!r}")
    (key, v), = doc.items()
    w = f"{where}.{key}"
    if key == "not":
        return [_lit(world, v, True, w)]
    if key == "all":
        return [p for i, d in enumerate(v) for p in _ground(d, world, f"{w}[{i}]")]
    if key == "any":
        return [Alt(tuple(DGoal(tuple(_ground(d, world, f"{w}[{i}]"))) for i, d in enumerate(v)))]
    if key == "each":
        objs = _select(world, v["select"], f"{w}.select")
        if "*" not in v["fact"]:
            raise GoalError(f"{w}.fact: write '*' where each selected object goes")
        return [_lit(world, [o if t == "*" else t for t in v["fact"]], False, w) for o in objs]
    if key == "sequence":
        if v["target"] not in world.index:
            raise GoalError(f"{w}.target: {v['target']!r} is not in the scene")
        if world.domain.relations.get(v["rel"]) is None:
            raise GoalError(f"{w}.rel: unknown relation {v['rel']!r}")
        return [Seq(v["rel"], v["target"], tuple(_select(world, s, f"{w}.order[{i}]")
                                                 for i, s in enumerate(v["order"])))]
    raise GoalError(f"{where}: unknown goal form {key!r}; expected all, any, not, each or sequence")


_ATOM = re.compile(r"^(!|not\s+)?\s*([a-z][a-z0-9_]*)\s*\((.*)\)$")


def parse_goal_text(text: str, where: str = "goal") -> dict[str, Any]:
    """``on(a, b) & !open(box) & in(*cup, basket) & seq(on, mat: *plate < *cup)`` -> JSON form."""
    parts: list[Any] = []
    for raw in re.split(r"\s*&\s*|\s+and\s+", text.strip()):
        m = _ATOM.match(raw.strip())
        if not m:
            raise GoalError(f"{where}: cannot read {raw!r}; expected rel(a, b), !rel(a, b) or seq(rel, target: A < B)")
        neg, rel, inner = bool(m[1]), m[2], m[3]
        if rel == "seq":
            head, _, order = inner.partition(":")
            r, _, target = (s.strip() for s in head.partition(","))
            if not order or not target:
                raise GoalError(f"{where}: {raw!r}: expected seq(rel, target: A < B)")
            parts.append({"sequence": {"rel": r, "target": target,
                                       "order": [_text_selector(s.strip()) for s in order.split("<")]}})
            continue
        args = [a.strip() for a in inner.split(",")]
        star = [a for a in args if a.startswith("*")]
        if star:
            if neg or len(star) > 1:
                raise GoalError(f"{where}: {raw!r}: one '*category' per positive fact")
            parts.append({"each": {"select": {"category": star[0][1:]},
                                   "fact": [rel, *("*" if a.startswith("*") else a for a in args)]}})
        else:
            parts.append({"not": [rel, *args]} if neg else [rel, *args])
    return {"all": parts}


def goal_text(goal: DGoal) -> str:
    """The text form of a ground goal (``ground_goal(goal_text(g), world) == g``); alternatives have none."""
    out: list[str] = []
    for p in goal.parts:
        if isinstance(p, Lit):
            out.append(("!" if p.negated else "") + f"{p.fact[0]}({', '.join(p.fact[1:])})")
        elif isinstance(p, Seq):
            out.append(f"seq({p.rel}, {p.target}: " + " < ".join("|".join(g) for g in p.groups) + ")")
        else:
            raise GoalError("a goal with alternatives has no text form; write it as JSON ({'any': [...]})")
    return " & ".join(out)


def _text_selector(s: str) -> Any:
    return {"category": s[1:]} if s.startswith("*") else [n.strip() for n in s.split("|")]


# -- heuristic -----------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class EffectBounds:
    """Per action, at most ``place`` objects change location and ``add[p]``/``dele[p]`` facts of ``p`` change."""

    place: float
    add: dict[str, float]
    dele: dict[str, float]


def effect_bounds(domain: S.Domain) -> EffectBounds:
    return EffectBounds(*_most(_bounds(sch.effects, domain) for sch in domain.actions))


_Bounds = tuple[float, dict[str, float], dict[str, float]]


def _most(bounds: Iterable[_Bounds]) -> _Bounds:
    """The largest of each bound over alternatives (actions, or the cases of one effect)."""
    place = 0.0
    add: dict[str, float] = {}
    dele: dict[str, float] = {}
    for p, a, d in bounds:
        place = max(place, p)
        for k, v in a.items():
            add[k] = max(add.get(k, 0.0), v)
        for k, v in d.items():
            dele[k] = max(dele.get(k, 0.0), v)
    return place, add, dele


def _bounds(effects: tuple[S.Effect, ...], domain: S.Domain) -> _Bounds:
    place = 0.0
    add: dict[str, float] = {}
    dele: dict[str, float] = {}
    every = set(domain.predicate_names())

    def bump(d: dict[str, float], k: str, v: float) -> None:
        d[k] = d.get(k, 0.0) + v

    for e in effects:
        if isinstance(e, S.Place):
            place += 1
            bump(add, S.AFTER, math.inf if e.ordered else 0)
            bump(dele, S.AFTER, math.inf)
        elif isinstance(e, S.Add):
            bump(add, e.fact.rel, 1)
        elif isinstance(e, S.Del):
            wild = any(t.startswith("$") for t in e.fact.terms)  # conservative: a variable may be unbound
            if e.fact.rel in domain.location_relations:
                place += math.inf if wild else 1
            bump(dele, e.fact.rel, math.inf if wild else 1)
        elif isinstance(e, S.Unrelate):
            for r in e.rels:
                bump(dele, r, math.inf)
        elif isinstance(e, S.ForAll | S.HookEffect):
            inner = e.do if isinstance(e, S.ForAll) else ()
            p, a, d = _bounds(inner, domain)
            if isinstance(e, S.HookEffect) or p:
                place = math.inf
            for k in (every if isinstance(e, S.HookEffect) else set(a)):
                bump(add, k, math.inf)
            for k in (every if isinstance(e, S.HookEffect) else set(d)):
                bump(dele, k, math.inf)
        elif isinstance(e, S.Cases):
            cp, ca, cd = _most(_bounds(c.do, domain) for c in e.cases)
            place += cp
            for k, v in ca.items():
                bump(add, k, v)
            for k, v in cd.items():
                bump(dele, k, v)
    return place, add, dele


def _need(u: int, k: float) -> float:
    if u == 0:
        return 0
    if k == 0:
        return INF
    return 0 if math.isinf(k) else math.ceil(u / k)


def heuristic(goal: DGoal, world: DomainWorld, state: DState, bounds: EffectBounds) -> int:
    """A lower bound on the number of actions from ``state`` to ``goal`` (``INF``: no action can)."""
    locs = world.domain.location_relations
    movers: set[str] = set()
    adds: dict[str, int] = {}
    dels: dict[str, int] = {}
    best = 0
    for p in goal.parts:
        if isinstance(p, Lit):
            if world.holds(state, p.fact) != p.negated:
                continue
            if p.fact[0] in locs:
                movers.add(p.fact[1])
            elif p.negated:
                dels[p.fact[0]] = dels.get(p.fact[0], 0) + 1
            else:
                adds[p.fact[0]] = adds.get(p.fact[0], 0) + 1
        elif isinstance(p, Seq):
            if not _met(world, state, p):
                best = max(best, 1)
                movers.update(o for g in p.groups for o in g if not world.holds(state, (p.rel, o, p.target)))
        else:
            best = max(best, min(heuristic(o, world, state, bounds) for o in p.options))
    bound = max([_need(len(movers), bounds.place), best]
                + [_need(u, bounds.add.get(k, 0)) for k, u in adds.items()]
                + [_need(u, bounds.dele.get(k, 0)) for k, u in dels.items()])
    return int(min(bound, INF))


__all__ = ["INF", "Alt", "ConditionResult", "DGoal", "EffectBounds", "Lit", "Seq", "effect_bounds", "ground_goal",
           "goal_text", "heuristic", "parse_goal_text"]
