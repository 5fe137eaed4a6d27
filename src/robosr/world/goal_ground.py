"""Goal text against a scene: name grounding with precise problems, and the compact (selector) form.

Split from :mod:`robosr.world.goal_text` (syntax) because these read a scene graph.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from robosr.schema.graph import SceneGraph
from robosr.world.goal_text import ONLY_EXCLUDED_CATEGORIES, GoalGroundingError, GroundingProblem, ProblemKind
from robosr.world.goals import AnyOf, Assignment, Condition, Goal, HasState, Located, NotLocated, Selector, Subject


def _resolver(graph: SceneGraph, problems: list[GroundingProblem]) -> Callable[[str], str]:
    ids = graph.ids

    def resolve(name: str) -> str:
        if name in graph:
            return name
        cands = tuple(i for i in ids if i.endswith("/" + name))
        if len(cands) == 1:
            return cands[0]
        kind = ProblemKind.AMBIGUOUS_NAME if cands else ProblemKind.UNKNOWN_NAME
        p = GroundingProblem(kind, name, cands)
        if p not in problems:
            problems.append(p)
        return name

    return resolve


def ground_names(goal: Goal, graph: SceneGraph) -> Goal:
    """``goal`` with every name checked against ``graph`` (unique ``/suffix`` names completed).

    Raises :class:`~robosr.world.goal_text.GoalGroundingError` listing every unknown or ambiguous name,
    every state on something that cannot open, every fixed object given as a subject and every
    location selector that selects nothing.
    """
    problems: list[GroundingProblem] = []
    res = _resolver(graph, problems)

    def subject(s: Subject, must_select: bool) -> Subject:
        if isinstance(s, str):
            n = res(s)
            if n in graph and not graph.node(n).affordances.movable:
                problems.append(GroundingProblem(ProblemKind.NOT_MOVABLE, n))
            return n
        out = replace(s, names=tuple(res(n) for n in s.names) if s.names is not None else None,
                      exclude=tuple(res(n) for n in s.exclude),
                      located=(s.located[0], res(s.located[1])) if s.located else None)
        if out.names:
            for n in out.names:
                if n in graph and not graph.node(n).affordances.movable:
                    problems.append(GroundingProblem(ProblemKind.NOT_MOVABLE, n))
        if must_select and all(n in graph for n in (out.names or ())) and \
                (out.located is None or out.located[1] in graph) and not out.resolve(graph):
            problems.append(GroundingProblem(ProblemKind.EMPTY_SELECTION, out.describe()))
        return out

    def container(rel: str, targets: tuple[str, ...], subjects: Subject) -> None:
        inside = _subject_objects(subjects)
        for t in targets:
            if t in graph and ((rel == "in" and t != "table" and not graph.node(t).affordances.container)
                               or t in inside):
                problems.append(GroundingProblem(ProblemKind.NOT_A_CONTAINER, t))

    def cond(c: Condition) -> Condition:
        if isinstance(c, Located | NotLocated):
            tgt = res(c.target) if isinstance(c.target, str) else tuple(res(t) for t in c.target)
            if tgt == () and isinstance(c, Located):
                problems.append(GroundingProblem(ProblemKind.TOO_FEW_TARGETS, "{}"))
            subj = subject(c.subject, isinstance(c, Located))
            if isinstance(c, Located):
                container(c.relation, (tgt,) if isinstance(tgt, str) else tgt, subj)
            return type(c)(subj, c.relation, tgt)
        if isinstance(c, HasState):
            n = res(c.obj)
            if n in graph and not graph.node(n).affordances.openable:
                problems.append(GroundingProblem(ProblemKind.NOT_OPENABLE, n))
            return HasState(n, c.state)
        if isinstance(c, Assignment):
            groups = tuple(subject(g, True) for g in c.groups)
            targets = tuple(res(t) for t in c.targets)
            for g in groups:
                container(c.relation, targets, g)
            if len(groups) > len(set(targets)) if c.distinct else not targets:
                problems.append(GroundingProblem(ProblemKind.TOO_FEW_TARGETS, "{" + ", ".join(targets) + "}",
                                                 tuple(g if isinstance(g, str) else g.describe() for g in groups)))
            return Assignment(groups, c.relation, targets, c.distinct)
        return AnyOf(tuple(Goal(tuple(cond(x) for x in a.conditions)) for a in c.alternatives))

    def _subject_objects(s: Subject) -> set[str]:
        if isinstance(s, str):
            return {s}
        return set(s.names or ())

    out = Goal(tuple(cond(c) for c in goal.conditions), goal.description)
    if problems:
        raise GoalGroundingError(problems)
    return out


def _short(graph: SceneGraph, name: str) -> str:
    """The last path segment when it names ``name`` uniquely in ``graph``."""
    tail = name.rsplit("/", 1)[-1]
    if tail == name or tail in graph:
        return name
    return tail if sum(1 for i in graph.ids if i.endswith("/" + tail)) == 1 else name


def _lift(graph: SceneGraph, names: tuple[str, ...]) -> Subject:
    """The shortest selector picking exactly ``names`` on ``graph`` (else the names)."""
    if len(names) == 1:
        return _short(graph, names[0])
    want = set(names)
    movable = [n for n in graph.nodes if n.affordances.movable]
    cats = sorted({n.category for n in movable if n.id in want})
    colours = sorted({c for n in movable if n.id in want for c in n.colours})
    cands: list[Selector] = []
    if len(cats) <= 2:
        cands.append(Selector(categories=tuple(cats)))
        cands += [Selector(categories=tuple(cats), colour=c) for c in colours]
        others = sorted({c for n in movable if n.category in cats and n.id not in want for c in n.colours})
        cands += [Selector(categories=tuple(cats), exclude_colours=(c,)) for c in others]
    for s in cands:
        if set(s.resolve(graph)) == want:
            return s
    return Selector(names=tuple(_short(graph, n) for n in names))


def compact_goal(goal: Goal, graph: SceneGraph) -> Goal:
    """An equivalent goal on ``graph`` that is short to write: selectors for name lists, short names.

    ``ground_names(compact_goal(g, graph), graph)`` selects the same objects as ``g`` on ``graph``.
    """

    def subject(s: Subject, lift: bool = True) -> Subject:
        if isinstance(s, str):
            return _short(graph, s)
        if not s.filtered and s.names:
            return _lift(graph, s.names) if lift else Selector(names=tuple(_short(graph, n) for n in s.names))
        return replace(s, exclude=tuple(_short(graph, n) for n in s.exclude),
                       located=(s.located[0], _short(graph, s.located[1])) if s.located else None)

    def cond(c: Condition) -> Condition:
        if isinstance(c, Located | NotLocated):
            tgt = _short(graph, c.target) if isinstance(c.target, str) else tuple(_short(graph, t) for t in c.target)
            return type(c)(subject(c.subject), c.relation, tgt)
        if isinstance(c, HasState):
            return HasState(_short(graph, c.obj), c.state)
        if isinstance(c, Assignment):
            return Assignment(tuple(subject(g, lift=False) for g in c.groups), c.relation,
                              tuple(_short(graph, t) for t in c.targets), c.distinct)
        return AnyOf(tuple(Goal(_only_order(tuple(cond(x) for x in a.conditions))) for a in c.alternatives))

    return Goal(_only_order(tuple(cond(c) for c in goal.conditions)), goal.description)


def _members(a: Assignment) -> tuple[str, ...] | None:
    out: list[str] = []
    for g in a.groups:
        if isinstance(g, str):
            out.append(g)
        elif g.names is not None and not g.filtered:
            out += g.names
        else:
            return None
    return tuple(dict.fromkeys(out))


def _only_order(conds: tuple[Condition, ...]) -> tuple[Condition, ...]:
    """Write "nothing else at the assignment's targets" in the order the goal text's ``only`` expands to."""
    out = list(conds)
    for a in conds:
        if not isinstance(a, Assignment) or not a.distinct or (members := _members(a)) is None:
            continue
        for i, c in enumerate(out):
            if (isinstance(c, NotLocated) and isinstance(c.subject, Selector) and c.relation == "at"
                    and c.subject.names is None and not (c.subject.categories or c.subject.colour
                                                         or c.subject.family or c.subject.located)
                    and c.subject.exclude_categories == ONLY_EXCLUDED_CATEGORIES
                    and set(c.subject.exclude) == set(members) and c.target in a.targets):
                out[i] = NotLocated(Selector(exclude=members, exclude_categories=ONLY_EXCLUDED_CATEGORIES), "at",
                                    c.target)
        k = out.index(a)
        rest = [c for c in out if c is not a]
        wanted = [NotLocated(Selector(exclude=members, exclude_categories=ONLY_EXCLUDED_CATEGORIES), "at", t)
                  for t in a.targets]
        if all(w in rest for w in wanted):  # move them right after the assignment
            rest = [c for c in rest if c not in wanted]
            out = rest[:k] + [a, *wanted] + rest[k:]
    return tuple(out)
