"""PDDL export of a domain + task (ADL: quantified and conditional effects), and Fast Downward on it.

Every effect is written in one normal form, ``forall (vars) (when cond literal)``,
so nested cases, ordered placement and wildcard deletes need no special PDDL.
Object properties become static predicates (``cat_cube``, ``aff_movable``,
``name_has_mug``).  Variables a precondition binds by a positive fact (the surface
``$s`` an object stands on, the machine ``$m`` a button belongs to) become extra
action parameters.  What PDDL cannot say without numbers or axioms — ``path``,
``fewer``, hooks and ``carried`` unrelates — is refused with a :class:`PlanningError`
naming the schema, so an export is exact or absent.
"""

from __future__ import annotations

import re
import tempfile
import time
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robosr.domains import spec as S
from robosr.domains.goals import Alt, DGoal, Lit, Seq
from robosr.domains.world import DAction, DomainWorld
from robosr.errors import BackendError, PlanningError
from robosr.fsio import atomic_write_text
from robosr.schema.vocab import HAND


def _ident(name: str) -> str:
    s = re.sub(r"[^A-Za-z0-9_\-]", "__", name).lower()
    return s if s[0].isalpha() else "o_" + s


@dataclass(frozen=True, slots=True)
class DomainPddl:
    domain: str
    problem: str
    names: dict[str, str]  # pddl object name -> scene name
    actions: dict[str, str]  # pddl action name -> schema name

    def write(self, directory: str | Path, stem: str = "problem") -> tuple[Path, Path]:
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        dp, pp = d / "domain.pddl", d / f"{_ident(stem)}.pddl"
        atomic_write_text(dp, self.domain)
        atomic_write_text(pp, self.problem)
        return dp, pp

    def action(self, name: str, args: Sequence[str], world: DomainWorld) -> DAction:
        schema = self.actions[name.lower()]
        n = len(world.schemas[schema].params)
        return DAction(schema, tuple(self.names[a.lower()] for a in args[:n]))


class _Writer:
    def __init__(self, world: DomainWorld) -> None:
        self.world = world
        self.domain = world.domain
        self.statics: set[str] = set()  # static predicate names used
        self.constants: set[str] = set()
        self.fresh = 0
        self.params: set[str] = set()  # the current action's parameters (and witnesses)

    def term(self, t: str) -> str:
        if t.startswith("$"):
            return "?" + t[1:]
        self.constants.add(t)
        return _ident(t)

    def new_var(self) -> str:
        self.fresh += 1
        return f"?w{self.fresh}"

    def cond(self, c: S.Cond, where: str, bound: frozenset[str] = frozenset()) -> str:
        """``c`` with its free variables (outside any ``not``) taken as bound by the caller."""
        if isinstance(c, S.Fact):
            return f"({c.rel} {' '.join(self.term(t) for t in c.terms)})"
        if isinstance(c, S.Not):
            return f"(not {self.quantified(c.cond, set(bound), where)})"
        if isinstance(c, S.AnyOf):
            return "(or " + " ".join(self.quantified(x, set(bound), where) for x in c.conds) + ")"
        if isinstance(c, S.AllOf):
            return "(and " + " ".join(self.cond(x, where, bound | _free(c)) for x in c.conds) + ")"
        if isinstance(c, S.Eq):
            return f"(= {self.term(c.a)} {self.term(c.b)})"
        if isinstance(c, S.CategoryIs):
            preds = [f"cat_{_ident(k)}" for k in sorted(c.categories)]
            self.statics.update(preds)
            return "(or " + " ".join(f"({p} {self.term(c.term)})" for p in preds) + ")"
        if isinstance(c, S.Affords):
            self.statics.add(f"aff_{_ident(c.affordance)}")
            return f"(aff_{_ident(c.affordance)} {self.term(c.term)})"
        if isinstance(c, S.NameHas):
            preds = [f"name_has_{_ident(p)}" for p in c.parts]
            self.statics.update(preds)
            return "(or " + " ".join(f"({p} {self.term(c.term)})" for p in preds) + ")"
        kind = type(c).__name__.lower()
        raise PlanningError(f"{self.domain.source}: {where}: a {kind!r} condition cannot be written in PDDL "
                            "(it needs numbers or axioms); plan this domain with robosr's A*")

    def quantified(self, c: S.Cond, bound: set[str], where: str) -> str:
        free = sorted(_free(c) - bound)
        body = self.cond(c, where, frozenset(bound | set(free)))
        return f"(exists ({' '.join('?' + v for v in free)}) {body})" if free else body

    # effects -> (vars, conditions, literal)
    def effects(self, effs: Iterable[S.Effect], vars_: tuple[str, ...], conds: tuple[str, ...],
                where: str) -> list[tuple[tuple[str, ...], tuple[str, ...], str]]:
        out: list[tuple[tuple[str, ...], tuple[str, ...], str]] = []
        locs = sorted(self.domain.location_relations)
        for e in effs:
            if isinstance(e, S.Place):
                x, y = self.term(e.obj), self.term(e.target)
                r = self.new_var()
                for loc in locs:
                    out.append(((*vars_, r), (*conds, f"({loc} {x} {r})"), f"(not ({loc} {x} {r}))"))
                out.append(((*vars_, r), (*conds, f"(after {x} {r})"), f"(not (after {x} {r}))"))
                out.append(((*vars_, r), (*conds, f"(after {r} {x})"), f"(not (after {r} {x}))"))
                if e.ordered:
                    out.append(((*vars_, r), (*conds, f"({e.rel} {r} {y})", f"(not (= {r} {x}))"), f"(after {x} {r})"))
                out.append((vars_, conds, f"({e.rel} {x} {y})"))
            elif isinstance(e, S.Add | S.Del):
                terms = [self.term(t) for t in e.fact.terms]
                orients = [terms, terms[::-1]] if e.fact.rel in {r for r, d in self.domain.relations.items()
                                                                 if d.symmetric} else [terms]
                new = tuple(sorted({t for t in terms if t.startswith("?")} - set(vars_)))
                for ts in orients:
                    lit = f"({e.fact.rel} {' '.join(ts)})"
                    out.append(((*vars_, *new), conds, lit if isinstance(e, S.Add) else f"(not {lit})"))
            elif isinstance(e, S.Unrelate):
                if e.carried:
                    raise PlanningError(f"{self.domain.source}: {where}: 'unrelate' with carried: true cannot be "
                                        "written in PDDL (it needs the transitive contents)")
                x = self.term(e.obj)
                r = self.new_var()
                for rel in sorted(e.rels):
                    out.append(((*vars_, r), conds, f"(not ({rel} {x} {r}))"))
                    out.append(((*vars_, r), conds, f"(not ({rel} {r} {x}))"))
            elif isinstance(e, S.ForAll):
                new = tuple(sorted("?" + v for v in _free(S.AllOf(e.where))))
                inner = frozenset(v[1:] for v in (*vars_, *new))
                cs = tuple(self.cond(c, where, inner) for c in e.where)
                out += self.effects(e.do, tuple(dict.fromkeys((*vars_, *new))), (*conds, *cs), where)
            elif isinstance(e, S.Cases):
                earlier: list[str] = []
                for case in e.cases:
                    new = tuple("?" + v for v in sorted(_free(S.AllOf(case.when))) if "?" + v not in vars_)
                    inner = frozenset(v[1:] for v in (*vars_, *new))
                    cs = tuple(self.cond(c, where, inner) for c in case.when)
                    out += self.effects(case.do, (*vars_, *new), (*conds, *earlier, *cs), where)
                    if case.when:
                        bound = {v[1:] for v in vars_} | self.params
                        earlier.append(f"(not {self.quantified(S.AllOf(case.when), bound, where)})")
            else:
                raise PlanningError(f"{self.domain.source}: {where}: effect hooks cannot be written in PDDL")
        return out


def _free(c: S.Cond) -> frozenset[str]:
    """Variables of ``c`` outside any negation (a negation quantifies its own)."""
    if isinstance(c, S.Not):
        return frozenset()
    if isinstance(c, S.AnyOf | S.AllOf):
        return frozenset().union(*(_free(x) for x in c.conds))
    return frozenset(S._vars((c,)))


def _effect_text(vars_: tuple[str, ...], conds: tuple[str, ...], lit: str, params: set[str]) -> str:
    q = [v for v in dict.fromkeys(vars_) if v not in params]
    body = f"(when (and {' '.join(conds)}) {lit})" if conds else lit
    return f"(forall ({' '.join(q)}) {body})" if q else body


def export_domain_pddl(world: DomainWorld, goal: DGoal, *, name: str = "task") -> DomainPddl:
    """The PDDL domain of ``world``'s domain and the problem of reaching ``goal`` from its initial state."""
    w = _Writer(world)
    dom = world.domain
    actions_text: list[str] = []
    action_names: dict[str, str] = {}
    for sch in dom.actions:
        where = f"$.actions.{sch.name}"
        params = [p.name for p in sch.params]
        pre: list[str] = []
        for p in sch.params:
            for cat in [sorted(p.categories)] if p.categories else []:
                pre.append(w.cond(S.CategoryIs("$" + p.name, frozenset(cat)), where))
            pre += [w.cond(S.Affords("$" + p.name, a), where) for a in p.affordances]
        bound = set(params)
        for i, pc in enumerate(sch.pre):
            pw = f"{where}.pre[{i}]"
            if pc.when:
                wv = sorted(_free(S.AllOf(pc.when)) - bound)
                inner = frozenset(bound | set(wv))
                body = f"(imply (and {' '.join(w.cond(c, pw, inner) for c in pc.when)}) " \
                       f"{w.quantified(pc.require, bound | set(wv), pw)})"
                pre.append(f"(forall ({' '.join('?' + v for v in wv)}) {body})" if wv else body)
            elif isinstance(pc.require, S.Fact):
                new = _free(pc.require) - bound
                params += sorted(new)  # a witness the effects may use: an action parameter
                bound |= new
                pre.append(w.cond(pc.require, pw))
            else:
                pre.append(w.quantified(pc.require, bound, pw))
                if not isinstance(pc.require, S.Not):
                    new = _free(pc.require) - bound
                    params += sorted(new)
                    bound |= new
        pset = {"?" + p for p in params}
        w.params = set(params)
        effs = [_effect_text(v, c, lit, pset) for v, c, lit in w.effects(sch.effects, (), (), where)]
        aname = _ident(sch.name)
        if sch.name in dom.predicate_names():
            aname += "_act"  # PDDL readers keep one namespace for predicates and actions
        action_names[aname] = sch.name
        actions_text.append(
            f"  (:action {aname}\n    :parameters ({' '.join('?' + p for p in params)})\n"
            f"    :precondition (and {' '.join(pre)})\n    :effect (and {' '.join(effs)}))")
    preds = [f"({r} ?a ?b)" for r in sorted(dom.relations)] + [f"({s} ?a)" for s in sorted(dom.states)] + \
        ["(after ?a ?b)"] + [f"({p} ?a)" for p in sorted(w.statics)]
    consts = sorted({_ident(c) for c in w.constants} | {_ident(HAND)})
    domain_text = (f"; robosr domain {dom.name!r} (from {dom.source}), profile {dom.profile}\n"
                   f"(define (domain {_ident(dom.name)})\n  (:requirements :adl)\n"
                   f"  (:constants {' '.join(consts)})\n  (:predicates {' '.join(preds)})\n"
                   + "\n".join(actions_text) + ")\n")
    names = {_ident(n): n for n in world.names} | {_ident(HAND): HAND}
    for c in w.constants:
        names.setdefault(_ident(c), c)
    if len(names) != len(set(names.values())):
        raise PlanningError("two scene names map to the same PDDL name")
    init: set[str] = set()
    for f in world.initial.facts | world.static:
        init.add(f"({f[0]} {' '.join(_ident(a) for a in f[1:])})")
    for n in world.names:
        for pred in w.statics:
            if (pred.startswith("cat_") and _ident(world.category(n) or "") == pred[4:]) \
                    or (pred.startswith("aff_") and world.affords(n, pred[4:])) \
                    or (pred.startswith("name_has_") and pred[9:] in _ident(n)):
                init.add(f"({pred} {_ident(n)})")
    objects = sorted(set(names) - set(consts))
    problem = (f"(define (problem {_ident(name)})\n  (:domain {_ident(dom.name)})\n"
               f"  (:objects {' '.join(objects)})\n  (:init {' '.join(sorted(init))})\n"
               f"  (:goal {_goal(goal)}))\n")
    return DomainPddl(domain_text, problem, names, action_names)


def _goal(goal: DGoal) -> str:
    parts: list[str] = []
    for p in goal.parts:
        if isinstance(p, Lit):
            atom = f"({p.fact[0]} {' '.join(_ident(a) for a in p.fact[1:])})"
            parts.append(f"(not {atom})" if p.negated else atom)
        elif isinstance(p, Seq):
            parts += [f"({p.rel} {_ident(o)} {_ident(p.target)})" for g in p.groups for o in g]
            for i, early in enumerate(p.groups):
                for late in p.groups[i + 1:]:
                    parts += [f"(after {_ident(b)} {_ident(a)})" for a in early for b in late]
        elif isinstance(p, Alt):
            parts.append("(or " + " ".join(_goal(o) for o in p.options) + ")")
    return "(and " + " ".join(parts) + ")"


@dataclass(frozen=True, slots=True)
class FdResult:
    solved: bool
    actions: tuple[DAction, ...]
    seconds: float
    status: str


OPTIMAL_SEARCH = "astar(hmax())"  # admissible and, unlike LM-cut, defined with conditional effects


def solve_fd(world: DomainWorld, goal: DGoal, *, engine: str = "fast-downward",
             search: str = OPTIMAL_SEARCH, timeout: float | None = 60.0) -> FdResult:
    """Plan the exported PDDL text with unified-planning + Fast Downward.  The default search is
    A* with h^max: optimal, so plan lengths compare with robosr's A* (``fast-downward-opt``'s
    LM-cut refuses conditional effects)."""
    from robosr.planning.classical import _import_up, _private_translator_output

    shortcuts = _import_up()
    from unified_planning.io import PDDLReader
    from unified_planning.model.metrics import MinimizeSequentialPlanLength

    t0 = time.perf_counter()
    task = export_domain_pddl(world, goal)
    shortcuts.get_environment().credits_stream = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            problem: Any = PDDLReader().parse_problem_string(task.domain, task.problem)
    except Exception as exc:  # the reader raises several unrelated exception types
        raise BackendError(f"unified-planning cannot read the exported PDDL: {exc}") from exc
    problem.add_quality_metric(MinimizeSequentialPlanLength())
    try:
        with tempfile.TemporaryDirectory(prefix="robosr-fd-") as workdir, \
                shortcuts.OneshotPlanner(name=engine, params={"fast_downward_search_config": search}) as planner:
            _private_translator_output(planner, workdir)
            res = planner.solve(problem, timeout=timeout)
    except Exception as exc:
        raise BackendError(f"engine {engine!r} failed: {exc}") from exc
    status = res.status.name.lower()
    if res.plan is None:
        return FdResult(False, (), time.perf_counter() - t0, status)
    acts = tuple(task.action(a.action.name, [str(p.object().name) for p in a.actual_parameters], world)
                 for a in res.plan.actions)
    return FdResult(True, acts, time.perf_counter() - t0, status)


__all__ = ["DomainPddl", "FdResult", "export_domain_pddl", "solve_fd"]
