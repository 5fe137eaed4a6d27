"""Geometry -> scene-graph rules.

The ``gsr`` rule set is the benchmark simulator's scene-graph analyser (GEOMETRY.md, "How the simulator
assigns relations"): one location edge per movable object, tested in the simulator's priority order
(drawer, box / lid box / bowl / plate, table, resting on a support, otherwise ``(out)table``), plus
part nodes for drawers and open/closed states.  Every threshold is a named field of
:class:`Tolerances` with the benchmark's value as default.  The ``full`` rule set adds the spatial
relations GSR scenes never contain (``adjacent``, ``tilted_against``, ``partially_occluded``,
see :mod:`robosr.perception.spatial`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

from robosr.perception.objects import ObjectGeometry, to_local, world_extent_xz
from robosr.registry import Registry
from robosr.schema.graph import AABB, Edge, Geometry, Node, Pose, SceneGraph
from robosr.schema.vocab import TABLE
from robosr.schema.wire import make_node
from robosr.world.belief import UNSEEN

BOXES = ("box", "lid_box")
DISHES = ("bowl", "plate")


@dataclass(frozen=True, slots=True)
class Tolerances:
    """Thresholds of the rules, in scene units unless named otherwise (defaults: GSR-bench's values)."""

    table_top: float = 2.0  # height of the table surface
    table_half_x: float = 88.0  # |x| below this is over the table
    table_half_z: float = 43.0
    table_centre_band: tuple[float, float] = (-1.0, 3.0)  # cube/mug centre height above the table top
    table_bottom_band: tuple[float, float] = (-1.0, 1.5)  # other items: bottom height above the table top
    box_in_dx: float = 12.3  # |dx| between centres for "in a box"
    box_in_dz: float = 8.3
    box_in_bottom: float = 1.0  # object bottom > box bottom - this
    box_in_centre: float = 2.0  # object centre < box top + this
    box_in_top: float = 3.0  # object top < box top + this
    dish_in_radius: float = 2.5  # horizontal distance to a bowl/plate centre for "in" it
    dish_in_band: float = 2.0  # object bottom within this above the dish top (or inside it)
    drawer_in_margin: float = 1.0  # |d| < drawer half size - this, in the drawer's frame
    drawer_in_bottom: float = 1.0  # object bottom > drawer bottom - this
    drawer_in_top: float = 2.0  # object top < drawer top + this
    on_dx: float = 11.5  # |dx| for resting on a box / closed lid box / bowl / plate
    on_dz: float = 7.5
    on_gap: float = 2.0  # |object bottom - support top| below this
    stack_overlap: float = 5.0  # boxes: x and z extents overlap by more than this
    stack_gap: float = 2.0  # boxes and cabinet: |bottom - support top| below this
    # full rule set (spatial relations)
    adjacent_gap: float = 1.0  # footprint gap between two objects on the same support
    adjacent_height_overlap: float = 0.5  # vertical overlap needed for adjacency
    tilt_min_deg: float = 12.0  # lean from vertical beyond which an object is tilted
    tilt_max_deg: float = 65.0  # beyond this it is lying, not leaning
    contact_gap: float = 1.2  # a tilted object's top within this of the object it leans on
    # partially_occluded (robosr.perception.occlusion; the clutter ground truth uses the same values):
    occlusion_min_fraction: float = 0.04  # share of the object's amodal silhouette another object hides
    occlusion_min_pixels: int = 20  # and at least this many pixels of it (at 640 x 480, scaled by area)


def _in_drawer(o: ObjectGeometry, cabinets: Sequence[ObjectGeometry], tol: Tolerances) -> str | None:
    best: tuple[float, str] | None = None
    for cab in cabinets:
        for d in cab.drawers:
            lx, _, lz = to_local(o.centre, d.centre, d.yaw)
            if abs(lx) >= d.half[0] - tol.drawer_in_margin or abs(lz) >= d.half[2] - tol.drawer_in_margin:
                continue
            if not (o.bottom > d.bottom - tol.drawer_in_bottom and o.top < d.top + tol.drawer_in_top):
                continue
            dist = math.dist(o.centre, d.centre)
            if best is None or dist < best[0]:
                best = (dist, f"{cab.name}/{d.part}")
    return best[1] if best else None


def _in_container(o: ObjectGeometry, containers: Sequence[ObjectGeometry], tol: Tolerances) -> str | None:
    best: tuple[float, str] | None = None
    for c in containers:
        if c.name == o.name:
            continue
        dx, dz = o.centre[0] - c.centre[0], o.centre[2] - c.centre[2]
        if c.category in BOXES:
            ok = (abs(dx) < tol.box_in_dx and abs(dz) < tol.box_in_dz and o.bottom > c.bottom - tol.box_in_bottom
                  and o.centre[1] < c.top + tol.box_in_centre and o.top < c.top + tol.box_in_top)
        else:
            ok = (math.hypot(dx, dz) < tol.dish_in_radius and c.bottom - tol.box_in_bottom < o.bottom
                  < c.top + tol.dish_in_band)
        if ok:
            dist = math.dist(o.centre, c.centre)
            if best is None or dist < best[0]:
                best = (dist, c.name)
    return best[1] if best else None


def _over_table(o: ObjectGeometry, tol: Tolerances) -> bool:
    return abs(o.centre[0]) < tol.table_half_x and abs(o.centre[2]) < tol.table_half_z


def _on_table(o: ObjectGeometry, tol: Tolerances) -> bool:
    if not _over_table(o, tol):
        return False
    if o.category in ("cube", "mug") and o.asset is None:
        lo, hi = tol.table_centre_band
        return lo <= o.centre[1] - tol.table_top <= hi
    lo, hi = tol.table_bottom_band
    return lo <= o.bottom - tol.table_top <= hi


def _on_support(o: ObjectGeometry, supports: Sequence[ObjectGeometry], tol: Tolerances) -> str | None:
    best: tuple[float, str] | None = None
    for s in supports:
        if s.name == o.name or (s.category == "lid_box" and s.state != "closed"):
            continue
        top = s.support_top
        if (abs(o.centre[0] - s.centre[0]) < tol.on_dx and abs(o.centre[2] - s.centre[2]) < tol.on_dz
                and abs(o.bottom - top) < tol.on_gap and o.centre[1] > top):
            dist = math.dist(o.centre, s.centre)
            if best is None or dist < best[0]:
                best = (dist, s.name)
    return best[1] if best else None


def _overlap(a: ObjectGeometry, b: ObjectGeometry) -> tuple[float, float]:
    (ax, az), (bx, bz) = world_extent_xz(a), world_extent_xz(b)
    ox = min(a.centre[0] + ax, b.centre[0] + bx) - max(a.centre[0] - ax, b.centre[0] - bx)
    oz = min(a.centre[2] + az, b.centre[2] + bz) - max(a.centre[2] - az, b.centre[2] - bz)
    return ox, oz


def _box_location(o: ObjectGeometry, objs: Sequence[ObjectGeometry], tol: Tolerances) -> Edge:
    if _over_table(o, tol) and abs(o.bottom - tol.table_top) < tol.stack_gap:
        return Edge(o.name, "on", TABLE)
    best: tuple[float, str] | None = None
    for s in objs:
        if s.name == o.name or not (s.category in BOXES or s.category == "mug"):
            continue
        ox, oz = _overlap(o, s)
        if ox > tol.stack_overlap and oz > tol.stack_overlap and abs(o.bottom - s.support_top) < tol.stack_gap:
            dist = math.dist(o.centre, s.centre)
            if best is None or dist < best[0]:
                best = (dist, s.name)
    return Edge(o.name, "on", best[1]) if best else Edge(o.name, "out", TABLE)


def locate(objs: Sequence[ObjectGeometry], tol: Tolerances = Tolerances()) -> dict[str, Edge]:
    """The location edge of every object, by the simulator's rules in its priority order."""
    cabinets = [o for o in objs if o.drawers]
    containers = [o for o in objs if o.category in BOXES or o.category in DISHES]
    out: dict[str, Edge] = {}
    for o in objs:
        if o.category in BOXES:
            out[o.name] = _box_location(o, objs, tol)
            continue
        if o.drawers or o.category == "cabinet":
            on = _over_table(o, tol) and abs(o.bottom - tol.table_top) < tol.stack_gap
            out[o.name] = Edge(o.name, "on" if on else "out", TABLE)
            continue
        where = _in_drawer(o, cabinets, tol)
        if where is None:
            where = _in_container(o, containers, tol)
        if where is not None:
            out[o.name] = Edge(o.name, "in", where)
        elif _on_table(o, tol):
            out[o.name] = Edge(o.name, "on", TABLE)
        else:
            s = _on_support(o, containers, tol)
            out[o.name] = Edge(o.name, "on", s) if s else Edge(o.name, "out", TABLE)
    return out


_EDGE_RANK = {"box": 0, "mug": 1, "cube": 2, "lid_box": 4}


def _edge_rank(o: ObjectGeometry) -> int:
    return 3 if o.asset is not None else _EDGE_RANK.get(o.category, 3)


def _node(o: ObjectGeometry) -> Node:
    aabb_half = (*world_extent_xz(o), o.half[1])
    lo = (o.centre[0] - aabb_half[0], o.centre[1] - aabb_half[2], o.centre[2] - aabb_half[1])
    hi = (o.centre[0] + aabb_half[0], o.centre[1] + aabb_half[2], o.centre[2] + aabb_half[1])
    geom = Geometry(Pose(o.centre, o.yaw), AABB(lo, hi))
    return make_node(o.name, o.state, geometry=geom)


def assemble(objs: Sequence[ObjectGeometry], edges: dict[str, Edge], spatial: Sequence[Edge] = ()) -> SceneGraph:
    """Nodes in ``objs`` order (a cabinet followed by its drawers), location edges in GSR's stored order
    (boxes, mugs, cubes, assets, lid boxes), then spatial edges."""
    nodes = [make_node(TABLE)]
    for o in objs:
        nodes.append(_node(o))
        for d in o.drawers:
            nodes.append(make_node(f"{o.name}/{d.part}", "open" if d.is_open else "closed",
                                   geometry=Geometry(Pose(d.centre, d.yaw)),
                                   extra_attributes=None if d.seen else {UNSEEN: "true"}))
    ordered = sorted(range(len(objs)), key=lambda i: _edge_rank(objs[i]))
    loc = [edges[objs[i].name] for i in ordered if objs[i].name in edges]
    part_of = [Edge(f"{o.name}/{d.part}", "part_of", o.name) for o in objs for d in o.drawers]
    return SceneGraph(tuple(nodes), tuple(loc) + tuple(spatial) + tuple(part_of))


@dataclass(frozen=True)
class RuleSetConfig:
    """Base of rule-set configs (registered in :data:`RULE_SETS`); ``build()`` gives the rules."""

    name: ClassVar[str] = ""
    tolerances: Tolerances = Tolerances()

    def build(self) -> RuleSet:
        return RuleSet(self.tolerances, spatial=False)


RULE_SETS: Registry[type[RuleSetConfig]] = Registry("rule set")


class RuleSet:
    """Geometry -> :class:`SceneGraph` with one set of tolerances."""

    def __init__(self, tolerances: Tolerances, *, spatial: bool) -> None:
        self.tolerances = tolerances
        self.spatial = spatial

    def graph(self, objs: Sequence[ObjectGeometry]) -> SceneGraph:
        edges = locate(objs, self.tolerances)
        extra: list[Edge] = []
        if self.spatial:
            from robosr.perception.spatial import spatial_edges

            extra = spatial_edges(objs, edges, self.tolerances)
        return assemble(objs, edges, extra)


@RULE_SETS.register("gsr")
@dataclass(frozen=True)
class GsrRules(RuleSetConfig):
    """The benchmark's analyser: location edges, parts and states."""

    name: ClassVar[str] = "gsr"


@RULE_SETS.register("full")
@dataclass(frozen=True)
class FullRules(RuleSetConfig):
    """``gsr`` plus ``adjacent``, ``tilted_against`` and ``partially_occluded``."""

    name: ClassVar[str] = "full"

    def build(self) -> RuleSet:
        return RuleSet(self.tolerances, spatial=True)


__all__ = ["RULE_SETS", "UNSEEN", "FullRules", "GsrRules", "RuleSet", "RuleSetConfig", "Tolerances", "assemble", "locate"]
