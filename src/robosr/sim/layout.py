"""Deterministic, incremental layout: a world-model state (its scene graph) -> object poses.

``layout(graph, previous)`` keeps the pose of every object whose location edge did not change
(contents ride along when their box moves); a moved object takes a free spot the way the benchmark
places it: a free patch of the table, a free spot on a box's or drawer's floor (tall assets lie down
when they would stand out of it), on top of a box / closed lid box, on a bowl or plate; ``out`` puts
it beside the table.  Spots are drawn from a generator seeded by the object's name and the number of
attempts, so the same state and history always give the same poses.  Spots keep clear margins from
every rule threshold, so :mod:`robosr.perception.rules` gives back the state (see
:func:`representable` for the states the benchmark's analyser can express at all).
"""

from __future__ import annotations

import math
import random
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

from robosr.perception.bodies import (
    BODIES,
    BOX_HALF,
    BOX_WALL,
    TABLE_TOP,
    body_of,
    resting_half_heights,
)
from robosr.perception.objects import ObjectGeometry, cabinet_drawers, to_local
from robosr.schema.graph import Edge, Node, SceneGraph
from robosr.schema.vocab import TABLE

_CONTAINERS = ("box", "lid_box", "drawer", "bowl", "plate")
DISH_CLEARANCE = 3.5
"""Objects sharing a box with a bowl or plate stay this far from its centre (the analyser's dish radius is 2.5)."""
ON_RIM_MIN_HEIGHT = 4.0
"""Objects lower than this resting on an open box's rim are within the analyser's in-box band (its
``top < box top + 3`` test): GSR cannot tell them from objects inside, so such states are left out."""


@dataclass
class Layout:
    """Poses by object name and the location edges they were laid out for."""

    poses: dict[str, ObjectGeometry] = field(default_factory=dict)
    edges: dict[str, Edge] = field(default_factory=dict)

    def objects(self) -> list[ObjectGeometry]:
        return list(self.poses.values())


def _asset(node: Node) -> str | None:
    if node.category in ("cube", "mug", "box", "lid_box") and node.id not in BODIES:
        return None
    return node.id if node.id in BODIES else (node.attr("family") if node.attr("family") in BODIES else None)


def representable(graph: SceneGraph) -> bool:
    """Whether GSR's analyser can express every location edge of ``graph`` (it has no ``(on)milk``,
    no ``(on)`` an open lid box or a dish — things put there fall in or off)."""
    for e in graph.edges:
        if e.relation not in ("on", "in", "out") or e.object == "hand":
            continue
        if e.relation == "out":
            continue
        if e.object == TABLE:
            if e.relation != "on":
                return False
            continue
        tgt = graph.get(e.object)
        sub = graph.get(e.subject)
        if tgt is None or sub is None:
            return False
        if e.relation == "in" and (tgt.category not in _CONTAINERS or sub.category in ("box", "lid_box", "cabinet")):
            return False  # boxes are only ever on something to the analyser
        if e.relation == "in" and tgt.category in ("bowl", "plate"):
            where = graph.location(tgt.id)
            if where is not None and where.object != TABLE:
                return False  # on a dish inside a box, the box is the closer container to the analyser
        if e.relation == "on":
            if sub.category in ("box", "lid_box"):
                if tgt.category not in ("box", "lid_box"):
                    return False
            elif not (tgt.category == "box" or (tgt.category == "lid_box" and tgt.state == "closed")):
                return False
            elif tgt.category == "box" and 2 * body_of(sub.category, _asset(sub)).half[1] < ON_RIM_MIN_HEIGHT:
                return False  # a cube on an open box's rim is at the analyser's in-box threshold
    return True


def _rng(name: str, attempt: int) -> random.Random:
    return random.Random(f"robosr.layout:{name}:{attempt}")


def _footprint(o: ObjectGeometry) -> float:
    return max(o.half[0], o.half[2]) + (1.4 if o.category == "mug" or any(k == "handle" for k, _ in o.keypoints) else 0)


def _free(x: float, z: float, r: float, others: list[ObjectGeometry], margin: float) -> bool:
    return all(math.hypot(x - o.centre[0], z - o.centre[2]) >= r + _footprint(o) + margin for o in others)


def _template(node: Node, previous: ObjectGeometry | None) -> ObjectGeometry:
    asset = _asset(node)
    body = body_of(node.category, asset)
    colour = node.colours[0] if node.colours else None
    yaw = previous.yaw if previous is not None else 0.0
    kps = tuple((k, (0.0, 0.0, 0.0)) for k, _ in body.keypoints)
    return ObjectGeometry(node.id, node.category, (0.0, 0.0, 0.0), body.half, yaw, colour, asset,
                          state=node.state if node.category == "lid_box" else None, keypoints=kps)


def _upright(o: ObjectGeometry) -> ObjectGeometry:
    b = body_of(o.category, o.asset)
    return replace(o, half=b.half)


def _lying(o: ObjectGeometry) -> ObjectGeometry:
    b = body_of(o.category, o.asset)
    opts = resting_half_heights(b)
    hy = min(opts)
    rest = sorted(b.half, reverse=True)
    rest.remove(hy)
    return replace(o, half=(rest[0], hy, rest[1]))


def _at(o: ObjectGeometry, x: float, bottom: float, z: float) -> ObjectGeometry:
    return replace(o, centre=(x, bottom + o.half[1], z))


def _place_table(o: ObjectGeometry, placed: list[ObjectGeometry], name: str) -> ObjectGeometry:
    o = _upright(o)
    r = _footprint(o)
    on_table = [p for p in placed if abs(p.bottom - TABLE_TOP) < 1.0 or p.drawers]
    for attempt in range(400):
        g = _rng(name, attempt)
        x, z = g.uniform(-75 + r, 75 - r), g.uniform(-36 + r, 36 - r)
        if _free(x, z, r, on_table, 2.0 if attempt < 300 else 0.5):
            return _at(o, x, TABLE_TOP, z)
    return _at(o, 0.0, TABLE_TOP, 0.0)


def _place_in(o: ObjectGeometry, c: ObjectGeometry, inside: list[ObjectGeometry], name: str,
              drawer: tuple[tuple[float, float, float], tuple[float, float, float], float] | None = None) -> ObjectGeometry:
    if drawer is not None:
        centre, half, yaw = drawer
        floor = centre[1] - half[1] + BOX_WALL
        room_x, room_z, top = half[0] - 2.2, half[2] - 2.2, centre[1] + half[1]
    elif c.category in ("bowl", "plate"):
        centre, yaw = c.centre, c.yaw
        return _at(_upright(o), centre[0], c.top, centre[2])
    else:
        centre, yaw = c.centre, c.yaw
        floor = c.bottom + BOX_WALL
        room_x, room_z, top = BOX_HALF[0] - 2.5, BOX_HALF[2] - 2.5, c.top
    cand = _upright(o)
    if floor + 2 * cand.half[1] > top + (1.2 if drawer is not None else 2.2) or cand.half[1] + floor > top + 1.2:
        cand = _lying(o)
    r = _footprint(cand)
    best: tuple[float, float, float] | None = None
    for attempt in range(300):
        g = _rng(name, attempt)
        lx, lz = g.uniform(-room_x + r, room_x - r) if room_x > r else 0.0, \
            g.uniform(-room_z + r, room_z - r) if room_z > r else 0.0
        cy, sy = math.cos(yaw), math.sin(yaw)
        x, z = centre[0] + cy * lx + sy * lz, centre[2] - sy * lx + cy * lz
        if drawer is None and (abs(x - centre[0]) > 11.0 or abs(z - centre[2]) > 7.0):
            continue
        clear = min((math.hypot(x - o.centre[0], z - o.centre[2]) - r - _footprint(o) for o in inside), default=99.0)
        near_dish = any(math.hypot(x - o.centre[0], z - o.centre[2]) < DISH_CLEARANCE for o in inside
                        if o.category in ("bowl", "plate") or cand.category in ("bowl", "plate"))
        if near_dish:
            continue  # it would read as inside the bowl or plate
        if clear >= 0.4:
            return _at(cand, x, floor, z)
        if best is None or clear > best[0]:
            best = (clear, x, z)
    if best is None:
        return _at(cand, centre[0], floor, centre[2])
    return _at(cand, best[1], floor, best[2])


def layout(graph: SceneGraph, previous: Layout | None = None) -> Layout:
    """Poses for every object of ``graph`` (see the module docstring)."""
    prev = previous or Layout()
    objs = {n.id: n for n in graph.nodes if n.id != TABLE and n.category != "drawer"}
    loc = {e.subject: e for e in graph.edges if e.relation in ("on", "in", "out") and e.subject in objs}
    out = Layout()
    moved: set[str] = set()

    def parent(name: str) -> str | None:
        e = loc.get(name)
        if e is None or e.object == TABLE or e.object == "hand":
            return None
        return e.object.split("/")[0] if "/" in e.object else e.object

    order: list[str] = []
    seen: set[str] = set()

    def visit(name: str, depth: int = 0) -> None:
        if name in seen or depth > len(objs):
            return
        p = parent(name)
        if p is not None and p in objs:
            visit(p, depth + 1)
        seen.add(name)
        order.append(name)

    for name in objs:
        visit(name)
    for name in order:
        node = objs[name]
        old = prev.poses.get(name)
        tmpl = _template(node, old)
        e = loc.get(name)
        p = parent(name)
        same = old is not None and e is not None and prev.edges.get(name) == e and "/" not in e.object
        if same and old is not None and (p is None or p not in moved):
            pose = replace(old, state=tmpl.state)
        elif same and old is not None and p is not None and p in prev.poses and p in out.poses:
            a, b = prev.poses[p].centre, out.poses[p].centre
            shifted = (old.centre[0] + b[0] - a[0], old.centre[1] + b[1] - a[1], old.centre[2] + b[2] - a[2])
            pose = replace(old, centre=shifted, state=tmpl.state)
            moved.add(name)
        else:
            moved.add(name)
            kept = [prev.poses[k] for k in prev.poses if k not in out.poses and prev.edges.get(k) == loc.get(k)]
            pose = _fresh(tmpl, e, out, name, graph, kept)
        if node.category == "cabinet" or pose.category == "cabinet":
            opened = {graph.node(pn).id.rsplit("/", 1)[1] for pn in graph.parts_of(name) if graph.node(pn).is_open}
            pose = replace(pose, drawers=cabinet_drawers(pose.centre, pose.yaw, opened))
        if "handle" in (k for k, _ in pose.keypoints):
            from robosr.perception.bodies import MUG_HANDLE
            from robosr.perception.objects import rotate_yaw

            kp = rotate_yaw(MUG_HANDLE, pose.yaw)
            pose = replace(pose, keypoints=(("handle", (pose.centre[0] + kp[0], pose.centre[1], pose.centre[2] + kp[2])),))
        out.poses[name] = pose
        if e is not None:
            out.edges[name] = e
    return out


def _fresh(o: ObjectGeometry, e: Edge | None, out: Layout, name: str, graph: SceneGraph,
           kept: list[ObjectGeometry] = ()) -> ObjectGeometry:  # type: ignore[assignment]
    placed = list(out.poses.values()) + [k for k in kept if k.name not in out.poses]
    if e is None or e.relation == "out" or e.object == "hand":
        return _at(_upright(o), 95.0 + 6 * (len(placed) % 5), -10.0, -30 + 12 * (len(placed) // 5))
    if e.object == TABLE:
        return _place_table(o, placed, name)
    target = e.object
    if "/" in target:
        cab = out.poses[target.split("/")[0]]
        d = next(d for d in cab.drawers if d.part == target.rsplit("/", 1)[1])
        inside = [p for p in placed if _inside_drawer(p, d)]
        return _place_in(o, cab, inside, name, (d.centre, d.half, d.yaw))
    s = out.poses[target]
    if e.relation == "in":
        inside = [p for p in placed if graph.location(p.name) == Edge(p.name, "in", target)]
        return _place_in(o, s, inside, name)
    if o.category in ("box", "lid_box"):
        return _at(o, s.centre[0] + 0.5, s.support_top, s.centre[2] - 0.5)
    return _at(_upright(o), s.centre[0], s.support_top, s.centre[2])


def _inside_drawer(p: ObjectGeometry, d: object) -> bool:
    lx, _, lz = to_local(p.centre, d.centre, d.yaw)  # type: ignore[attr-defined]
    return abs(lx) < d.half[0] and abs(lz) < d.half[2]  # type: ignore[attr-defined]


def layout_from_objects(graph: SceneGraph, objects: Mapping[str, ObjectGeometry]) -> Layout:
    """A layout seeded with known poses (a config's), as if they had been laid out for ``graph``."""
    lay = Layout(dict(objects), {e.subject: e for e in graph.edges if e.relation in ("on", "in", "out")})
    return layout(graph, lay)


__all__ = ["Layout", "layout", "layout_from_objects", "representable"]
