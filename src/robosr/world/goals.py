"""Goals over scene graphs and their evaluation with a per-condition breakdown.

A :class:`Goal` is a conjunction of conditions: required locations (with
quantified :class:`Selector` subjects, e.g. "every red cube is in blue_box"),
required open/closed states, forbidden locations ("no other object in
drawer_low"), alternatives (:class:`AnyOf`) and assignments of groups to
distinct targets ("each colour in its own drawer").  Goals are written with
names; :func:`ground` compiles them against a :class:`~robosr.world.model.World`
into integer atoms that evaluate in microseconds and give the planner an
admissible heuristic.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from robosr.errors import GoalError
from robosr.schema.graph import SceneGraph
from robosr.world.model import IN, ON, State, World

RELATIONS = ("in", "on", "at")  # "at": in or on


@dataclass(frozen=True, slots=True)
class Selector:
    """Objects picked by properties; resolved once on the task's initial scene.

    ``colour`` matches single-coloured objects of that colour (so ``yellow``
    does not pick ``white_yellow_mug``); ``family`` matches the GSR name family
    (``yellow_mug`` picks ``yellow_mug1``, ``yellow_mug2``, ...).
    """

    categories: tuple[str, ...] = ()
    colour: str | None = None
    family: str | None = None
    names: tuple[str, ...] | None = None  # None: no name filter; (): selects nothing
    located: tuple[str, str] | None = None  # (relation, target) in the initial scene
    exclude: tuple[str, ...] = ()
    exclude_categories: tuple[str, ...] = ()
    exclude_colours: tuple[str, ...] = ()  # single-coloured objects of these colours ("the cubes except the yellow ones")

    @property
    def filtered(self) -> bool:
        """Whether anything but ``names`` narrows the selection (a bare name list is not filtered)."""
        return bool(self.categories or self.colour or self.family or self.located or self.exclude
                    or self.exclude_categories or self.exclude_colours)

    def matches(self, graph: SceneGraph, node_id: str) -> bool:
        node = graph.node(node_id)
        if not node.affordances.movable or node_id in self.exclude:
            return False
        if self.names is not None and node_id not in self.names:
            return False
        if self.categories and node.category not in self.categories:
            return False
        if node.category in self.exclude_categories:
            return False
        if self.exclude_colours and len(node.colours) == 1 and node.colours[0] in self.exclude_colours:
            return False
        if self.colour is not None and node.colours != (self.colour,):
            return False
        if self.family is not None and node.attr("family") != self.family:
            return False
        if self.located is not None:
            loc = graph.location(node_id)
            rel, target = self.located
            if loc is None or loc.object != target or (rel != "at" and loc.relation != rel):
                return False
        return True

    def resolve(self, graph: SceneGraph) -> tuple[str, ...]:
        for n in self.names or ():
            if n not in graph:
                raise GoalError(f"selector names {n!r}, which is not in the scene")
        return tuple(n.id for n in graph.nodes if self.matches(graph, n.id))

    def describe(self) -> str:
        if self.names is not None and not (self.categories or self.colour or self.family):
            return ", ".join(self.names) if self.names else "nothing"
        parts = ["every"]
        if self.colour:
            parts.append(self.colour)
        if self.family:
            parts.append(self.family)
        parts.append("/".join(self.categories) if self.categories else ("" if self.family else "object"))
        if self.located:
            parts.append(f"initially {self.located[0]} {self.located[1]}")
        for c in self.exclude_colours:
            parts.append(f"except {c}")
        if self.exclude:
            parts.append(f"except {', '.join(self.exclude)}")
        return " ".join(p for p in parts if p)


Subject = str | Selector
Target = str | tuple[str, ...]


def _subject_text(s: Subject) -> str:
    return s if isinstance(s, str) else s.describe()


def _target_text(t: Target) -> str:
    return t if isinstance(t, str) else " or ".join(t)


@dataclass(frozen=True, slots=True)
class Located:
    """``subject`` (a name, or every object a selector picks) is ``relation`` ``target``."""

    subject: Subject
    relation: str
    target: Target

    def describe(self) -> str:
        return f"{_subject_text(self.subject)} {self.relation} {_target_text(self.target)}"


@dataclass(frozen=True, slots=True)
class NotLocated:
    """Forbidden: no object the subject picks is ``relation`` ``target``."""

    subject: Subject
    relation: str
    target: Target

    def describe(self) -> str:
        subject = _subject_text(self.subject).removeprefix("every ")  # "no object except x", not "no every ..."
        return f"no {subject} {self.relation} {_target_text(self.target)}"


@dataclass(frozen=True, slots=True)
class HasState:
    obj: str
    state: str  # "open" | "closed"

    def describe(self) -> str:
        return f"{self.obj} is {self.state}"


@dataclass(frozen=True, slots=True)
class Assignment:
    """Each group goes (whole) to one of ``targets``; with ``distinct`` no two groups share one."""

    groups: tuple[Subject, ...]
    relation: str
    targets: tuple[str, ...]
    distinct: bool = True

    def describe(self) -> str:
        gs = "; ".join(_subject_text(g) for g in self.groups)
        how = "each in a different one of" if self.distinct else "each in one of"
        return f"[{gs}] {how} {', '.join(self.targets)} ({self.relation})"


@dataclass(frozen=True, slots=True)
class AnyOf:
    alternatives: tuple[Goal, ...]

    def describe(self) -> str:
        return "any of: " + " | ".join(g.describe() for g in self.alternatives)


Condition = Located | NotLocated | HasState | Assignment | AnyOf


@dataclass(frozen=True, slots=True)
class Goal:
    conditions: tuple[Condition, ...]
    description: str = ""

    def describe(self) -> str:
        return self.description or "; ".join(c.describe() for c in self.conditions)


# -- evaluation results --------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class ConditionResult:
    """One condition's outcome.  ``constraint`` marks forbidden-relation conditions: they decide
    satisfaction but do not count towards progress (doing nothing must not earn progress)."""

    description: str
    satisfied: bool
    achieved: int
    total: int
    unmet: tuple[str, ...] = ()
    constraint: bool = False


@dataclass(frozen=True, slots=True)
class GoalEvaluation:
    satisfied: bool
    progress: float
    conditions: tuple[ConditionResult, ...]

    @property
    def unmet(self) -> tuple[str, ...]:
        return tuple(u for c in self.conditions for u in c.unmet)


# -- grounding ------------------------------------------------------------------------
def _codes(world: World, relation: str, targets: Sequence[str]) -> frozenset[int]:
    if relation not in RELATIONS:
        raise GoalError(f"goal relation {relation!r} is not one of {list(RELATIONS)}")
    out = set()
    for t in targets:
        i = world.index.get(t)
        if i is None:
            raise GoalError(f"goal target {t!r} is not in the scene")
        if relation in ("on", "at") or i == world.table:
            out.add(i * 4 + ON)
        if relation in ("in", "at") and i != world.table:
            out.add(i * 4 + IN)
    return frozenset(out)


def _objects(world: World, graph: SceneGraph, subject: Subject) -> tuple[int, ...]:
    if isinstance(subject, str):
        i = world.index.get(subject)
        if i is None:
            raise GoalError(f"goal object {subject!r} is not in the scene")
        return (i,)
    picked = subject.resolve(graph)
    missing = [n for n in picked if n not in world.index]
    if missing:  # selected on the initial scene, gone from this one
        raise GoalError(f"goal objects {missing} (selected on the initial scene) are not in the scene")
    return tuple(world.index[n] for n in picked)


def _targets(t: Target) -> tuple[str, ...]:
    return (t,) if isinstance(t, str) else tuple(t)


@dataclass(frozen=True, slots=True)
class _Loc:
    label: str
    objs: tuple[int, ...]
    codes: frozenset[int]
    negated: bool
    single_target: int  # index when exactly one target, else -1


@dataclass(frozen=True, slots=True)
class _St:
    label: str
    obj: int
    want_open: bool


@dataclass(frozen=True, slots=True)
class _Assign:
    label: str
    groups: tuple[tuple[int, ...], ...]
    targets: tuple[int, ...]
    codes: tuple[frozenset[int], ...]
    options: tuple[tuple[int, ...], ...]  # each: target position per group (-1: none left, never placed)


@dataclass(frozen=True, slots=True)
class _Any:
    label: str
    alternatives: tuple[GroundGoal, ...]


_Ground = _Loc | _St | _Assign | _Any


@dataclass(frozen=True, slots=True)
class GroundGoal:
    """A goal compiled against one world; evaluates states of that world."""

    world: World = field(repr=False, compare=False)
    parts: tuple[_Ground, ...]

    # -- fast checks ------------------------------------------------------------
    def satisfied(self, state: State) -> bool:
        loc, opened = state.loc, state.opened
        for p in self.parts:
            if isinstance(p, _Loc):
                codes = p.codes
                if p.negated:
                    if any(loc[o] in codes for o in p.objs):
                        return False
                elif not all(loc[o] in codes for o in p.objs):
                    return False
            elif isinstance(p, _St):
                if bool(opened >> p.obj & 1) != p.want_open:
                    return False
            elif isinstance(p, _Assign):
                if _assign_best(p, loc)[0] < sum(len(g) for g in p.groups):
                    return False
            elif not any(a.satisfied(state) for a in p.alternatives):
                return False
        return True

    def evaluate(self, state: State) -> GoalEvaluation:
        names = self.world.names
        loc, opened = state.loc, state.opened
        results: list[ConditionResult] = []
        for p in self.parts:
            if isinstance(p, _Loc):
                bad = [o for o in p.objs if (loc[o] in p.codes) == p.negated]
                results.append(ConditionResult(p.label, not bad, len(p.objs) - len(bad), len(p.objs),
                                               tuple(f"{p.label}: {names[o]}" for o in bad), p.negated))
            elif isinstance(p, _St):
                ok = bool(opened >> p.obj & 1) == p.want_open
                results.append(ConditionResult(p.label, ok, int(ok), 1, () if ok else (p.label,)))
            elif isinstance(p, _Assign):
                best, option = _assign_best(p, loc)
                total = sum(len(g) for g in p.groups)
                unmet: tuple[str, ...] = ()
                if best < total and option is not None:
                    unmet = tuple(
                        f"{names[o]} {'' if len(p.groups[gi]) == 1 else 'with its group '}to {names[p.targets[ti]]}"
                        if ti >= 0 else f"{names[o]}: no distinct target left for its group"
                        for gi, ti in enumerate(option) for o in p.groups[gi] if ti < 0 or loc[o] not in p.codes[ti]
                    )
                results.append(ConditionResult(p.label, best == total, best, total, unmet))
            else:
                evals = [a.evaluate(state) for a in p.alternatives]
                best_eval = max(evals, key=lambda e: (e.satisfied, e.progress))
                inner = [c for c in best_eval.conditions if not c.constraint] or list(best_eval.conditions)
                achieved = sum(c.achieved for c in inner)
                total = sum(c.total for c in inner)
                results.append(ConditionResult(p.label, best_eval.satisfied, achieved, total, best_eval.unmet))
        scored = [r for r in results if not r.constraint] or results
        total = sum(r.total for r in scored)
        achieved = sum(r.achieved for r in scored)
        sat = all(r.satisfied for r in results)
        return GoalEvaluation(sat, 1.0 if total == 0 else achieved / total, tuple(results))

    # -- admissible heuristic ------------------------------------------------------
    def heuristic(self, state: State) -> int:
        """A lower bound on the number of commands still needed (see :mod:`robosr.planning`)."""
        mm: set[int] = set()
        tg: set[int] = set()
        choices: list[list[tuple[frozenset[int], frozenset[int]]]] = []
        self._needs(state, mm, tg, choices)
        if not choices:
            return len(mm) + len(tg)
        combos = 1
        for c in choices:
            combos *= max(1, len(c))
        if combos <= 720:
            best = None
            for combo in itertools.product(*choices):
                m = set(mm)
                t = set(tg)
                for cm, ct in combo:
                    m |= cm
                    t |= ct
                v = len(m) + len(t)
                best = v if best is None or v < best else best
            return best if best is not None else len(mm) + len(tg)
        return max(min(len(mm | cm) + len(tg | ct) for cm, ct in c) for c in choices if c)

    def _needs(self, state: State, mm: set[int], tg: set[int],
               choices: list[list[tuple[frozenset[int], frozenset[int]]]]) -> None:
        w = self.world
        loc = state.loc
        for p in self.parts:
            if isinstance(p, _Loc):
                for o in p.objs:
                    if (loc[o] in p.codes) == p.negated:
                        _must_move(w, state, o, mm, tg)
                        if not p.negated and p.single_target >= 0:
                            _target_ready(w, state, p.single_target, mm, tg)
            elif isinstance(p, _St):
                if bool(state.opened >> p.obj & 1) != p.want_open:
                    tg.add(p.obj)
            elif isinstance(p, _Assign):
                opts = []
                for option in p.options:
                    m: set[int] = set()
                    t: set[int] = set()
                    for gi, ti in enumerate(option):
                        if ti < 0:  # can never be placed: no command helps, so nothing to count
                            continue
                        missing = [o for o in p.groups[gi] if loc[o] not in p.codes[ti]]
                        for o in missing:
                            _must_move(w, state, o, m, t)
                        if missing:
                            _target_ready(w, state, p.targets[ti], m, t)
                    opts.append((frozenset(m), frozenset(t)))
                choices.append(opts)
            else:
                opts = []
                for alt in p.alternatives:
                    m2: set[int] = set()
                    t2: set[int] = set()
                    sub: list[list[tuple[frozenset[int], frozenset[int]]]] = []
                    alt._needs(state, m2, t2, sub)
                    sub = [c for c in sub if c]
                    combos = 1
                    for c in sub:
                        combos *= len(c)
                    if not sub or combos > 720:
                        # too many nested combinations: leaving them out keeps a lower bound
                        opts.append((frozenset(m2), frozenset(t2)))
                        continue
                    # nested choices: each combination is an option of its own.  (Picking the
                    # cheapest nested option on its own is not admissible: a costlier one can
                    # overlap more with the alternative's other needs.)
                    for combo in itertools.product(*sub):
                        m3, t3 = set(m2), set(t2)
                        for cm, ct in combo:
                            m3 |= cm
                            t3 |= ct
                        opts.append((frozenset(m3), frozenset(t3)))
                choices.append(opts)


def _must_move(w: World, state: State, o: int, mm: set[int], tg: set[int], depth: int = 0) -> None:
    """``o`` must move: it, whatever is on it, and what keeps its container shut or blocked."""
    if o in mm or depth > w.n:
        return
    mm.add(o)
    loc = state.loc
    code_on = o * 4 + ON
    for j, c in enumerate(loc):
        if c == code_on:
            _must_move(w, state, j, mm, tg, depth + 1)
    c = loc[o]
    if c >= 0 and c & 3 == IN:
        p = c >> 2
        if p < w.n and p != w.table:
            if w.openable[p] and not state.opened >> p & 1:
                tg.add(p)
            pc = p * 4 + ON
            for j, cj in enumerate(loc):
                if cj == pc:
                    _must_move(w, state, j, mm, tg, depth + 1)
            if w.is_drawer[p]:
                for d in w.above[p]:
                    if state.opened >> d & 1:
                        tg.add(d)


def _target_ready(w: World, state: State, t: int, mm: set[int], tg: set[int]) -> None:
    """Before anything arrives at ``t``: it must be open, uncovered, and (drawers) unblocked."""
    if t == w.table:
        return
    if w.closable_target[t] and not state.opened >> t & 1:
        tg.add(t)
    tc = t * 4 + ON
    for j, c in enumerate(state.loc):
        if c == tc:
            _must_move(w, state, j, mm, tg)
    if w.is_drawer[t]:
        for d in w.above[t]:
            if state.opened >> d & 1:
                tg.add(d)


def _assign_best(p: _Assign, loc: tuple[int, ...]) -> tuple[int, tuple[int, ...] | None]:
    best, best_opt = -1, None
    for option in p.options:
        placed = sum(1 for gi, ti in enumerate(option) if ti >= 0 for o in p.groups[gi] if loc[o] in p.codes[ti])
        if placed > best:
            best, best_opt = placed, option
    return max(best, 0), best_opt


def ground(goal: Goal, world: World, initial: SceneGraph | None = None) -> GroundGoal:
    """Compile ``goal`` for ``world``; selectors resolve on ``initial`` (default: the world's graph)."""
    graph = initial if initial is not None else world.base
    parts: list[_Ground] = []
    for c in goal.conditions:
        if isinstance(c, Located | NotLocated):
            targets = _targets(c.target)
            objs = _objects(world, graph, c.subject)
            single = world.index[targets[0]] if len(targets) == 1 and targets[0] in world.index else -1
            parts.append(_Loc(c.describe(), objs, _codes(world, c.relation, targets), isinstance(c, NotLocated),
                              single))
        elif isinstance(c, HasState):
            i = world.index.get(c.obj)
            if i is None:
                raise GoalError(f"goal object {c.obj!r} is not in the scene")
            if not world.openable[i]:
                raise GoalError(f"goal asks {c.obj!r} to be {c.state}, but it has no open/closed state")
            if c.state not in ("open", "closed"):
                raise GoalError(f"goal state {c.state!r} must be 'open' or 'closed'")
            parts.append(_St(c.describe(), i, c.state == "open"))
        elif isinstance(c, Assignment):
            groups = tuple(_objects(world, graph, g) for g in c.groups)
            codes = tuple(_codes(world, c.relation, (t,)) for t in c.targets)
            tidx = tuple(world.index[t] for t in c.targets)
            k = len(c.targets)
            if c.distinct:
                # more groups than targets (4 colours, 3 drawers) is unsatisfiable, but still scores:
                # the groups left without a target (-1) count as not placed
                spare = [-1] * max(0, len(groups) - k)
                options = tuple(dict.fromkeys(itertools.permutations([*range(k), *spare], len(groups))))
            else:
                options = tuple(itertools.product(range(k), repeat=len(groups)))
            if len(options) > 40320:
                raise GoalError(f"assignment has {len(options)} options; at most 40320 are supported")
            parts.append(_Assign(c.describe(), groups, tidx, codes, options))
        elif isinstance(c, AnyOf):
            if not c.alternatives:
                raise GoalError("AnyOf needs at least one alternative")
            parts.append(_Any(c.describe(), tuple(ground(a, world, graph) for a in c.alternatives)))
        else:  # pragma: no cover - type guard
            raise GoalError(f"unknown goal condition {c!r}")
    return GroundGoal(world, tuple(parts))


def evaluate(goal: Goal, graph: SceneGraph, initial: SceneGraph | None = None) -> GoalEvaluation:
    """Evaluate ``goal`` on ``graph``; selectors resolve on ``initial`` (default ``graph``)."""
    world = World(graph)
    return ground(goal, world, initial if initial is not None else graph).evaluate(world.initial)


def goal_objects(goal: Goal, graph: SceneGraph) -> tuple[str, ...]:
    """Every object name a goal mentions or selects (subjects and targets), in scene order."""
    seen: set[str] = set()

    def add_subject(s: Subject) -> None:
        seen.update((s,) if isinstance(s, str) else s.resolve(graph))

    def walk(g: Goal) -> None:
        for c in g.conditions:
            if isinstance(c, Located | NotLocated):
                add_subject(c.subject)
                seen.update(_targets(c.target))
            elif isinstance(c, HasState):
                seen.add(c.obj)
            elif isinstance(c, Assignment):
                for grp in c.groups:
                    add_subject(grp)
                seen.update(c.targets)
            else:
                for a in c.alternatives:
                    walk(a)

    walk(goal)
    return tuple(n for n in graph.ids if n in seen)


def conjunction(conditions: Iterable[Condition], description: str = "") -> Goal:
    return Goal(tuple(conditions), description)
