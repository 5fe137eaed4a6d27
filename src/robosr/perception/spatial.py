"""Spatial relations of the ``full`` rule set: ``adjacent``, ``tilted_against``, ``partially_occluded``.

* ``adjacent`` (symmetric; emitted once, subject the smaller name): two objects with the same location
  edge whose footprints are less than ``adjacent_gap`` apart and whose height ranges overlap.
* ``tilted_against``: an object leaning between ``tilt_min_deg`` and ``tilt_max_deg`` from vertical
  whose upper end is within ``contact_gap`` of another object's box (the nearest one).
* ``partially_occluded``: ``occluded_by`` of the object (set by the RGB-D front end from masks and
  depth, or by the renderer from amodal masks for ground truth).
Containers, the cabinet and drawers take part only as what is leaned on or occludes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from robosr.perception.bodies import Shape, body_of
from robosr.perception.objects import ObjectGeometry, rotate_yaw, to_local
from robosr.perception.rules import BOXES, Tolerances
from robosr.schema.graph import Edge

_FIXED = BOXES + ("cabinet",)


def _corners_xz(o: ObjectGeometry) -> list[tuple[float, float]]:
    hx, _, hz = o.half
    out = []
    for sx, sz in ((1, 1), (1, -1), (-1, -1), (-1, 1)):
        v = rotate_yaw((sx * hx, 0.0, sz * hz), o.yaw)
        out.append((o.centre[0] + v[0], o.centre[2] + v[2]))
    return out


def footprint_gap(a: ObjectGeometry, b: ObjectGeometry) -> float:
    """Separation of two footprints (circles for cylinders, else the separating-axis bound for boxes)."""
    if body_of(a.category, a.asset).shape is Shape.CYLINDER and body_of(b.category, b.asset).shape is Shape.CYLINDER:
        return math.hypot(a.centre[0] - b.centre[0], a.centre[2] - b.centre[2]) - a.half[0] - b.half[0]
    ca, cb = _corners_xz(a), _corners_xz(b)
    gap = -math.inf
    for o in (a, b):
        for axis in (rotate_yaw((1.0, 0.0, 0.0), o.yaw), rotate_yaw((0.0, 0.0, 1.0), o.yaw)):
            pa = [x * axis[0] + z * axis[2] for x, z in ca]
            pb = [x * axis[0] + z * axis[2] for x, z in cb]
            gap = max(gap, min(pb) - max(pa), min(pa) - max(pb))
    return gap


def lean_face_points(o: ObjectGeometry, fractions: tuple[float, ...] = (0.25, 0.5, 0.75, 1.0)) -> list[
        tuple[float, float, float]]:
    """Points on the face a leaning body presents to what it leans on (local +z face, upper half)."""
    hy, hz = o.half[1], o.half[2]
    c, s = math.cos(o.tilt), math.sin(o.tilt)
    out = []
    for f in fractions:
        y, z = hy * f, hz
        v = rotate_yaw((0.0, y * c - z * s, y * s + z * c), o.yaw)
        out.append((o.centre[0] + v[0], o.centre[1] + v[1], o.centre[2] + v[2]))
    return out


def _box_distance(p: tuple[float, float, float], o: ObjectGeometry) -> float:
    lx, ly, lz = to_local(p, o.centre, o.yaw)
    d = [max(0.0, abs(v) - h) for v, h in zip((lx, ly, lz), (o.half[0], o.vertical_half, o.half[2]))]
    return math.sqrt(sum(x * x for x in d))


def spatial_edges(objs: Sequence[ObjectGeometry], location: Mapping[str, Edge], tol: Tolerances) -> list[Edge]:
    movable = [o for o in objs if o.category not in _FIXED and not o.drawers]
    out: list[Edge] = []
    leaning: dict[str, str] = {}
    lo, hi = math.radians(tol.tilt_min_deg), math.radians(tol.tilt_max_deg)
    for o in movable:
        if not lo <= o.tilt <= hi:
            continue
        face = lean_face_points(o)
        best = min(((min(_box_distance(p, s) for p in face), s.name) for s in objs if s.name != o.name),
                   default=None)
        if best is not None and best[0] < tol.contact_gap:
            leaning[o.name] = best[1]
            out.append(Edge(o.name, "tilted_against", best[1]))
    for i, a in enumerate(movable):
        for b in movable[i + 1:]:
            la, lb = location.get(a.name), location.get(b.name)
            if la is None or lb is None or (la.relation, la.object) != (lb.relation, lb.object):
                continue
            if leaning.get(a.name) == b.name or leaning.get(b.name) == a.name:
                continue
            if min(a.top, b.top) - max(a.bottom, b.bottom) < tol.adjacent_height_overlap:
                continue
            if footprint_gap(a, b) < tol.adjacent_gap:
                s, t = sorted((a.name, b.name))
                out.append(Edge(s, "adjacent", t))
    names = {o.name for o in objs}
    for o in movable:
        out.extend(Edge(o.name, "partially_occluded", b) for b in sorted(set(o.occluded_by)) if b in names)
    return out


__all__ = ["footprint_gap", "spatial_edges"]
