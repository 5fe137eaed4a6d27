"""Random GSR-style tabletop scenes: boxes, lid boxes, a drawer cabinet, cubes, mugs, household items.

Scenes are built as GSR-bench wire strings so every name follows the benchmark's conventions
(``red_cube2``, ``blue_lid_box(closed)``, ``short_cabinet/drawer_low``) and the world model infers
categories and affordances exactly as it does for benchmark configs.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

from robosr.schema.graph import SceneGraph
from robosr.schema.vocab import COLOURS
from robosr.schema.wire import from_wire

BOX_COLOURS = ("red", "yellow", "blue")
ITEMS = ("plate", "red_bowl", "white_bowl", "porcelain_mug", "yellow_book", "black_book", "milk", "ketchup",
         "popcorn")
DRAWERS = ("short_cabinet/drawer_low", "short_cabinet/drawer_middle", "short_cabinet/drawer_high")
_CAPACITY = {"box": 7, "lid_box": 7, "drawer": 8, "bowl": 1}


@dataclass(frozen=True, slots=True)
class SceneSpec:
    """Size ranges of a generated scene (inclusive)."""

    boxes: tuple[int, int] = (0, 3)
    lid_boxes: tuple[int, int] = (0, 2)
    cubes: tuple[int, int] = (1, 6)
    mugs: tuple[int, int] = (0, 2)
    items: tuple[int, int] = (0, 3)
    cabinet_rate: float = 0.35
    stacked_box_rate: float = 0.2
    nested_rate: float = 0.35  # small objects start inside/on a container rather than on the table


def random_scene(rng: random.Random, spec: SceneSpec = SceneSpec()) -> SceneGraph:
    nodes: list[str] = ["table"]
    edges: list[str] = []
    n_box = rng.randint(*spec.boxes)
    boxes = [f"{c}_box" for c in rng.sample(BOX_COLOURS, min(n_box, 3))]
    lid_boxes = [f"{c}_lid_box" for c in rng.sample(BOX_COLOURS, min(rng.randint(*spec.lid_boxes), 3))]
    has_cab = rng.random() < spec.cabinet_rate
    receptacles: list[tuple[str, str]] = []  # (name, kind) things can go in
    load: dict[str, int] = {}
    for b in boxes:
        nodes.append(b)
        receptacles.append((b, "box"))
    stacked_on: str | None = None
    if len(boxes) >= 2 and rng.random() < spec.stacked_box_rate:
        top, bottom = rng.sample(boxes, 2)
        stacked_on = bottom
        for b in boxes:
            edges.append(f"{b}(on){bottom}" if b == top else f"{b}(on)table")
    else:
        edges.extend(f"{b}(on)table" for b in boxes)
    for lb in lid_boxes:
        is_open = rng.random() < 0.5
        nodes.append(f"{lb}({'open' if is_open else 'closed'})")
        edges.append(f"{lb}(on)table")
        receptacles.append((lb, "lid_box"))
    if has_cab:
        nodes.append("short_cabinet")
        edges.append("short_cabinet(on)table")
        for d in DRAWERS:
            nodes.append(f"{d}({'open' if rng.random() < 0.3 else 'closed'})")
            receptacles.append((d, "drawer"))
    small: list[str] = []
    counters: dict[str, int] = {}
    for kind, (lo, hi) in (("cube", spec.cubes), ("mug", spec.mugs)):
        for _ in range(rng.randint(lo, hi)):
            colour = rng.choice(COLOURS)
            fam = f"{colour}_{kind}"
            counters[fam] = counters.get(fam, 0) + 1
            small.append(f"{fam}{counters[fam]}")
    items = rng.sample(ITEMS, min(rng.randint(*spec.items), len(ITEMS)))
    bowls = [i for i in items if i.endswith("bowl")]
    for b in bowls:
        receptacles.append((b, "bowl"))
    covered: set[str] = {stacked_on} if stacked_on else set()
    for name in small + items:
        nodes.append(name)
        place = "table"
        rel = "on"
        if rng.random() < spec.nested_rate and receptacles:
            target, kind = rng.choice(receptacles)
            if target != name:
                if rng.random() < 0.25 and kind in ("box", "lid_box") and target not in covered \
                        and not name.endswith(("bowl", "plate")):
                    place, rel = target, "on"  # stacked on a box: covers it
                    covered.add(target)
                elif load.get(target, 0) < _CAPACITY[kind] and not (kind == "bowl" and "cube" not in name):
                    place, rel = target, "in"
                    load[target] = load.get(target, 0) + 1
        edges.append(f"{name}({rel}){place}")
    return from_wire(nodes, edges)
