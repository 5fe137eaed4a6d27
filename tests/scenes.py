"""Seeded random GSR-like scenes and the full (unpruned) action set, for property tests.

Scenes are valid by construction (they pass :func:`robosr.schema.validate`): boxes stand on
the table or on another box, small objects stand on the table, on a box or on an item, or lie
in a box, lid box or drawer within its capacity; openables carry a state.  Hypothesis draws the
seed (``st.integers``), so failures reproduce from the printed seed.
"""

from __future__ import annotations

import random

from robosr.schema.graph import SceneGraph
from robosr.schema.wire import from_wire
from robosr.world.model import CLOSE_V, IN, MOVE, ON, OPEN_V, Action, World

BOX_COLOURS = ("red", "blue", "yellow")
CUBE_COLOURS = ("red", "blue", "yellow", "green", "white")
MUG_COLOURS = ("red", "blue", "yellow")
ITEMS = ("milk", "ketchup", "yellow_book", "popcorn", "white_yellow_mug", "porcelain_mug")
CAB = "short_cabinet"
DRAWERS = (f"{CAB}/drawer_low", f"{CAB}/drawer_middle", f"{CAB}/drawer_high")
CAPACITY = {"box": 7, "lid_box": 7, "drawer": 8}


def random_scene(
    rng: random.Random,
    *,
    max_boxes: int = 3,
    max_lid_boxes: int = 1,
    max_small: int = 6,
    cabinet: bool | None = None,
) -> SceneGraph:
    """A random valid scene; ``cabinet=None`` adds the three-drawer cabinet half the time."""
    nodes = ["table"]
    edges: list[str] = []
    boxes = [f"{c}_box" for c in rng.sample(BOX_COLOURS, rng.randint(0, max_boxes))]
    lids = [f"{c}_lid_box" for c in rng.sample(BOX_COLOURS, rng.randint(0, max_lid_boxes))]
    with_cabinet = rng.random() < 0.5 if cabinet is None else cabinet
    covered: set[str] = set()  # things with something on them
    fill: dict[str, int] = {}
    kind: dict[str, str] = {}
    for b in boxes:
        nodes.append(b)
        kind[b] = "box"
    for lb in lids:
        nodes.append(f"{lb}({rng.choice(('open', 'closed'))})")
        kind[lb] = "lid_box"
    placed_boxes: list[str] = []
    for b in boxes + lids:
        free = [p for p in placed_boxes if p not in covered]
        if free and rng.random() < 0.35:
            support = rng.choice(free)
            covered.add(support)
            edges.append(f"{b}(on){support}")
        else:
            edges.append(f"{b}(on)table")
        placed_boxes.append(b)
    if with_cabinet:
        nodes.append(CAB)
        edges.append(f"{CAB}(on)table")
        for d in DRAWERS:
            nodes.append(f"{d}({rng.choice(('open', 'closed'))})")
            kind[d] = "drawer"
    containers = [*boxes, *lids, *(DRAWERS if with_cabinet else ())]
    counters: dict[str, int] = {}
    items = list(ITEMS)
    rng.shuffle(items)
    small: list[str] = []
    for _ in range(rng.randint(0, max_small)):
        r = rng.random()
        if r < 0.45:
            c = rng.choice(CUBE_COLOURS)
            counters[f"{c}_cube"] = k = counters.get(f"{c}_cube", 0) + 1
            name = f"{c}_cube{k}"
        elif r < 0.75:
            c = rng.choice(MUG_COLOURS)
            counters[f"{c}_mug"] = k = counters.get(f"{c}_mug", 0) + 1
            name = f"{c}_mug{k}"
        elif items:
            name = items.pop()
        else:
            continue
        nodes.append(name)
        small.append(name)
        choice = rng.random()
        open_containers = [c for c in containers if fill.get(c, 0) < CAPACITY[kind[c]]]
        supports = [b for b in placed_boxes if b not in covered] + [
            s for s in small[:-1] if s in ITEMS and s not in covered and "mug" not in s
        ]
        if choice < 0.45 and open_containers:
            c = rng.choice(open_containers)
            fill[c] = fill.get(c, 0) + 1
            edges.append(f"{name}(in){c}")
        elif choice < 0.6 and supports:
            s = rng.choice(supports)
            covered.add(s)
            edges.append(f"{name}(on){s}")
        else:
            edges.append(f"{name}(on)table")
    order = list(range(len(edges)))
    rng.shuffle(order)
    return from_wire(nodes, [edges[i] for i in order])


def all_actions(world: World) -> tuple[Action, ...]:
    """Every command the language can express over the scene's objects (the brute-force branching)."""
    acts: list[Action] = []
    for z in range(world.n):
        acts.append(Action(OPEN_V, z))
        acts.append(Action(CLOSE_V, z))
    for x in range(world.n):
        for y in range(world.n):
            if x != y:
                acts.append(Action(MOVE, x, y, IN))
                acts.append(Action(MOVE, x, y, ON))
    return tuple(acts)
