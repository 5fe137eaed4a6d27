"""Procedural clutter scenes: leaning books, touching cans, occluders — with amodal ground truth.

GSR scenes never contain ``adjacent``, ``tilted_against`` or ``partially_occluded``; these scenes do.
Each scene (a function of its seed) has, in a 50 x 24 patch of the table in front of the camera:

* touching pairs of cans (gap 0.1-0.5: ``adjacent``) and a lone can (gap > 3: not adjacent);
* books leaning at 18-35 degrees against an upright milk carton or a box-shaped item, their upper
  face touching it (``tilted_against``);
* an occluder: a tall carton placed between the camera and a can.
``adjacent`` and ``tilted_against`` ground truth is the ``full`` rule set on the true poses;
``partially_occluded`` ground truth comes from the renderer's exact amodal silhouettes, by the one
definition perception also uses (:mod:`robosr.perception.occlusion`, :func:`amodal_occlusion`).
"""

from __future__ import annotations

import math
import random
from dataclasses import replace

import numpy as np

from robosr.perception.bodies import BODIES, TABLE_TOP
from robosr.perception.camera import Camera
from robosr.perception.objects import ObjectGeometry
from robosr.perception.occlusion import min_pixels_for, occluders_from_silhouettes
from robosr.perception.rules import Tolerances
from robosr.sim.raycast import Render

_COLOURS = ("red", "yellow", "blue", "green", "white")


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
                     tol: Tolerances | None = None) -> list[ObjectGeometry]:
    """``objs`` with ``occluded_by`` set from the renderer's exact amodal silhouettes, by the one
    definition of :mod:`robosr.perception.occlusion` with the thresholds in ``tol``."""
    tol = tol or Tolerances()
    h, w = render.ids.shape
    need = min_pixels_for(tol.occlusion_min_pixels, w, h)
    ids = render.ids.ravel()
    sils = {i: sil for i, sil in render.amodal.items()
            if i in owners and "/" not in owners[i] and np.count_nonzero(ids[sil] == i) >= need}
    by_owner = {name: i for i, name in owners.items() if "/" not in name}
    parent = {i: by_owner[name.split("/")[0]] for i, name in owners.items() if "/" in name}
    found = occluders_from_silhouettes(sils, ids, min_fraction=tol.occlusion_min_fraction, min_pixels=need,
                                       parent=parent)
    by_name = {owners[i]: tuple(sorted({owners[j] for j in js if j in owners})) for i, js in found.items()}
    return [replace(o, occluded_by=by_name.get(o.name, ())) for o in objs]


__all__ = ["amodal_occlusion", "clutter_camera", "clutter_scene"]
