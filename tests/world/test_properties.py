"""Hypothesis invariants of the world model over random scenes and random command sequences."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from robosr.schema.diff import diff
from robosr.schema.validate import ProblemCode, validate
from robosr.schema.vocab import DEFAULT_RELATIONS, RelationKind
from robosr.world.model import MOVE, Action, World
from tests.scenes import all_actions, random_scene

SETTINGS = settings(max_examples=60, deadline=None)
CONTAINERS = ("box", "lid_box", "drawer", "bowl", "plate")


def _location_edges(graph):  # type: ignore[no-untyped-def]
    return [e for e in graph.edges if (s := DEFAULT_RELATIONS.get(e.relation)) and s.kind is RelationKind.LOCATION]


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(1, 25))
def test_random_walks_keep_the_invariants(seed: int, steps: int) -> None:
    rng = random.Random(seed)
    g0 = random_scene(rng)
    world = World(g0)
    acts = all_actions(world)
    state = world.initial
    for _ in range(steps):
        a: Action = rng.choice(acts)
        if rng.random() < 0.7:  # mostly walk along valid commands, so the walk gets somewhere
            valid = [b for b in acts if world.apply(state, b).ok]
            a = rng.choice(valid) if valid else a
        out = world.apply(state, a)
        if not out.ok:
            assert out.state == state  # a refused command changes nothing
            assert out.reason is not None
            continue
        changed = [i for i in range(world.n) if out.state.loc[i] != state.loc[i]]
        step = diff(world.to_graph(state), world.to_graph(out.state))  # the forward-prediction target
        if a.verb == MOVE:
            assert changed in ([], [a.x]) and out.state.opened == state.opened
            if changed:
                assert [e.subject for e in step.removed_edges] == [world.names[a.x]]
                assert [e.subject for e in step.added_edges] == [world.names[a.x]]
                assert step.state_changes == ()
            else:
                assert out.note is not None and step.empty  # the overflow that lands where it was
        else:
            assert changed == [] and out.state.opened ^ state.opened == 1 << a.x
            assert step.added_edges == step.removed_edges == () and [c.node for c in step.state_changes] == [
                world.names[a.x]]
        state = out.state

        graph = world.to_graph(state)
        # one location edge per object, every object that had one keeps one
        subjects = [e.subject for e in _location_edges(graph)]
        assert len(subjects) == len(set(subjects))
        assert set(subjects) == {e.subject for e in _location_edges(g0)}
        # the graph validates, except `in` a non-container, which GSR's rules allow (move cube in milk)
        problems = validate(graph).problems
        allowed = {e.subject for e in graph.edges
                   if e.relation == "in" and graph.node(e.object).category not in CONTAINERS}
        assert all(p.code is ProblemCode.NOT_A_CONTAINER for p in problems), [str(p) for p in problems]
        assert {p.subject for p in problems} == allowed
        # no cycles, checked directly on the state as well
        for i in range(world.n):
            assert i not in set(world.ancestors(state, i))
        # graph <-> state round trip
        assert world.state_of(graph) == state
        assert World(graph).initial == state
        assert world.to_graph(world.state_of(graph)) == graph


@SETTINGS
@given(st.integers(0, 2**32 - 1))
def test_initial_graph_round_trips_through_the_state(seed: int) -> None:
    g = random_scene(random.Random(seed))
    w = World(g)
    back = w.to_graph(w.initial)
    assert set(back.edges) == set(g.edges) and back.nodes == g.nodes
    reordered = g.with_nodes(reversed(g.nodes))
    assert w.state_of(reordered) == w.initial


def test_walks_do_move_things() -> None:
    """Guard against a vacuous property test: walks from random scenes change the scene."""
    moved = 0
    for seed in range(30):
        rng = random.Random(seed)
        world = World(random_scene(rng))
        acts = all_actions(world)
        state = world.initial
        for _ in range(10):
            valid = [a for a in acts if world.apply(state, a).ok]
            if valid:
                state = world.apply(state, rng.choice(valid)).state
        moved += state != world.initial
    assert moved >= 20
