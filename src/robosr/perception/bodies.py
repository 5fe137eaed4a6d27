"""Body sizes of GSR-bench objects (``../shared/gsr/GEOMETRY.md``), shared by the rules and the renderer.

Scene units, y up; half extents are in the object's frame (x, y, z) with y vertical when the object
stands upright.  Cubes, mugs, boxes and lid boxes have the benchmark's exact physics sizes.  LIBERO
meshes are not public: each asset is a box or a cylinder whose upright half-height is the median
resting height of GEOMETRY.md and whose other half-extents are chosen so that every pose in the
sample configs rests on one of the body's faces (a milk carton lying in a box rests on its 2.2
side).  :func:`resting_half_heights` lists the half-heights a body can rest at; rebuilding a
graph from bare config positions picks the one that puts the body on a surface beneath it.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from functools import cache

from robosr.schema.vocab import DEFAULT_CATEGORIES


class Shape(StrEnum):
    BOX = "box"  # solid box
    CYLINDER = "cylinder"  # vertical cylinder, radius = half[0]
    OPEN_BOX = "open_box"  # container: floor + four walls
    CABINET = "cabinet"  # articulated: body + three drawers


@dataclass(frozen=True, slots=True)
class Body:
    """Shape and half extents ``(x, y, z)`` of one object kind; ``keypoints`` in the object frame."""

    shape: Shape
    half: tuple[float, float, float]
    keypoints: tuple[tuple[str, tuple[float, float, float]], ...] = ()
    rests_on_any_face: bool = False  # LIBERO assets may lie on their side

    @property
    def footprint_radius(self) -> float:
        return max(self.half[0], self.half[2])


TABLE_TOP = 2.0
TABLE_HALF = (90.0, 1.0, 45.0)  # 180 x 2 x 90, top surface at y = 2
BOX_WALL = 1.0  # floor and wall thickness of an open box
BOX_HALF = (12.5, 4.5, 8.5)  # floor 25 x 17, walls 8 high: centre 4.5 above the table
LID_HALF = (13.0, 0.75, 9.0)  # the hinged lid, 26 x 1.5 x 18
LID_OPEN_ANGLE_DEG = 30.0  # the simulator calls a lid open above this hinge angle
MUG_HANDLE = (3.0, 0.0, 0.0)

CABINET_HALF = (10.0, 9.5, 8.0)
DRAWER_PARTS = ("drawer_low", "drawer_middle", "drawer_high")
DRAWER_HALF = (8.5, 2.6, 6.5)  # approximated: the asset's drawer boxes are not public
DRAWER_LOCAL_Y = {"drawer_low": -5.6, "drawer_middle": 0.3, "drawer_high": 6.2}
DRAWER_LOCAL_Z = 0.5  # closed drawer centre along the cabinet's local z (front is +z)
DRAWER_TRAVEL = 11.0  # how far an open drawer slides out along local +z

_HANDLE = (("handle", MUG_HANDLE),)
BODIES: dict[str, Body] = {
    "cube": Body(Shape.BOX, (1.5, 1.5, 1.5)),
    "mug": Body(Shape.CYLINDER, (2.0, 2.5, 2.0), _HANDLE),
    "box": Body(Shape.OPEN_BOX, BOX_HALF),
    "lid_box": Body(Shape.OPEN_BOX, BOX_HALF),
    "short_cabinet": Body(Shape.CABINET, CABINET_HALF),
    # LIBERO assets (approximate; upright half-height = GEOMETRY.md's median resting height)
    "milk": Body(Shape.BOX, (2.2, 5.7, 2.2), rests_on_any_face=True),
    "ketchup": Body(Shape.BOX, (1.8, 4.5, 1.3), rests_on_any_face=True),
    "yellow_book": Body(Shape.BOX, (4.0, 3.1, 0.7), rests_on_any_face=True),
    "black_book": Body(Shape.BOX, (4.0, 3.5, 0.8), rests_on_any_face=True),
    "popcorn": Body(Shape.BOX, (1.9, 2.6, 1.15), rests_on_any_face=True),
    "alphabet_soup": Body(Shape.CYLINDER, (1.7, 2.5, 1.7), rests_on_any_face=True),
    "orange_juice": Body(Shape.BOX, (1.6, 2.2, 1.6), rests_on_any_face=True),
    "tomato_sauce": Body(Shape.CYLINDER, (1.6, 2.1, 1.6), rests_on_any_face=True),
    "butter": Body(Shape.BOX, (2.4, 1.6, 1.3), rests_on_any_face=True),
    "chocolate_pudding": Body(Shape.BOX, (2.0, 1.5, 1.2), rests_on_any_face=True),
    "bbq_sauce": Body(Shape.BOX, (1.8, 1.3, 1.1), rests_on_any_face=True),
    "cream_cheese": Body(Shape.BOX, (2.0, 1.1, 1.4), rests_on_any_face=True),
    "red_coffee_mug": Body(Shape.CYLINDER, (2.0, 2.0, 2.0), _HANDLE),
    "porcelain_mug": Body(Shape.CYLINDER, (2.0, 1.7, 2.0), _HANDLE),
    "white_yellow_mug": Body(Shape.CYLINDER, (2.0, 1.6, 2.0), _HANDLE),
    "bowl": Body(Shape.CYLINDER, (3.5, 1.1, 3.5)),
    "white_bowl": Body(Shape.CYLINDER, (3.5, 1.1, 3.5)),
    "red_bowl": Body(Shape.CYLINDER, (3.5, 1.1, 3.5)),
    "akita_black_bowl": Body(Shape.CYLINDER, (3.5, 1.1, 3.5)),
    "plate": Body(Shape.CYLINDER, (5.0, 0.3, 5.0)),
    # clutter-scene objects
    "book": Body(Shape.BOX, (3.0, 4.0, 0.6), rests_on_any_face=True),
    "can": Body(Shape.CYLINDER, (1.5, 2.5, 1.5), rests_on_any_face=True),
}
"""Body of each GSR kind (``cube``, ``mug``, ``box``, ``lid_box``) and each known asset id."""

DEFAULT_ITEM = Body(Shape.BOX, (2.0, 2.0, 2.0), rests_on_any_face=True)


def body_key(category: str, asset: str | None) -> str:
    """Which :data:`BODIES` entry an object uses: its asset id when known, else its category."""
    if asset is not None and asset in BODIES:
        return asset
    return category


def body_of(category: str, asset: str | None = None) -> Body:
    return BODIES.get(body_key(category, asset), DEFAULT_ITEM)


@cache
def category_of(asset: str) -> str:
    """robosr category of an asset id (``milk`` -> ``item``, ``red_bowl`` -> ``bowl``)."""
    return DEFAULT_CATEGORIES.infer(asset).category


def resting_half_heights(body: Body) -> tuple[float, ...]:
    """Half-heights the body can rest at: upright first, then (for assets) lying on its other faces."""
    hx, hy, hz = body.half
    if not body.rests_on_any_face:
        return (hy,)
    if body.shape is Shape.CYLINDER:
        return (hy, hx)
    return tuple(dict.fromkeys((hy, hx, hz)))


__all__ = [
    "BODIES", "BOX_HALF", "BOX_WALL", "CABINET_HALF", "DEFAULT_ITEM", "DRAWER_HALF", "DRAWER_LOCAL_Y",
    "DRAWER_LOCAL_Z", "DRAWER_PARTS", "DRAWER_TRAVEL", "LID_HALF", "LID_OPEN_ANGLE_DEG", "MUG_HANDLE",
    "TABLE_HALF", "TABLE_TOP", "Body", "Shape", "body_key", "body_of", "category_of", "resting_half_heights",
]
