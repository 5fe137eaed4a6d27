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
from robosr.world.goal_canon import canonical
from robosr.world.goals import Goal, ground
from robosr.world.model import State, World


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
