"""Per-object geometry: what the rules read, whether it came from config poses or from an RGB-D fit.

Yaw follows the benchmark (three.js): a rotation ``yaw`` about +y maps the object's local +x axis to
``(cos yaw, 0, -sin yaw)`` and local +z to ``(sin yaw, 0, cos yaw)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from robosr.perception.bodies import (
    DRAWER_HALF,
    DRAWER_LOCAL_Y,
    DRAWER_LOCAL_Z,
    DRAWER_PARTS,
    DRAWER_TRAVEL,
    LID_HALF,
)

Vec = tuple[float, float, float]


def rotate_yaw(v: Vec, yaw: float) -> Vec:
    """``v`` from an object's frame to the world's (rotation about +y)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return (c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2])


def to_local(p: Vec, centre: Vec, yaw: float) -> Vec:
    """World point ``p`` in the frame of an object at ``centre`` with ``yaw``."""
    d = (p[0] - centre[0], p[1] - centre[1], p[2] - centre[2])
    return rotate_yaw(d, -yaw)


@dataclass(frozen=True, slots=True)
class DrawerGeometry:
    """One drawer of a cabinet, in world coordinates (its yaw is the cabinet's)."""

    part: str  # drawer_low | drawer_middle | drawer_high
    centre: Vec
    half: Vec
    yaw: float
    is_open: bool
    seen: bool = True  # False: not visible in this frame (its state is a default, not an observation)

    @property
    def bottom(self) -> float:
        return self.centre[1] - self.half[1]

    @property
    def top(self) -> float:
        return self.centre[1] + self.half[1]


def cabinet_drawers(centre: Vec, yaw: float, open_parts: frozenset[str] | set[str],
                    seen: frozenset[str] | set[str] | None = None) -> tuple[DrawerGeometry, ...]:
    """The three approximated drawers of a cabinet at ``centre``/``yaw``; open ones slid out along local +z."""
    out = []
    for part in DRAWER_PARTS:
        is_open = part in open_parts
        off = rotate_yaw((0.0, DRAWER_LOCAL_Y[part], DRAWER_LOCAL_Z + (DRAWER_TRAVEL if is_open else 0.0)), yaw)
        c = (centre[0] + off[0], centre[1] + off[1], centre[2] + off[2])
        out.append(DrawerGeometry(part, c, DRAWER_HALF, yaw, is_open, seen is None or part in seen))
    return tuple(out)


@dataclass(frozen=True, slots=True)
class ObjectGeometry:
    """One object as the rules see it.

    ``half`` is the half extent in the object frame with y vertical (for a body lying on its side,
    the vertical half extent is ``half[1]``); ``tilt`` is the lean from vertical (radians, a rotation
    about the local x axis after yaw, so the top leans towards local +z); ``occluded_by`` lists
    objects seen in front of this one (filled by the RGB-D front end from masks and depth).
    """

    name: str
    category: str
    centre: Vec
    half: Vec
    yaw: float = 0.0
    colour: str | None = None
    asset: str | None = None
    state: str | None = None  # open / closed (lid boxes)
    drawers: tuple[DrawerGeometry, ...] = ()
    tilt: float = 0.0
    keypoints: tuple[tuple[str, Vec], ...] = ()
    occluded_by: tuple[str, ...] = ()
    score: float = 1.0
    pixels: int = 0
    extra: tuple[tuple[str, str], ...] = field(default=())

    @property
    def vertical_half(self) -> float:
        """Half of the vertical extent; a body leaning by ``tilt`` (about its local x axis) is lower."""
        if not self.tilt:
            return self.half[1]
        return self.half[1] * math.cos(self.tilt) + self.half[2] * math.sin(self.tilt)

    @property
    def bottom(self) -> float:
        return self.centre[1] - self.vertical_half

    @property
    def top(self) -> float:
        return self.centre[1] + self.vertical_half

    @property
    def support_top(self) -> float:
        """Height something resting on this object sits at (a closed lid adds its thickness)."""
        if self.category == "lid_box" and self.state == "closed":
            return self.top + 2 * LID_HALF[1]
        return self.top

    def with_name(self, name: str) -> ObjectGeometry:
        return replace(self, name=name)


def world_extent_xz(obj: ObjectGeometry | DrawerGeometry) -> tuple[float, float]:
    """Axis-aligned half extents in x and z of a yawed box."""
    c, s = abs(math.cos(obj.yaw)), abs(math.sin(obj.yaw))
    hx, _, hz = obj.half
    return (c * hx + s * hz, s * hx + c * hz)


__all__ = ["DRAWER_HALF", "DrawerGeometry", "ObjectGeometry", "Vec", "cabinet_drawers", "rotate_yaw", "to_local",
           "world_extent_xz"]
