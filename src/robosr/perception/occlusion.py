"""``partially_occluded``: one definition, shared by perception and the renderer's ground truth.

**Definition.** B is ``partially_occluded`` by A when, of B's *amodal silhouette* in the image (the
pixels B's whole body would cover if nothing else were there, hidden parts included), at least
``Tolerances.occlusion_min_fraction`` — and at least ``Tolerances.occlusion_min_pixels`` pixels
(given at 640 x 480, scaled with the image area) — show A in front of B, while B itself is
visible (at least ``occlusion_min_pixels`` of its pixels are seen).  A part (a drawer) occludes as its parent (the cabinet).

The two sides differ only in where the amodal silhouette comes from, never in the rule:

* ground truth (:func:`robosr.sim.clutter.amodal_occlusion`): the renderer's exact silhouettes; a
  pixel of B's silhouette where A is the visible surface is one where A is in front of B;
* perception (:func:`fitted_occluders`): the silhouette of B's *fitted* body (box or upright
  cylinder at the fitted centre, half extents, yaw and tilt), ray-cast per pixel; a pixel of it shows
  A in front of B when A's mask is there and A's measured depth is less than the middle of B's
  fitted body along that pixel's ray (so a neighbour *behind* B, seen where the fitted silhouette
  overshoots the true one, does not count; pixels without depth are not counted).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING

from robosr.perception.bodies import Shape, body_of
from robosr.perception.objects import ObjectGeometry

if TYPE_CHECKING:
    import numpy as np

    from robosr.perception.camera import Camera

REFERENCE_PIXELS = 640 * 480
"""Image area at which ``occlusion_min_pixels`` is given."""


def min_pixels_for(n: int, width: int, height: int) -> int:
    """``n`` pixels at 640 x 480, scaled to a ``width`` x ``height`` image (at least 3)."""
    return max(3, round(n * width * height / REFERENCE_PIXELS))


def occluders_from_silhouettes(silhouettes: Mapping[int, np.ndarray], ids: np.ndarray, *,
                               in_front: Mapping[int, np.ndarray] | None = None, min_fraction: float,
                               min_pixels: int, parent: Mapping[int, int] | None = None) -> dict[int, set[int]]:
    """Instance B -> the instances A that hide enough of B's amodal silhouette (the definition above).

    ``silhouettes[B]``: flat pixel indices of B's amodal silhouette; ``ids``: the (flat or 2-D)
    instance image; ``in_front[B]``: optional boolean per silhouette pixel, whether what is seen there
    is in front of B (ground truth leaves it out: a visible other instance is in front by
    construction); ``parent`` maps part instances to the instance they occlude as."""
    import numpy as np

    flat = ids.ravel()
    out: dict[int, set[int]] = {}
    for b, sil in silhouettes.items():
        if not len(sil):
            continue
        seen = flat[sil]
        hidden = (seen != b) & (seen > 0)
        if in_front is not None:
            hidden &= in_front[b]
        if not hidden.any():
            continue
        owners = seen[hidden]
        if parent:
            owners = np.array([parent.get(int(j), int(j)) for j in owners], dtype=np.int64)
        need = max(min_pixels, min_fraction * len(sil))
        js, counts = np.unique(owners, return_counts=True)
        found = {int(j) for j, c in zip(js, counts) if c >= need and int(j) != b}
        if found:
            out[b] = found
    return out


def _rotation(o: ObjectGeometry) -> np.ndarray:
    import numpy as np

    c, s = math.cos(o.yaw), math.sin(o.yaw)
    ct, st = math.cos(o.tilt), math.sin(o.tilt)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]) @ np.array([[1, 0, 0], [0, ct, -st], [0, st, ct]])


def fitted_silhouette(o: ObjectGeometry, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """``(flat pixel indices, ray depth of the body's middle)`` of a fitted body's amodal silhouette.

    Rays have camera z = 1, so the ray parameter is the depth; the body is a box of ``o.half`` (yaw,
    then tilt about local x) or, for a standing cylindrical body, a vertical cylinder."""
    import numpy as np

    w = camera.width
    rot = _rotation(o)
    half = np.asarray(o.half, dtype=float)
    centre = np.asarray(o.centre, dtype=float)
    body = body_of(o.category, o.asset)
    cylinder = body.shape is Shape.CYLINDER and not o.tilt and o.half[1] == body.half[1]
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float) * half
    u0, u1, v0, v1 = camera.pixel_box(corners @ rot.T + centre)
    if u0 >= u1 or v0 >= v1:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    us = (np.arange(u0, u1) + 0.5 - camera.cx) / camera.fx
    vs = (np.arange(v0, v1) + 0.5 - camera.cy) / camera.fy
    uu, vv = np.meshgrid(us, vs)
    rays = np.stack([uu.ravel(), vv.ravel(), np.ones(uu.size)], axis=1) @ camera.rotation().T
    d = rays @ rot  # local directions
    o_l = (np.asarray(camera.position, dtype=float) - centre) @ rot
    with np.errstate(divide="ignore", invalid="ignore"):
        if cylinder:
            r, hy = half[0], half[1]
            a = d[:, 0] ** 2 + d[:, 2] ** 2
            b = 2 * (o_l[0] * d[:, 0] + o_l[2] * d[:, 2])
            c = o_l[0] ** 2 + o_l[2] ** 2 - r * r
            disc = b * b - 4 * a * c
            root = np.sqrt(np.maximum(disc, 0.0))
            s_in, s_out = (-b - root) / (2 * a), (-b + root) / (2 * a)
            axial = a <= 1e-12  # a ray along the axis: inside the circle or not at all
            s_in = np.where(axial, np.where(c <= 0, -np.inf, np.nan), s_in)
            s_out = np.where(axial, np.where(c <= 0, np.inf, np.nan), s_out)
            y1, y2 = (-hy - o_l[1]) / d[:, 1], (hy - o_l[1]) / d[:, 1]
            t_in = np.maximum(s_in, np.minimum(y1, y2))
            t_out = np.minimum(s_out, np.maximum(y1, y2))
            ok = ((disc >= 0) | axial) & ~np.isnan(s_in)
        else:
            t1, t2 = (-half - o_l) / d, (half - o_l) / d
            t_in = np.nanmax(np.minimum(t1, t2), axis=1)
            t_out = np.nanmin(np.maximum(t1, t2), axis=1)
            ok = np.ones(len(d), dtype=bool)
    ok &= (t_out >= t_in) & (t_out > 0)
    grid = (np.arange(v0, v1)[:, None] * w + np.arange(u0, u1)[None, :]).ravel()
    return grid[ok], (np.maximum(t_in[ok], 0.0) + t_out[ok]) / 2


def fitted_occluders(objs: Mapping[int, ObjectGeometry], masks: np.ndarray, depth: np.ndarray, camera: Camera, *,
                     min_fraction: float, min_pixels: int, parent: Mapping[int, int] | None = None) -> dict[int, set[int]]:
    """Perception's side of the definition: instance -> occluding instances, from fitted bodies."""
    import numpy as np

    flat_depth = depth.ravel()
    need = min_pixels_for(min_pixels, camera.width, camera.height)
    counts = np.bincount(masks.ravel())
    sils: dict[int, np.ndarray] = {}
    front: dict[int, np.ndarray] = {}
    for i, o in objs.items():
        if i >= len(counts) or counts[i] < need:
            continue  # not visible enough to be called partly hidden
        sil, mid = fitted_silhouette(o, camera)
        d = flat_depth[sil]
        sils[i], front[i] = sil, (d > 0) & (d < mid)
    found = occluders_from_silhouettes(sils, masks, in_front=front, min_fraction=min_fraction, min_pixels=need,
                                       parent=parent)
    return {i: {j for j in js if j in objs} for i, js in found.items()}


__all__ = ["REFERENCE_PIXELS", "fitted_occluders", "fitted_silhouette", "min_pixels_for", "occluders_from_silhouettes"]
