"""Canonical form of a goal, to check that two goals (say, the interpreter's and the evaluator's) mean the same."""

from __future__ import annotations

from robosr.schema.graph import SceneGraph
from robosr.world.goals import AnyOf, Assignment, Goal, HasState, Located, NotLocated, Subject

Signature = frozenset[tuple[object, ...]]


def _objs(subject: Subject, graph: SceneGraph) -> frozenset[str]:
    return frozenset((subject,) if isinstance(subject, str) else subject.resolve(graph))


def goal_signature(goal: Goal, graph: SceneGraph) -> Signature:
    """Per-object facts the goal demands, with selectors resolved on ``graph`` (order-free)."""
    out: set[tuple[object, ...]] = set()
    for c in goal.conditions:
        if isinstance(c, Located | NotLocated):
            targets = frozenset((c.target,) if isinstance(c.target, str) else c.target)
            tag = "at" if isinstance(c, Located) else "not_at"
            for x in _objs(c.subject, graph):
                out.add((tag, x, c.relation, targets))
        elif isinstance(c, HasState):
            out.add(("state", c.obj, c.state))
        elif isinstance(c, Assignment):
            groups = frozenset(_objs(g, graph) for g in c.groups)
            out.add(("assign", groups, c.relation, frozenset(c.targets), c.distinct))
        elif isinstance(c, AnyOf):
            out.add(("any", frozenset(goal_signature(a, graph) for a in c.alternatives)))
    # "no X at d" over an empty selection demands nothing
    return frozenset(s for s in out if not (s[0] == "not_at" and not s[1]))


def same_goal(a: Goal, b: Goal, graph: SceneGraph) -> bool:
    return goal_signature(a, graph) == goal_signature(b, graph)
