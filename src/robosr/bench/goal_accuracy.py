"""Goal accuracy: is a parsed goal the evaluator's goal on the task's scene?  A pure function.

Both goals are grounded on the initial scene, then compared in a canonical form -- per-object facts
(``x in/on/at {targets}``, forbidden facts over non-empty selections), states, assignments as sets of
object groups, any-of as a set of canonical alternatives, all order-free.  Where the forms differ,
a semantic check decides: each goal must hold on the other's optimal (A*) final state.  Reports use
it to separate Goal Understanding Errors (``wrong``/``not_parsed``) from planning errors.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from robosr.errors import GoalError
from robosr.planning.search import PlanStatus, plan
from robosr.schema.graph import SceneGraph
from robosr.world.goals import AnyOf, Assignment, Goal, HasState, Located, NotLocated, Subject, ground
from robosr.world.model import State, World

Canon = frozenset[tuple[object, ...]]


class GoalMatch(StrEnum):
    EXACT = "exact"  # same canonical form
    EQUIVALENT = "equivalent"  # different form, each holds on the other's optimal final state
    WRONG = "wrong"  # a Goal Understanding Error
    NOT_PARSED = "not_parsed"  # the parser refused
    UNGROUNDED = "ungrounded"  # the parsed goal does not compile on the scene


@dataclass(frozen=True, slots=True)
class GoalAccuracy:
    match: GoalMatch
    detail: str = ""

    @property
    def correct(self) -> bool:
        return self.match in (GoalMatch.EXACT, GoalMatch.EQUIVALENT)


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


def _final(world: World, goal: Goal, graph: SceneGraph, max_expansions: int) -> State | None:
    g = ground(goal, world, graph)
    res = plan(world, g, world.initial, max_expansions=max_expansions)
    if res.status is not PlanStatus.SOLVED:
        return None
    s = world.initial
    for a in res.actions:
        s = world.apply(s, a).state
    return s


def goal_accuracy(parsed: Goal | None, reference: Goal, graph: SceneGraph, *,
                  max_expansions: int = 100_000) -> GoalAccuracy:
    """Compare ``parsed`` (``None``: the parser refused) with the evaluator's ``reference`` on ``graph``."""
    if parsed is None:
        return GoalAccuracy(GoalMatch.NOT_PARSED)
    world = World(graph)
    try:
        gp = ground(parsed, world, graph)
    except GoalError as exc:
        return GoalAccuracy(GoalMatch.UNGROUNDED, str(exc))
    gr = ground(reference, world, graph)
    if canonical(parsed, graph) == canonical(reference, graph):
        return GoalAccuracy(GoalMatch.EXACT)
    fr = _final(world, reference, graph, max_expansions)
    fp = _final(world, parsed, graph, max_expansions)
    if fr is None or fp is None:
        return GoalAccuracy(GoalMatch.WRONG, "no optimal final state to compare on")
    if gp.satisfied(fr) and gr.satisfied(fp):
        return GoalAccuracy(GoalMatch.EQUIVALENT)
    return GoalAccuracy(GoalMatch.WRONG, "the parsed goal does not hold on the evaluator's optimal final state"
                        if not gp.satisfied(fr) else "the evaluator's goal does not hold on the parsed goal's plan")
