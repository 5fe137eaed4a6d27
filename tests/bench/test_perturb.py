"""Perturbations: always a legal, valid state; deterministic in (seed, task id, turn); every kind occurs."""

from __future__ import annotations

import random
from collections import Counter

from hypothesis import given, settings
from hypothesis import strategies as st

from robosr.bench.perturb import candidates, perturb
from robosr.bench.records import PerturbKind
from robosr.schema.validate import validate
from robosr.world.model import IN, ON, World
from tests.scenes import all_actions, random_scene


def _check_valid(world: World, before, after) -> None:  # type: ignore[no-untyped-def]
    """The GSR invariants a displacement must keep (beyond the graph validating)."""
    if validate(world.to_graph(before)).ok:  # the agent walk may reach odd states (e.g. a box "in" an item)
        report = validate(world.to_graph(after))
        assert report.ok, report.problems
    for i in range(world.n):
        c = after.loc[i]
        if c == before.loc[i] or c < 0:
            continue
        p, rel = c >> 2, c & 3
        assert world.movable[i]
        if p == world.table:
            assert rel == ON
            continue
        assert rel == IN and world.is_container[p] and not world.is_container[i]  # boxes never into containers
        assert not world.cube_or_mug_name[p]
        assert not (world.openable[p] and not world.is_open(after, p))  # never into a closed container
        assert world.on_top(after, p) < 0
        if world.is_drawer[p]:
            assert world.drawer_blocker(after, p) < 0
        cap = world.capacity[p]
        assert cap is None or sum(1 for x in after.loc if x == p * 4 + IN) <= cap
    closed_now = before.opened & ~after.opened
    opened_now = after.opened & ~before.opened
    assert opened_now == 0  # perturbations only ever close
    if closed_now:
        assert after.loc == before.loc


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_every_perturbation_is_legal_and_keeps_the_scene_valid(seed: int) -> None:
    rng = random.Random(seed)
    world = World(random_scene(rng, cabinet=rng.random() < 0.7))
    acts = all_actions(world)
    state = world.initial
    for turn in range(10):
        hit = perturb(world, state, seed=seed, task_id="t", turn=turn, probability=1.0)
        if hit is not None:
            new, p = hit
            _check_valid(world, state, new)
            assert p.kind in PerturbKind and p.command
            state = new
        valid = [o.state for a in acts if (o := world.apply(state, a)).ok]
        if valid:
            state = rng.choice(valid)


def test_perturbations_are_a_pure_function_of_seed_task_and_turn() -> None:
    world = World(random_scene(random.Random(3), cabinet=True))
    s = world.initial
    draws = [perturb(world, s, seed=1, task_id="a", turn=t, probability=0.5) for t in range(40)]
    again = [perturb(world, s, seed=1, task_id="a", turn=t, probability=0.5) for t in range(40)]
    other = [perturb(world, s, seed=2, task_id="a", turn=t, probability=0.5) for t in range(40)]
    assert draws == again and draws != other
    hits = sum(d is not None for d in draws)
    assert 8 <= hits <= 32  # p = 0.5 over 40 turns
    assert all(perturb(world, s, seed=1, task_id="a", turn=t, probability=0.0) is None for t in range(20))


def test_every_kind_occurs_and_kinds_are_drawn_uniformly_among_possible_ones() -> None:
    rng = random.Random(0)
    kinds: Counter[PerturbKind] = Counter()
    for k in range(60):
        world = World(random_scene(rng, cabinet=True))
        possible = [kd for kd in PerturbKind if candidates(world, world.initial, kd)]
        for t in range(5):
            hit = perturb(world, world.initial, seed=k, task_id="x", turn=t, probability=1.0)
            if hit is None:
                assert not possible
                continue
            assert hit[1].kind in possible
            kinds[hit[1].kind] += 1
    assert set(kinds) == set(PerturbKind)
    assert min(kinds.values()) > 0.1 * sum(kinds.values())


def test_container_moves_are_drawn_uniformly_among_the_legal_ones() -> None:
    from robosr.bench.perturb import _draw

    rng = random.Random(1)
    checked = 0
    for _ in range(40):
        world = World(random_scene(rng, cabinet=True, max_small=6))
        legal = [a for a, _ in candidates(world, world.initial, PerturbKind.MOVE_TO_CONTAINER)]
        draws = Counter()
        for k in range(len(legal) * 60 if legal else 5):
            hit = _draw(world, world.initial, PerturbKind.MOVE_TO_CONTAINER, random.Random(k))
            assert (hit is None) == (not legal)
            if hit is not None:
                draws[hit[0]] += 1
        if len(legal) >= 3:
            assert set(draws) == set(legal)
            assert max(draws.values()) < 2.2 * min(draws.values())
            checked += 1
    assert checked >= 5
