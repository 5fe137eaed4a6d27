"""Property: the gsr rules applied to layout(s) give back s, for reachable states of sample and generated tasks."""

from __future__ import annotations

import random
from functools import cache

from hypothesis import given, settings
from hypothesis import strategies as st

from robosr.perception.gsr import config_objects
from robosr.perception.rules import RULE_SETS
from robosr.schema.graph import SceneGraph
from robosr.schema.wire import to_wire
from robosr.sim.layout import Layout, layout, layout_from_objects, representable
from robosr.tasks.generate import generate_tasks
from robosr.tasks.gsr.configs import config_to_task, load_configs, sample_configs_path
from robosr.tasks.task import Task
from robosr.world.model import CLOSE_V, IN, MOVE, ON, OPEN_V, Action, World

RULES = RULE_SETS.get("gsr")().build()


@cache
def _tasks() -> list[tuple[Task, dict | None]]:
    out: list[tuple[Task, dict | None]] = [(config_to_task(c), dict(c.raw)) for c in load_configs(sample_configs_path())]
    out += [(t, None) for t in generate_tasks(1, 3)]
    return out


def _start(task: Task, raw: dict | None) -> Layout:
    if raw is None:
        return layout(task.graph)
    objs, _ = config_objects(raw)
    return layout_from_objects(task.graph, {o.name: o for o in objs})


def _same(graph: SceneGraph, lay: Layout) -> None:
    got = RULES.graph(lay.objects())
    want_edges = {str(e) for e in graph.edges if e.relation in ("on", "in", "out")}
    got_edges = {str(e) for e in got.edges if e.relation in ("on", "in", "out")}
    assert got_edges == want_edges
    assert set(to_wire(got)[0]) == set(to_wire(graph)[0])


def _actions(w: World) -> list[Action]:
    out = []
    for x in range(w.n):
        out += [Action(OPEN_V, x), Action(CLOSE_V, x)]
        out += [Action(MOVE, x, y, r) for y in range(w.n) for r in (IN, ON)]
    return out


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.integers(0, 10_000))
def test_rules_on_layout_give_back_the_state(task_pick: int, seed: int) -> None:
    tasks = _tasks()
    task, raw = tasks[task_pick % len(tasks)]
    world, rng = World(task.graph), random.Random(seed)
    state, lay = world.initial, _start(task, raw)
    _same(task.graph, lay)
    for _ in range(6):
        options = [a for a in _actions(world) if (o := world.apply(state, a)).ok and o.state != state]
        rng.shuffle(options)
        nxt = next(((a, g) for a in options if representable(g := world.to_graph(world.apply(state, a).state))), None)
        if nxt is None:
            break
        state = world.apply(state, nxt[0]).state
        before = Layout(dict(lay.poses), dict(lay.edges))
        lay = layout(nxt[1], lay)
        _same(nxt[1], lay)
        changed = {n for n in lay.edges if before.edges.get(n) != lay.edges[n]}
        for name, old in before.poses.items():  # unmoved objects keep their pose (unless carried along)
            chain, e = [], lay.edges.get(name)
            while e is not None and e.object in lay.edges and len(chain) < 10:
                chain.append(e.object)
                e = lay.edges.get(e.object)
            inside_drawer = "/" in (lay.edges[name].object if name in lay.edges else "")
            if name not in changed and not changed & set(chain) and not inside_drawer:
                assert lay.poses[name].centre == old.centre, name


def test_layout_is_deterministic() -> None:
    task = _tasks()[-1][0]
    assert layout(task.graph).poses == layout(task.graph).poses
