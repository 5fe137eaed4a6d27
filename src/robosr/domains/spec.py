"""The compiled form of a domain file: relations, states, categories and action schemas.

A domain document (YAML or JSON) is first checked against ``domain.schema.json``
(:mod:`robosr.domains.validate`), then compiled here into frozen dataclasses:
conditions and effects become small typed nodes the world model interprets.
Terms are strings (``$`` because YAML reads a leading ``?`` as a key marker): ``$v`` is a variable (an action parameter, or a witness bound
by a condition), anything else names an object of the scene.
"""

from __future__ import annotations

import re
import string
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from robosr.errors import DomainError

RESERVED = frozenset({"after"})  # the ordered-placement relation, written by place_ordered
AFTER = "after"
LOCATION, SPATIAL, STATIC, DERIVED = "location", "spatial", "static", "derived"


# -- conditions ---------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Fact:
    rel: str
    terms: tuple[str, ...]
    keys: tuple[str | None, ...] = field(init=False, compare=False, repr=False)  # variable names, None: constant

    def __post_init__(self) -> None:
        object.__setattr__(self, "keys", tuple(t[1:] if t.startswith("$") else None for t in self.terms))


@dataclass(frozen=True, slots=True)
class Not:
    cond: Cond


@dataclass(frozen=True, slots=True)
class AnyOf:
    conds: tuple[Cond, ...]


@dataclass(frozen=True, slots=True)
class AllOf:
    conds: tuple[Cond, ...]


@dataclass(frozen=True, slots=True)
class Eq:
    a: str
    b: str


@dataclass(frozen=True, slots=True)
class CategoryIs:
    term: str
    categories: frozenset[str]


@dataclass(frozen=True, slots=True)
class Affords:
    term: str
    affordance: str


@dataclass(frozen=True, slots=True)
class NameHas:
    term: str
    parts: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class Path:
    rels: frozenset[str]
    a: str
    b: str


@dataclass(frozen=True, slots=True)
class Fewer:
    match: Fact
    where: tuple[Cond, ...]
    limit: int | None  # None: the capacity of the match's last term


@dataclass(frozen=True, slots=True)
class HookCond:
    name: str
    args: tuple[str, ...]


Cond = Fact | Not | AnyOf | AllOf | Eq | CategoryIs | Affords | NameHas | Path | Fewer | HookCond


# -- effects --------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Place:
    obj: str
    rel: str
    target: str
    ordered: bool = False


@dataclass(frozen=True, slots=True)
class Add:
    fact: Fact


@dataclass(frozen=True, slots=True)
class Del:
    fact: Fact


@dataclass(frozen=True, slots=True)
class Unrelate:
    obj: str
    rels: frozenset[str]
    carried: bool


@dataclass(frozen=True, slots=True)
class ForAll:
    where: tuple[Cond, ...]
    do: tuple[Effect, ...]


@dataclass(frozen=True, slots=True)
class Case:
    when: tuple[Cond, ...]
    do: tuple[Effect, ...]
    note: str | None = None


@dataclass(frozen=True, slots=True)
class Cases:
    cases: tuple[Case, ...]


@dataclass(frozen=True, slots=True)
class HookEffect:
    name: str
    args: tuple[str, ...]


Effect = Place | Add | Del | Unrelate | ForAll | Cases | HookEffect


# -- schemas --------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class IfUnknown:
    """An unknown name for which ``when`` holds is refused with ``reason`` instead of as not in the scene
    (GSR's validator finds ``open``/``close`` names as substrings of edge text)."""

    when: tuple[Cond, ...]
    reason: str
    message: str


@dataclass(frozen=True, slots=True)
class Param:
    name: str
    categories: frozenset[str] = frozenset()
    affordances: tuple[str, ...] = ()
    reason: str = "wrong_parameter_type"
    message: str = ""
    not_found: frozenset[str] = frozenset()  # names this parameter never resolves (GSR: ``table`` as a source)
    if_unknown: IfUnknown | None = None


@dataclass(frozen=True, slots=True)
class Precondition:
    when: tuple[Cond, ...]
    require: Cond
    reason: str
    message: str


@dataclass(frozen=True, slots=True)
class Render:
    when: tuple[Cond, ...]
    text: str


@dataclass(frozen=True, slots=True)
class ActionSchema:
    name: str
    params: tuple[Param, ...]
    syntax: tuple[str, ...]
    render: tuple[Render, ...]
    pre: tuple[Precondition, ...]
    effects: tuple[Effect, ...]
    description: str = ""


@dataclass(frozen=True, slots=True)
class RelationDecl:
    name: str
    kind: str
    symmetric: bool = False
    hook: str | None = None


@dataclass(frozen=True, slots=True)
class StateDecl:
    name: str
    graph_state: tuple[str, str] | None = None  # (value when set, value when not), e.g. (open, closed)


@dataclass(frozen=True, slots=True)
class CategoryDecl:
    name: str
    values: tuple[tuple[str, Any], ...]  # affordance overrides


@dataclass(frozen=True, slots=True)
class Reader:
    """How command text is read: ``normalize`` ``robosr`` (prefixes, quotes, ``the``, state suffixes
    dropped) or ``lower`` (case only); ``match`` ``full`` or ``prefix`` (trailing words ignored);
    ``prefix`` a skipped regular expression before the command; ``name`` the regex of one name."""

    normalize: str = "robosr"
    match: str = "full"
    prefix: str = ""
    name: str | None = None


ENV_OUTCOMES = ("executed", "no_effect", "timeout")
UNKNOWN_OBJECT, UNKNOWN_TARGET = "unknown_object", "unknown_target"


@dataclass(frozen=True, slots=True)
class Domain:
    name: str
    description: str
    relations: Mapping[str, RelationDecl]
    states: Mapping[str, StateDecl]
    categories: Mapping[str, CategoryDecl]
    actions: tuple[ActionSchema, ...]
    unknown_object: str
    unknown_target: str
    source: str = "<domain>"
    reader: Reader = Reader()
    notes: Mapping[str, str] = field(default_factory=dict)  # effect note -> environment outcome

    @property
    def reason_codes(self) -> frozenset[str]:
        """Every refusal reason code this domain can give (the unknown-name codes included)."""
        out = {UNKNOWN_OBJECT, UNKNOWN_TARGET}
        for a in self.actions:
            out.update(p.reason for p in a.params)
            out.update(p.if_unknown.reason for p in a.params if p.if_unknown is not None)
            out.update(pre.reason for pre in a.pre)
        return frozenset(out)

    @property
    def profile(self) -> str:
        """The semantics-profile name a world of this domain reports (``domain:household``)."""
        return f"domain:{self.name}"

    def schema(self, name: str) -> ActionSchema:
        for a in self.actions:
            if a.name == name:
                return a
        raise DomainError(f"{self.source}: no action {name!r}; known: {[a.name for a in self.actions]}")

    @property
    def location_relations(self) -> frozenset[str]:
        return frozenset(r.name for r in self.relations.values() if r.kind == LOCATION)

    def predicate_names(self) -> frozenset[str]:
        return frozenset(self.relations) | frozenset(self.states) | {AFTER}


# -- compilation ------------------------------------------------------------------
class _Compiler:
    def __init__(self, source: str, relations: Mapping[str, RelationDecl], states: Mapping[str, StateDecl]) -> None:
        self.source = source
        self.predicates = set(relations) | set(states) | {AFTER}
        self.relations = relations
        self.states = states

    def fail(self, path: str, message: str) -> DomainError:
        return DomainError(f"{self.source}: {path}: {message}")

    def fact(self, atom: list[str], path: str) -> Fact:
        rel, *terms = atom
        if rel not in self.predicates:
            raise self.fail(path, f"unknown relation or state {rel!r}; declared: {sorted(self.predicates)}")
        arity = 1 if rel in self.states else 2
        if len(terms) != arity:
            raise self.fail(path, f"{rel!r} takes {arity} term(s), got {len(terms)}")
        return Fact(rel, tuple(terms))

    def cond(self, doc: dict[str, Any], path: str) -> Cond:
        (key, v), = doc.items()
        p = f"{path}.{key}"
        if key == "fact":
            return self.fact(v, p)
        if key == "not":
            return Not(self.cond(v, p))
        if key == "any":
            return AnyOf(tuple(self.cond(c, f"{p}[{i}]") for i, c in enumerate(v)))
        if key == "all":
            return AllOf(tuple(self.cond(c, f"{p}[{i}]") for i, c in enumerate(v)))
        if key == "eq":
            return Eq(v[0], v[1])
        if key == "category":
            return CategoryIs(v[0], frozenset(v[1]))
        if key == "affordance":
            return Affords(v[0], v[1])
        if key == "name_has":
            return NameHas(v[0], tuple(v[1]))
        if key == "path":
            for r in v[0]:
                if r not in self.relations:
                    raise self.fail(p, f"unknown relation {r!r}")
            return Path(frozenset(v[0]), v[1], v[2])
        if key == "fewer":
            match = self.fact(v["match"], f"{p}.match")
            where = tuple(self.cond(c, f"{p}.where[{i}]") for i, c in enumerate(v.get("where", ())))
            return Fewer(match, where, None if v["limit"] == "capacity" else int(v["limit"]))
        if key == "hook":
            _need_hook(v["name"], "condition", self.source, p)
            return HookCond(v["name"], tuple(v.get("args", ())))
        raise self.fail(p, f"unknown condition {key!r}")  # pragma: no cover - the schema rejects it first

    def conds(self, docs: list[dict[str, Any]] | None, path: str) -> tuple[Cond, ...]:
        return tuple(self.cond(c, f"{path}[{i}]") for i, c in enumerate(docs or ()))

    def effect(self, doc: dict[str, Any], path: str) -> Effect:
        (key, v), = doc.items()
        p = f"{path}.{key}"
        if key in ("place", "place_ordered"):
            obj, rel, target = v
            if self.relations.get(rel) is None or self.relations[rel].kind != LOCATION:
                locs = sorted(r for r, d in self.relations.items() if d.kind == LOCATION)
                raise self.fail(p, f"{rel!r} is not a location relation; expected one of {locs}")
            return Place(obj, rel, target, key == "place_ordered")
        if key in ("add", "del"):
            f = self.fact(v, p)
            decl = self.relations.get(f.rel)
            if decl is not None and decl.kind in (STATIC, DERIVED):
                raise self.fail(p, f"{f.rel!r} is {decl.kind}: effects cannot change it")
            if decl is not None and decl.kind == LOCATION and key == "add":
                raise self.fail(p, f"{f.rel!r} is a location relation: use 'place' so the old location goes")
            return Add(f) if key == "add" else Del(f)
        if key == "unrelate":
            return Unrelate(v["object"], frozenset(v["relations"]), bool(v.get("carried", False)))
        if key == "forall":
            return ForAll(self.conds(v["where"], f"{p}.where"), self.effects(v["do"], f"{p}.do"))
        if key == "cases":
            return Cases(tuple(
                Case(self.conds(c.get("when"), f"{p}[{i}].when"), self.effects(c["do"], f"{p}[{i}].do"), c.get("note"))
                for i, c in enumerate(v)))
        if key == "hook":
            _need_hook(v["name"], "effect", self.source, p)
            return HookEffect(v["name"], tuple(v.get("args", ())))
        raise self.fail(p, f"unknown effect {key!r}")  # pragma: no cover

    def effects(self, docs: list[dict[str, Any]], path: str) -> tuple[Effect, ...]:
        return tuple(self.effect(e, f"{path}[{i}]") for i, e in enumerate(docs))


def _need_hook(name: str, kind: str, source: str, path: str) -> None:
    from robosr.domains.hooks import HOOKS

    if not HOOKS.known(name, kind):
        raise DomainError(f"{source}: {path}: no {kind} hook {name!r} is registered; known: {HOOKS.names(kind)}")


def _placeholders(template: str) -> set[str]:
    return {field for _, field, _, _ in string.Formatter().parse(template) if field}


def compile_domain(doc: dict[str, Any], source: str) -> Domain:
    """Compile a schema-valid domain document; cross-references are checked here."""
    relations = {name: RelationDecl(name, d["kind"], bool(d.get("symmetric", False)), d.get("hook"))
                 for name, d in (doc.get("relations") or {}).items()}
    for name, r in relations.items():
        if name in RESERVED:
            raise DomainError(f"{source}: $.relations.{name}: {name!r} is reserved for ordered placement")
        if r.kind == DERIVED:
            if r.hook is None:
                raise DomainError(f"{source}: $.relations.{name}: a derived relation needs 'hook'")
            _need_hook(r.hook, "relation", source, f"$.relations.{name}.hook")
    states = {name: StateDecl(name, (d["graph_state"][0], d["graph_state"][1]) if "graph_state" in d else None)
              for name, d in (doc.get("states") or {}).items()}
    clash = set(states) & set(relations)
    if clash:
        raise DomainError(f"{source}: $.states: {sorted(clash)} are also declared as relations")
    categories = {name: CategoryDecl(name, tuple(sorted(d.items()))) for name, d in (doc.get("categories") or {}).items()}
    comp = _Compiler(source, relations, states)
    actions: list[ActionSchema] = []
    for aname, a in doc["actions"].items():
        path = f"$.actions.{aname}"
        params = tuple(
            Param(pn, frozenset(pd.get("category", ())), tuple(pd.get("affordance", ())),
                  pd.get("reason", "wrong_parameter_type"),
                  pd.get("message", f"{{{pn}!r}} cannot be used as {pn} of {aname}"),
                  frozenset(pd.get("not_found", ())),
                  None if "if_unknown" not in pd else IfUnknown(
                      comp.conds(pd["if_unknown"]["when"], f"{path}.params.{pn}.if_unknown.when"),
                      pd["if_unknown"]["reason"], pd["if_unknown"]["message"]))
            for pn, pd in a["params"].items())
        names = {p.name for p in params}
        for p in params:
            if p.if_unknown is not None:
                extra = {f.split("!")[0] for f in _placeholders(p.if_unknown.message)} - {p.name}
                if extra:
                    raise DomainError(f"{source}: {path}.params.{p.name}.if_unknown.message: {sorted(extra)} are not "
                                      f"known when a name is unknown (only {{{p.name}}} is)")
        for i, syn in enumerate(a["syntax"]):
            used = _placeholders(syn)
            if used != names:
                raise DomainError(f"{source}: {path}.syntax[{i}]: {syn!r} must name every parameter once "
                                  f"({sorted(names)}), names {sorted(used)}")
        render = tuple(Render(comp.conds(r.get("when"), f"{path}.render[{i}].when"), r["text"])
                       for i, r in enumerate(a.get("render", ())))
        pre: list[Precondition] = []
        flat = [(f"{path}.pre[{i}]" + (f"[{j}]" if isinstance(item, list) else ""), pd)
                for i, item in enumerate(a.get("pre", ()))
                for j, pd in enumerate(item if isinstance(item, list) else [item])]
        for pp, pd in flat:
            when = comp.conds(pd.get("when"), f"{pp}.when")
            require = comp.cond(pd["require"], f"{pp}.require")
            known = names | _vars(when) | _vars((require,))
            missing = {f.split("!")[0] for f in _placeholders(pd["message"])} - known
            if missing:
                raise DomainError(f"{source}: {pp}.message: {sorted(missing)} are neither parameters nor variables "
                                  f"of this precondition (known: {sorted(known)})")
            pre.append(Precondition(when, require, pd["reason"], pd["message"]))
        actions.append(ActionSchema(aname, params, tuple(a["syntax"]), render, tuple(pre),
                                    comp.effects(a["effects"], f"{path}.effects"), a.get("description", "")))
    msgs = doc.get("messages") or {}
    rd = doc.get("reader") or {}
    reader = Reader(rd.get("normalize", "robosr"), rd.get("match", "full"), rd.get("prefix", ""), rd.get("name"))
    for key in ("prefix", "name"):
        try:
            re.compile(getattr(reader, key) or "")
        except re.error as exc:
            raise DomainError(f"{source}: $.reader.{key}: not a regular expression ({exc})") from None
    return Domain(doc["name"], doc.get("description", ""), relations, states, categories, tuple(actions),
                  msgs.get("unknown_object", "{x!r} is not in the scene"),
                  msgs.get("unknown_target", "{y!r} is not in the scene"), source, reader,
                  dict(doc.get("notes") or {}))


def _vars(conds: tuple[Cond, ...]) -> set[str]:
    out: set[str] = set()

    def terms(ts: tuple[str, ...]) -> None:
        out.update(t[1:] for t in ts if t.startswith("$"))

    def walk(c: Cond) -> None:
        if isinstance(c, Fact):
            terms(c.terms)
        elif isinstance(c, Not):
            walk(c.cond)
        elif isinstance(c, AnyOf | AllOf):
            for s in c.conds:
                walk(s)
        elif isinstance(c, Eq):
            terms((c.a, c.b))
        elif isinstance(c, CategoryIs | Affords | NameHas):
            terms((c.term,))
        elif isinstance(c, Path):
            terms((c.a, c.b))
        elif isinstance(c, Fewer):
            walk(c.match)
            for s in c.where:
                walk(s)
        elif isinstance(c, HookCond):
            terms(c.args)

    for c in conds:
        walk(c)
    return out
