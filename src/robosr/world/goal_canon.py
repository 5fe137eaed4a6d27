"""The order-free canonical form of a goal: two goals mean the same on a scene when their forms are equal.

Selectors are resolved on the scene, conditions sorted into a set, any-of alternatives a set of sets,
assignments with one target (or one non-distinct group) expanded into plain locations.  Used by the
interpreter's self-check and by the goal-accuracy metric (``robosr.bench.goal_accuracy``).
"""

from __future__ import annotations

from robosr.schema.graph import SceneGraph
from robosr.world.goals import AnyOf, Assignment, Goal, HasState, Located, NotLocated, Subject

Canon = frozenset[tuple[object, ...]]


def _objs(s: Subject, graph: SceneGraph) -> frozenset[str]:
    return frozenset((s,) if isinstance(s, str) else s.resolve(graph))


def canonical(goal: Goal, graph: SceneGraph) -> Canon:
    """The order-free canonical form of ``goal`` with selectors resolved on ``graph``."""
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
            if len(c.targets) == 1 or (len(groups) == 1 and not c.distinct):
                for grp in groups:  # one target: a plain location for every member
                    for x in grp:
                        out.add(("at", x, c.relation, frozenset(c.targets)))
            else:
                out.add(("assign", groups, c.relation, frozenset(c.targets), c.distinct and len(groups) > 1))
        elif isinstance(c, AnyOf):
            alts = frozenset(canonical(a, graph) for a in c.alternatives)
            if len(alts) == 1:
                out |= next(iter(alts))
            else:
                out.add(("any", alts))
    return frozenset(out)


def same_goal(a: Goal, b: Goal, graph: SceneGraph) -> bool:
    return canonical(a, graph) == canonical(b, graph)


__all__ = ["Canon", "canonical", "same_goal"]
