"""Procedural clutter scenes: leaning books, touching cans, occluders — with amodal ground truth.

GSR scenes never contain ``adjacent``, ``tilted_against`` or ``partially_occluded``; these scenes do.
Each scene (a function of its seed) has, in a 50 x 24 patch of the table in front of the camera:

* touching pairs of cans (gap 0.1-0.5: ``adjacent``) and a lone can (gap > 3: not adjacent);
* books leaning at 18-35 degrees against an upright milk carton or a box-shaped item, their upper
  face touching it (``tilted_against``);
* an occluder: a tall carton placed between the camera and a can.
``adjacent`` and ``tilted_against`` ground truth is the ``full`` rule set on the true poses;
``partially_occluded`` ground truth comes from the renderer's amodal silhouettes
(:func:`amodal_occlusion`).
"""

from __future__ import annotations

import math
import random
from dataclasses import replace

import numpy as np

from robosr.perception.bodies import BODIES, TABLE_TOP
from robosr.perception.camera import Camera
from robosr.perception.objects import ObjectGeometry
from robosr.sim.raycast import Render

_COLOURS = ("red", "yellow", "blue", "green", "white")
OCCLUSION_MIN_FRACTION = 0.04
"""Ground truth: A occludes B when it covers at least this fraction of B's amodal silhouette (and B
stays visible); perception's own threshold is ``Tolerances.occlusion_min_fraction``."""


def clutter_camera(width: int = 640, height: int = 480) -> Camera:
    return Camera.look_at((0.0, 45.0, 55.0), (0.0, 2.0, 0.0), width=width, height=height, fov_x_deg=60.0)


def _upright(name: str, category: str, x: float, z: float, colour: str | None, yaw: float = 0.0,
             asset: str | None = None) -> ObjectGeometry:
    half = BODIES[asset or category].half
    return ObjectGeometry(name, category, (x, TABLE_TOP + half[1], z), half, yaw, colour, asset)


def clutter_scene(seed: int) -> list[ObjectGeometry]:
    rng = random.Random(f"robosr.clutter:{seed}")
    objs: list[ObjectGeometry] = []
    counts: dict[str, int] = {}

    def name(fam: str) -> str:
        counts[fam] = counts.get(fam, 0) + 1
        return fam if counts[fam] == 1 else f"{fam}{counts[fam]}"

    # touching cans, left part of the patch
    r = BODIES["can"].half[0]
    for row in range(2):
        x, z = -22.0 + rng.uniform(0, 3), -8.0 + 10 * row + rng.uniform(-1, 1)
        c1, c2 = rng.sample(_COLOURS, 2)
        gap = rng.uniform(0.1, 0.5)
        ang = rng.uniform(-0.6, 0.6)
        objs.append(_upright(name(f"{c1}_can"), "can", x, z, c1))
        objs.append(_upright(name(f"{c2}_can"), "can", x + (2 * r + gap) * math.cos(ang),
                             z + (2 * r + gap) * math.sin(ang), c2))
    c = rng.choice(_COLOURS)
    objs.append(_upright(name(f"{c}_can"), "can", -8.0 + rng.uniform(-1, 1), -9.0, c))
    # leaning books against milk cartons, right part
    for k in range(2):
        sx, sz = 10.0 + 14 * k + rng.uniform(-1, 1), -6.0 + rng.uniform(-2, 2)
        support = _upright(name("milk"), "item", sx, sz, None, 0.0, "milk")
        objs.append(support)
        colour = rng.choice(_COLOURS)
        tilt = math.radians(rng.uniform(18, 35))
        side = rng.choice((-1.0, 1.0))  # lean towards +x or -x onto the carton
        yaw = math.atan2(side, 0.0)  # local +z points along (side, 0)
        hx, hy, hz = BODIES["book"].half
        reach = hy * math.sin(tilt) + hz * math.cos(tilt)
        cx = sx - side * (support.half[0] + reach)
        cy = TABLE_TOP + hy * math.cos(tilt) + hz * math.sin(tilt)
        objs.append(ObjectGeometry(name(f"{colour}_book"), "book", (cx, cy, sz), (hx, hy, hz), yaw, colour,
                                   tilt=tilt))
    # an occluder in front of a can
    c = rng.choice(_COLOURS)
    ox, oz = -4.0 + rng.uniform(-2, 2), 4.0
    objs.append(_upright(name(f"{c}_can"), "can", ox, oz, c))
    objs.append(_upright(name("milk"), "item", ox + rng.uniform(-1.5, 1.5), oz + 7.5, None, 0.0, "milk"))
    return objs


def amodal_occlusion(objs: list[ObjectGeometry], owners: dict[int, str], render: Render,
                     min_pixels: int) -> list[ObjectGeometry]:
    """``objs`` with ``occluded_by`` set from amodal silhouettes (see :data:`OCCLUSION_MIN_FRACTION`)."""
    ids = render.ids.ravel()
    by_name: dict[str, tuple[str, ...]] = {}
    for inst, sil in render.amodal.items():
        mine = owners.get(inst)
        if mine is None or "/" in mine:
            continue
        cover = ids[sil]
        visible = int(np.count_nonzero(cover == inst))
        if visible < min_pixels:
            continue
        hidden = cover[(cover != inst) & (cover != 0)]
        occ = []
        for j, n in zip(*np.unique(hidden, return_counts=True)):
            if n >= max(min_pixels, OCCLUSION_MIN_FRACTION * len(sil)) and owners.get(int(j)) not in (None, mine):
                occ.append(owners[int(j)].split("/")[0])
        by_name[mine] = tuple(sorted(set(occ)))
    return [replace(o, occluded_by=by_name.get(o.name, ())) for o in objs]


__all__ = ["OCCLUSION_MIN_FRACTION", "amodal_occlusion", "clutter_camera", "clutter_scene"]
