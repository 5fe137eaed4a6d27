"""Objects -> ray-caster primitives (shapes from the body sizes of GEOMETRY.md) and a rendered frame."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from robosr.perception.bodies import (
    BOX_HALF,
    BOX_WALL,
    CABINET_HALF,
    LID_HALF,
    MUG_HANDLE,
    TABLE_HALF,
    TABLE_TOP,
    Shape,
    body_of,
)
from robosr.perception.camera import Camera
from robosr.perception.frame import Frame, Label
from robosr.perception.objects import ObjectGeometry
from robosr.sim.raycast import BOX, CYLINDER, Prim, Render, render

RGB = {"red": (200, 40, 40), "yellow": (230, 200, 40), "blue": (40, 90, 210), "green": (50, 170, 60),
       "white": (235, 235, 235), "black": (30, 30, 30)}
TABLE_RGB = (150, 110, 70)


def _rot(yaw: float, tilt: float = 0.0) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    ry = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    ct, st = math.cos(tilt), math.sin(tilt)
    rx = np.array([[1, 0, 0], [0, ct, -st], [0, st, ct]])
    return ry @ rx


def _box_parts(half: tuple[float, float, float]) -> list[tuple[tuple[float, float, float], tuple[float, float, float]]]:
    """(local centre, half) of an open box's floor and four walls."""
    hx, hy, hz = half
    t = BOX_WALL / 2
    return [((0, -hy + t, 0), (hx, t, hz)),
            ((0, t, hz - t), (hx, hy - t, t)), ((0, t, -hz + t), (hx, hy - t, t)),
            ((hx - t, t, 0), (t, hy - t, hz - 2 * t)), ((-hx + t, t, 0), (t, hy - t, hz - 2 * t))]


@dataclass(frozen=True, slots=True)
class Scene:
    """Objects with their instance ids and labels (drawers get instances of their own)."""

    objects: tuple[ObjectGeometry, ...]
    prims: tuple[Prim, ...]
    labels: dict[int, Label]
    owners: dict[int, str]  # instance id -> object name (``cabinet/drawer_x`` for drawers)


def build_scene(objects: Sequence[ObjectGeometry]) -> Scene:
    prims: list[Prim] = [Prim(BOX, np.array([0.0, TABLE_TOP - TABLE_HALF[1], 0.0]), np.eye(3), np.array(TABLE_HALF),
                              0, TABLE_RGB)]
    labels: dict[int, Label] = {}
    owners: dict[int, str] = {}
    for k, o in enumerate(objects, start=1):
        inst = k * 4  # room for three drawers per cabinet
        colour = RGB.get(o.colour or "", (170, 160, 150))
        body = body_of(o.category, o.asset)
        R = _rot(o.yaw, o.tilt)
        c = np.array(o.centre)
        labels[inst] = Label(o.asset or o.category, o.colour)
        owners[inst] = o.name

        def add(kind: int, local: tuple[float, float, float], half: tuple[float, float, float], i: int = inst,
                rgb: tuple[int, int, int] = colour, rot: np.ndarray = R, base: np.ndarray = c) -> None:
            prims.append(Prim(kind, base + rot @ np.array(local, dtype=float), rot, np.array(half, dtype=float), i, rgb))

        if body.shape is Shape.OPEN_BOX:
            for loc, half in _box_parts(BOX_HALF):
                add(BOX, loc, half)
            if o.category == "lid_box":
                if o.state == "open":
                    add(BOX, (0, BOX_HALF[1] + LID_HALF[2], -BOX_HALF[2] - LID_HALF[1]), (LID_HALF[0], LID_HALF[2],
                                                                                         LID_HALF[1]))
                else:
                    add(BOX, (0, BOX_HALF[1] + LID_HALF[1], 0), LID_HALF)
        elif body.shape is Shape.CABINET:
            hx, hy, hz = CABINET_HALF
            add(BOX, (0, 0, -hz + 0.5), (hx, hy, 0.5))
            add(BOX, (hx - 0.5, 0, 0), (0.5, hy, hz))
            add(BOX, (-hx + 0.5, 0, 0), (0.5, hy, hz))
            add(BOX, (0, hy - 0.5, 0), (hx, 0.5, hz))
            add(BOX, (0, -hy + 0.5, 0), (hx, 0.5, hz))
            for j, d in enumerate(o.drawers, start=1):
                labels[inst + j] = Label("drawer", None)
                owners[inst + j] = f"{o.name}/{d.part}"
                dR = _rot(d.yaw)
                for loc, half in _box_parts(d.half):
                    add(BOX, loc, half, inst + j, (190, 170, 140), dR, np.array(d.centre))
        elif body.shape is Shape.CYLINDER and o.half[1] == body.half[1] and not o.tilt:
            add(CYLINDER, (0, 0, 0), (o.half[0], o.half[1], o.half[0]))
            if any(name == "handle" for name, _ in body.keypoints):
                add(BOX, (MUG_HANDLE[0] - 0.4, 0, 0), (0.6, min(1.5, o.half[1] * 0.6), 0.4))
        else:
            add(BOX, (0, 0, 0), o.half)
    return Scene(tuple(objects), tuple(prims), labels, owners)


def render_scene(scene: Scene, camera: Camera, *, amodal: bool = False) -> tuple[Frame, Render]:
    r = render(list(scene.prims), camera, amodal=amodal)
    present = set(np.unique(r.ids).tolist()) - {0}
    labels = {i: lb for i, lb in scene.labels.items() if i in present}
    return Frame(r.depth, r.ids.astype(np.int64), labels, r.rgb), r


__all__ = ["RGB", "Scene", "build_scene", "render_scene"]
