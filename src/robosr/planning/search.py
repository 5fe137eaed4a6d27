"""A* over world-model states with an admissible heuristic: shortest valid command sequences.

Optimality.  Every command costs 1 and :meth:`GroundGoal.heuristic` never
overestimates (each object it counts must move at least once and each
openable it counts must be toggled at least once), so A* returns a shortest
plan.  To keep branching small, objects are moved only to the table or to a
location the goal names: moving anything elsewhere is dominated by moving it
to the table (the table is never closed, covered, full or blocked, and a
parked object blocks nothing there).  That argument fails only when the goal
forbids locations on the table, so such goals search every target.
"""

from __future__ import annotations

import heapq
import itertools
import time
from dataclasses import dataclass
from enum import StrEnum

from robosr.schema.graph import SceneGraph
from robosr.world.commands import Command
from robosr.world.goals import Goal, GroundGoal, _Any, _Assign, _Loc, ground
from robosr.world.model import CLOSE_V, IN, MOVE, ON, OPEN_V, Action, State, World


class PlanStatus(StrEnum):
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"  # search space exhausted: no plan exists
    LIMIT = "limit"  # expansion budget exhausted


@dataclass(frozen=True, slots=True)
class PlanResult:
    status: PlanStatus
    actions: tuple[Action, ...]
    commands: tuple[Command, ...]
    expanded: int
    generated: int
    seconds: float

    @property
    def solved(self) -> bool:
        return self.status is PlanStatus.SOLVED

    @property
    def texts(self) -> tuple[str, ...]:
        return tuple(str(c) for c in self.commands)

    @property
    def length(self) -> int:
        return len(self.actions)


def _goal_targets(g: GroundGoal, out: dict[int, set[tuple[int, int]]], forbid_table: list[bool]) -> None:
    w = g.world
    for p in g.parts:
        if isinstance(p, _Loc):
            if p.negated:
                if any(c >> 2 == w.table for c in p.codes):
                    forbid_table[0] = True
                continue
            for o in p.objs:
                out.setdefault(o, set()).update((c >> 2, c & 3) for c in p.codes)
        elif isinstance(p, _Assign):
            for grp in p.groups:
                for o in grp:
                    for codes in p.codes:
                        out.setdefault(o, set()).update((c >> 2, c & 3) for c in codes)
        elif isinstance(p, _Any):
            for alt in p.alternatives:
                _goal_targets(alt, out, forbid_table)


def candidate_actions(world: World, goal: GroundGoal) -> tuple[Action, ...]:
    """The (state-independent) actions the search tries; see the module docstring."""
    targets: dict[int, set[tuple[int, int]]] = {}
    forbid = [False]
    _goal_targets(goal, targets, forbid)
    acts: list[Action] = []
    for z in range(world.n):
        if world.openable[z]:
            acts.append(Action(OPEN_V, z))
            acts.append(Action(CLOSE_V, z))
    for x in range(world.n):
        if not world.movable[x]:
            continue
        if forbid[0]:
            dests = {(y, r) for y in range(world.n) if y != x for r in (IN, ON)}
        else:
            dests = set(targets.get(x, ()))
        if world.table >= 0:
            dests.add((world.table, ON))
        for y, r in sorted(dests):
            if y != x and (y != world.table or r == ON):
                acts.append(Action(MOVE, x, y, r))
    return tuple(acts)


def plan(
    world: World,
    goal: GroundGoal,
    start: State | None = None,
    *,
    max_expansions: int = 200_000,
) -> PlanResult:
    """Shortest command sequence from ``start`` (default: the world's initial state) to ``goal``."""
    t0 = time.perf_counter()
    s0 = world.initial if start is None else start
    if goal.satisfied(s0):
        return PlanResult(PlanStatus.SOLVED, (), (), 0, 0, time.perf_counter() - t0)
    actions = candidate_actions(world, goal)
    apply = world.apply
    h = goal.heuristic
    counter = itertools.count()
    best_g: dict[State, int] = {s0: 0}
    parent: dict[State, tuple[State, Action]] = {}
    heap: list[tuple[int, int, int, State]] = [(h(s0), 0, next(counter), s0)]
    expanded = generated = 0
    while heap:
        _f, neg_g, _, s = heapq.heappop(heap)
        g = -neg_g
        if best_g.get(s, 1 << 30) < g:
            continue
        if goal.satisfied(s):
            path: list[Action] = []
            while s in parent:
                s, a = parent[s]
                path.append(a)
            path.reverse()
            return PlanResult(PlanStatus.SOLVED, tuple(path), tuple(world.command(a) for a in path), expanded,
                              generated, time.perf_counter() - t0)
        expanded += 1
        if expanded > max_expansions:
            return PlanResult(PlanStatus.LIMIT, (), (), expanded, generated, time.perf_counter() - t0)
        g1 = g + 1
        for a in actions:
            out = apply(s, a)
            if not out.ok or out.state == s:
                continue
            s1 = out.state
            generated += 1
            if best_g.get(s1, 1 << 30) <= g1:
                continue
            best_g[s1] = g1
            parent[s1] = (s, a)
            heapq.heappush(heap, (g1 + h(s1), -g1, next(counter), s1))
    return PlanResult(PlanStatus.UNSOLVABLE, (), (), expanded, generated, time.perf_counter() - t0)


def plan_graph(graph: SceneGraph, goal: Goal, *, initial: SceneGraph | None = None,
               max_expansions: int = 200_000) -> PlanResult:
    """Plan from ``graph`` to ``goal`` (selectors resolve on ``initial``, default ``graph``)."""
    world = World(graph)
    return plan(world, ground(goal, world, initial), max_expansions=max_expansions)
