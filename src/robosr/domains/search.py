"""Optimal planning over a :class:`DomainWorld`: A* with the schema-derived heuristic, and BFS.

Every action costs 1 and :func:`robosr.domains.goals.heuristic` never
overestimates, so A* returns a shortest plan; :func:`bfs` is the ground truth the
tests compare it with.  Actions are every grounding whose parameter types and
static preconditions hold (:meth:`DomainWorld.ground_actions`); actions that
leave the state unchanged are skipped.
"""

from __future__ import annotations

import heapq
import itertools
import time
from collections import deque
from dataclasses import dataclass

from robosr.domains.goals import INF, DGoal, effect_bounds, heuristic
from robosr.domains.world import DAction, DomainWorld, DState
from robosr.planning.search import PlanStatus


@dataclass(frozen=True, slots=True)
class DomainPlan:
    status: PlanStatus
    actions: tuple[DAction, ...]
    texts: tuple[str, ...]
    expanded: int
    seconds: float

    @property
    def solved(self) -> bool:
        return self.status is PlanStatus.SOLVED

    @property
    def length(self) -> int:
        return len(self.actions)


def _path(world: DomainWorld, parent: dict[DState, tuple[DState, DAction]], s: DState) -> tuple[DAction, ...]:
    out: list[DAction] = []
    while s in parent:
        s, a = parent[s]
        out.append(a)
    return tuple(reversed(out))


def _result(world: DomainWorld, status: PlanStatus, acts: tuple[DAction, ...], expanded: int, t0: float) -> DomainPlan:
    return DomainPlan(status, acts, tuple(world.text(a) for a in acts), expanded, time.perf_counter() - t0)


def plan(world: DomainWorld, goal: DGoal, start: DState | None = None, *, max_expansions: int = 200_000) -> DomainPlan:
    """Shortest action sequence from ``start`` (default: the initial state) to ``goal``."""
    t0 = time.perf_counter()
    s0 = world.initial if start is None else start
    bounds = effect_bounds(world.domain)
    actions = world.ground_actions()
    counter = itertools.count()
    best: dict[DState, int] = {s0: 0}
    parent: dict[DState, tuple[DState, DAction]] = {}
    h0 = heuristic(goal, world, s0, bounds)
    heap = [(h0, 0, next(counter), s0)] if h0 < INF else []
    expanded = 0
    while heap:
        _f, neg_g, _, s = heapq.heappop(heap)
        g = -neg_g
        if best.get(s, 1 << 30) < g:
            continue
        if goal.satisfied(world, s):
            return _result(world, PlanStatus.SOLVED, _path(world, parent, s), expanded, t0)
        expanded += 1
        if expanded > max_expansions:
            return _result(world, PlanStatus.LIMIT, (), expanded, t0)
        for a in actions:
            out = world.apply(s, a)
            if not out.ok or out.state == s or best.get(out.state, 1 << 30) <= g + 1:
                continue
            h = heuristic(goal, world, out.state, bounds)
            if h >= INF:
                continue
            best[out.state] = g + 1
            parent[out.state] = (s, a)
            heapq.heappush(heap, (g + 1 + h, -(g + 1), next(counter), out.state))
    return _result(world, PlanStatus.UNSOLVABLE, (), expanded, t0)


def bfs(world: DomainWorld, goal: DGoal, start: DState | None = None, *, max_states: int = 200_000) -> DomainPlan:
    """Breadth-first search: shortest plans with no heuristic (the ground truth for A*)."""
    t0 = time.perf_counter()
    s0 = world.initial if start is None else start
    actions = world.ground_actions()
    parent: dict[DState, tuple[DState, DAction]] = {}
    seen = {s0}
    queue = deque([s0])
    expanded = 0
    while queue:
        s = queue.popleft()
        if goal.satisfied(world, s):
            return _result(world, PlanStatus.SOLVED, _path(world, parent, s), expanded, t0)
        expanded += 1
        if len(seen) > max_states:
            return _result(world, PlanStatus.LIMIT, (), expanded, t0)
        for a in actions:
            out = world.apply(s, a)
            if out.ok and out.state not in seen:
                seen.add(out.state)
                parent[out.state] = (s, a)
                queue.append(out.state)
    return _result(world, PlanStatus.UNSOLVABLE, (), expanded, t0)


__all__ = ["DomainPlan", "bfs", "plan"]
