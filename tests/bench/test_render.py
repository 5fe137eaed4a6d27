"""StateRenderer must equal World.to_graph + to_wire exactly, on random walks through random scenes."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from robosr.bench.render import StateRenderer
from robosr.schema.wire import from_wire, to_wire
from robosr.world.commands import parse_command
from robosr.world.model import World
from tests.scenes import all_actions, random_scene


def _walk_and_compare(world: World, rng: random.Random, steps: int) -> int:
    renderer = StateRenderer(world)
    actions = all_actions(world)
    state = world.initial
    compared = 0
    for _ in range(steps):
        graph, nodes, edges = renderer.render(state)
        expected = world.to_graph(state)
        assert graph == expected
        assert (list(nodes), list(edges)) == to_wire(expected)
        compared += 1
        valid = [o.state for a in actions if (o := world.apply(state, a)).ok]
        if not valid:
            break
        state = rng.choice(valid)
    return compared


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_render_equals_to_graph_on_random_walks(seed: int) -> None:
    rng = random.Random(seed)
    assert _walk_and_compare(World(random_scene(rng)), rng, 12) >= 1


def test_render_drops_stale_spatial_relations_like_to_graph() -> None:
    g = from_wire(["table", "red_box", "blue_box", "red_cube1", "milk"],
                  ["red_box(on)table", "blue_box(on)table", "red_cube1(in)red_box", "milk(on)table",
                   "milk(adjacent)red_box", "red_cube1(adjacent)blue_box"])
    world = World(g)
    rng = random.Random(5)
    assert _walk_and_compare(world, rng, 30) == 30
    renderer = StateRenderer(world)
    away = world.apply(world.initial, world.resolve(parse_command("move milk in blue_box"))).state
    back = world.apply(away, world.resolve(parse_command("move milk to table"))).state
    _, _, edges_away = renderer.render(away)
    _, _, edges_back = renderer.render(back)
    assert "milk(adjacent)red_box" not in edges_away and "red_cube1(adjacent)blue_box" in edges_away
    assert "milk(adjacent)red_box" in edges_back  # back at its initial location: the relation holds again
    assert renderer.render(back)[0] == world.to_graph(back)
