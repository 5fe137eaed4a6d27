"""A* planning: valid, goal-reaching and optimal plans; honest failure; an admissible heuristic.

Optimality is checked against brute force: the whole reachable state space of a small random
scene under the *full* action set (every object x every target x in/on, every open/close) is
enumerated, and exact goal distances come from a backward BFS.  The planner prunes its action
set (module docstring of robosr.planning.search), so this also checks that the pruning never
loses a shorter plan or a solvable task.
"""

from __future__ import annotations

import functools
import random
from collections import deque
from dataclasses import dataclass

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosr.planning.search import PlanStatus, candidate_actions, plan, plan_graph
from robosr.schema.graph import SceneGraph
from robosr.schema.wire import from_wire
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.world.goals import AnyOf, Assignment, Goal, GroundGoal, HasState, Located, NotLocated, Selector, ground
from robosr.world.model import State, World
from tests.corpus import CORPUS, replay
from tests.scenes import all_actions, random_scene

SAMPLE = load_gsr_tasks(sample_configs_path())

# Hand-derived optimal lengths of the nine sample configs (moves + opens/closes that cannot be avoided):
OPTIMAL_SAMPLE_LENGTHS = {
    1: 6,  # six red cubes
    18: 5,  # five red mugs
    59: 4,  # five yellow mugs, one already in red_box (white_yellow_mug is not one of them)
    61: 7,  # open the lid box + six red cubes
    88: 5,  # blue_box off red_box + four blue mugs
    111: 7,  # open the middle drawer, close the high one (drawer rule) + five mugs
    131: 8,  # unstack blue_box and red_box + six objects
    141: 7,  # unstack yellow_box and red_box, open two drawers + three items
    180: 10,  # red_box off blue_box, open three drawers + six objects
}


def _check_plan(world: World, goal: GroundGoal, texts: tuple[str, ...]) -> None:
    run = replay(world, texts)
    assert run.ok, [o.message for o in run.outcomes]
    assert goal.satisfied(run.final)


@pytest.mark.parametrize("task", SAMPLE, ids=lambda t: str(t.number))
def test_sample_configs(task) -> None:  # type: ignore[no-untyped-def]
    world = World(task.graph)
    goal = ground(task.goal, world)
    result = plan(world, goal)
    assert result.status is PlanStatus.SOLVED
    _check_plan(world, goal, result.texts)
    assert result.length == OPTIMAL_SAMPLE_LENGTHS[task.number]
    assert result.texts == tuple(str(c) for c in result.commands)


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_corpus_tasks(name: str) -> None:
    task = CORPUS[name]
    result = plan_graph(task.graph(), task.goal)
    assert result.solved and result.length == len(task.plan)
    _check_plan(task.world(), task.ground_goal(), result.texts)


def test_unsolvable_and_limit() -> None:
    # 8 objects cannot all be in a box that holds 7
    cubes = [f"red_cube{k}" for k in range(1, 9)]
    g = from_wire(["table", "blue_box", *cubes], ["blue_box(on)table", *(f"{c}(on)table" for c in cubes)])
    goal = Goal((Located(Selector(family="red_cube"), "in", "blue_box"),))
    limited = plan_graph(g, goal, max_expansions=50)
    assert limited.status is PlanStatus.LIMIT and limited.actions == () and not limited.solved
    small = from_wire(["table", "plate", "red_cube1", "red_cube2"],
                      ["plate(on)table", "red_cube1(on)table", "red_cube2(on)table"])
    none = plan_graph(small, Goal((Located(Selector(family="red_cube"), "in", "plate"),)))
    assert none.status is PlanStatus.UNSOLVABLE and none.actions == () and none.commands == ()
    # a box can never go into a drawer
    cab = CORPUS["drawer_target"]
    g2 = from_wire([*cab.nodes, "red_box"], [*cab.edges, "red_box(on)table"])
    assert plan_graph(g2, Goal((Located("red_box", "in", "short_cabinet/drawer_low"),))).status is PlanStatus.UNSOLVABLE


def test_plan_from_a_given_start() -> None:
    task = CORPUS["stacked_boxes"]
    world = task.world()
    goal = task.ground_goal(world)
    mid = replay(world, task.plan[:2]).final
    result = plan(world, goal, start=mid)
    assert result.texts == task.plan[2:]
    assert plan(world, goal, start=replay(world, task.plan).final).length == 0


def test_nested_choice_heuristic_is_admissible() -> None:
    """Regression: a nested assignment's cheapest option on its own overlapped less with the rest."""
    g = from_wire(["table", "red_box", "blue_box", "milk", "popcorn", "ketchup", "yellow_book", "chocolate_pudding"],
                  ["red_box(on)table", "blue_box(on)table", "milk(on)red_box", "popcorn(on)milk", "ketchup(on)table",
                   "yellow_book(on)table", "chocolate_pudding(on)blue_box"])
    goal = Goal((AnyOf((Goal((Located("ketchup", "in", "red_box"),
                              Assignment(("yellow_book",), "in", ("blue_box", "red_box"), distinct=False))),)),))
    world = World(g)
    gg = ground(goal, world)
    result = plan(world, gg)
    assert result.length == 4  # popcorn, milk off; ketchup and the book into red_box
    assert gg.heuristic(world.initial) <= 4


# -- brute force -----------------------------------------------------------------------------
@dataclass(frozen=True)
class Space:
    world: World
    states: tuple[State, ...]
    pred: dict[State, tuple[State, ...]]


def enumerate_space(world: World, limit: int) -> Space | None:
    acts = all_actions(world)
    seen = {world.initial}
    order = [world.initial]
    pred: dict[State, list[State]] = {}
    queue = deque(order)
    while queue:
        s = queue.popleft()
        for a in acts:
            out = world.apply(s, a)
            if not out.ok or out.state == s:
                continue
            t = out.state
            pred.setdefault(t, []).append(s)
            if t not in seen:
                if len(seen) >= limit:
                    return None
                seen.add(t)
                order.append(t)
                queue.append(t)
    return Space(world, tuple(order), {k: tuple(v) for k, v in pred.items()})


def distances(space: Space, goal: GroundGoal) -> dict[State, int]:
    dist = {s: 0 for s in space.states if goal.satisfied(s)}
    queue = deque(dist)
    while queue:
        t = queue.popleft()
        for s in space.pred.get(t, ()):
            if s not in dist:
                dist[s] = dist[t] + 1
                queue.append(s)
    return dist


@functools.cache
def spaces(profile: str = "robosr") -> tuple[tuple[int, Space], ...]:
    """Small random scenes (20..1200 reachable states) with their full state spaces under ``profile``."""
    out = []
    seed = 0
    while len(out) < 24 and seed < 400:
        rng = random.Random(seed)
        g = random_scene(rng, max_boxes=2, max_lid_boxes=1, max_small=3, cabinet=rng.random() < 0.3)
        space = enumerate_space(World(g, profile), 1200)
        if space is not None and len(space.states) >= 20:
            out.append((seed, space))
        seed += 1
    return tuple(out)


def random_goal(rng: random.Random, graph: SceneGraph) -> Goal:
    movable = [n.id for n in graph.nodes if n.affordances.movable]
    places = [n.id for n in graph.nodes if n.category not in ("cabinet",)]
    openables = [n.id for n in graph.nodes if n.affordances.openable]
    containers = [n.id for n in graph.nodes if n.affordances.container]

    def located() -> Located:
        return Located(rng.choice(movable), rng.choice(("in", "on", "at")), rng.choice(places))

    conds: list = []  # type: ignore[type-arg]
    for _ in range(rng.randint(1, 3)):
        r = rng.random()
        if r < 0.4:
            conds.append(located())
        elif r < 0.52 and openables:
            conds.append(HasState(rng.choice(openables), rng.choice(("open", "closed"))))
        elif r < 0.66:
            subject = rng.choice((rng.choice(movable), Selector(exclude=(rng.choice(movable),))))
            conds.append(NotLocated(subject, "at", rng.choice(places)))
        elif r < 0.82:
            conds.append(AnyOf(tuple(Goal((located(),)) for _ in range(2))))
        elif len(containers) >= 2 and len(movable) >= 2:
            objs = rng.sample(movable, 2)
            conds.append(Assignment(tuple(objs), "in", tuple(rng.sample(containers, 2)), rng.random() < 0.5))
        else:
            conds.append(located())
    if rng.random() < 0.15:  # an alternative holding a nested assignment
        conds = [AnyOf((Goal(tuple(conds)), Goal((located(),))))]
    return Goal(tuple(conds))


def goal_from_state(rng: random.Random, world: World, target: State) -> Goal:
    """A goal that ``target`` satisfies (so it is solvable), mixing every condition kind."""
    g = world.to_graph(target)
    loc = {e.subject: e for e in g.edges if e.relation in ("in", "on")}
    movable = [n.id for n in g.nodes if n.affordances.movable and n.id in loc]  # not (out)table (gsr)
    places = [n.id for n in g.nodes if n.category != "cabinet"]
    conds: list = []  # type: ignore[type-arg]
    for obj in rng.sample(movable, min(len(movable), rng.randint(1, 3))):
        e = loc[obj]
        conds.append(Located(obj, rng.choice((e.relation, "at")), e.object))
    for n in g.nodes:
        if n.state is not None and rng.random() < 0.3:
            conds.append(HasState(n.id, n.state))
    r = rng.random()
    if not movable:  # a scene of furniture only: the state conditions are the whole goal
        return Goal(tuple(conds))
    other = rng.choice(movable)
    away = [p for p in places if p != loc[other].object and p != other]
    if r < 0.3 and away:
        conds.append(NotLocated(other, "at", rng.choice(away)))
    elif r < 0.55:
        e = loc[other]
        conds.append(AnyOf((Goal((Located(other, "at", rng.choice(places)),)), Goal((Located(other, e.relation,
                                                                                          e.object),)))))
    elif r < 0.8:
        inside = [x for x in movable if loc[x].relation == "in"]
        if len(inside) >= 2:
            a, b = rng.sample(inside, 2)
            targets = tuple(dict.fromkeys((loc[a].object, loc[b].object, rng.choice(places))))
            distinct = loc[a].object != loc[b].object
            conds.append(Assignment((a, b), "in", targets, distinct))
    if rng.random() < 0.2:
        conds = [AnyOf((Goal(tuple(conds)), Goal((Located(rng.choice(movable), "on", "table"),))))]
    return Goal(tuple(conds))


def test_brute_force_spaces_are_non_trivial() -> None:
    sizes = [len(s.states) for _, s in spaces()]
    assert len(sizes) >= 20 and max(sizes) >= 500


@pytest.mark.parametrize("profile", ["robosr", "gsr"])
@pytest.mark.parametrize("k", range(24))
def test_optimal_and_admissible_against_brute_force(k: int, profile: str) -> None:
    """A* is optimal and its heuristic admissible under both semantics profiles (BFS ground truth)."""
    seed, space = spaces(profile)[k]
    world = space.world
    rng = random.Random(1000 + seed)
    deep = space.states[len(space.states) // 2:]
    for i in range(6):
        goal = random_goal(rng, world.base) if i < 2 else goal_from_state(rng, world, rng.choice(deep))
        try:
            gg = ground(goal, world)
        except Exception as exc:  # e.g. an assignment of more groups than targets: not a planning case
            pytest.fail(f"seed {seed}: random goal did not ground: {exc}")
        dist = distances(space, gg)
        d0 = dist.get(world.initial)
        result = plan(world, gg, max_expansions=100_000)
        context = f"seed {seed}, goal {goal.describe()}"
        if d0 is None:
            assert result.status is PlanStatus.UNSOLVABLE, context
            assert result.actions == ()
        else:
            assert result.solved, context
            assert result.length == d0, context
            _check_plan(world, gg, result.texts)
        for s in space.states:  # admissibility on every reachable state
            h = gg.heuristic(s)
            if s in dist:
                assert h <= dist[s], f"{context}: h={h} > d={dist[s]}"
            if gg.satisfied(s):
                assert h == 0, context
        solvable = [s for s in space.states if s in dist]
        for s in rng.sample(solvable, min(3, len(solvable))):  # optimal from other starts too
            assert plan(world, gg, start=s).length == dist[s], context


def test_candidate_actions_are_pruned_but_complete_for_goal_objects() -> None:
    task = CORPUS["colour_boxes"]
    world = task.world()
    acts = {world.text(a) for a in candidate_actions(world, task.ground_goal(world))}
    assert "move red_cube1 in red_box" in acts and "move red_cube1 to table" in acts
    assert "move red_cube1 in blue_box" not in acts  # never useful: not a goal location


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 6))
def test_bigger_scenes_plans_are_valid_and_no_longer_than_a_witness(seed: int, steps: int) -> None:
    """On full-size random scenes: walk ``steps`` valid commands, ask for a goal the end state meets;
    the plan must replay validly, reach the goal and be no longer than the walk."""
    rng = random.Random(seed)
    world = World(random_scene(rng, max_small=8))
    acts = all_actions(world)
    state = world.initial
    for _ in range(steps):
        valid = [a for a in acts if world.apply(state, a).ok]
        if not valid:
            break
        state = world.apply(state, rng.choice(valid)).state
    goal = goal_from_state(rng, world, state)
    gg = ground(goal, world)
    assert gg.satisfied(state)
    result = plan(world, gg, max_expansions=20_000)
    assert result.status in (PlanStatus.SOLVED, PlanStatus.LIMIT)
    if result.solved:
        assert result.length <= steps
        _check_plan(world, gg, result.texts)
