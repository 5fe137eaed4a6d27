"""A pure-numpy ray caster: RGB, depth (camera z) and instance ids of boxes and vertical cylinders.

Why a ray caster and not a library renderer: GSR scenes are a few dozen boxes and cylinders, so an
exact analytic intersection per primitive is cheap; each primitive is intersected only with the rays
of its projected screen rectangle (a per-primitive z-buffer update), which keeps a 640 x 480 frame of
20 objects well under a second on one core with no GPU, no OpenGL context and no binary wheels to
trust on a headless CI machine; depth is exact (rays have camera z = 1, so the ray parameter *is* the
depth), and the same pass yields amodal silhouettes for occlusion ground truth.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from robosr.perception.camera import Camera

BOX, CYLINDER = 0, 1


@dataclass(frozen=True, slots=True)
class Prim:
    """One primitive: ``R`` maps local to world; a cylinder's axis is local y, radius ``half[0]``."""

    kind: int
    centre: np.ndarray  # (3,)
    R: np.ndarray  # (3, 3)
    half: np.ndarray  # (3,)
    instance: int  # 0 = background (the table)
    colour: tuple[int, int, int]


@dataclass(frozen=True, slots=True)
class Render:
    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float, 0 where nothing is hit
    ids: np.ndarray  # (H, W) int32 instance ids, 0 = background
    amodal: dict[int, np.ndarray]  # instance -> flat pixel indices of its full silhouette


def _corners(p: Prim) -> np.ndarray:
    s = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    half = p.half if p.kind == BOX else np.array([p.half[0], p.half[1], p.half[0]])
    return (s * half) @ p.R.T + p.centre


def _hit_box(o: np.ndarray, d: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t1 = (-half - o) * inv
        t2 = (half - o) * inv
    tlo = np.minimum(t1, t2)
    thi = np.maximum(t1, t2)
    tmin = np.nanmax(tlo, axis=1)
    tmax = np.nanmin(thi, axis=1)
    hit = (tmax >= np.maximum(tmin, 0.0)) & (tmin > 0)
    axis = np.argmax(tlo, axis=1)
    return np.where(hit, tmin, np.inf), axis


def _hit_cylinder(o: np.ndarray, d: np.ndarray, r: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    a = d[:, 0] ** 2 + d[:, 2] ** 2
    b = 2 * (o[:, 0] * d[:, 0] + o[:, 2] * d[:, 2])
    c = o[:, 0] ** 2 + o[:, 2] ** 2 - r * r
    disc = b * b - 4 * a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        t_side = (-b - np.sqrt(np.maximum(disc, 0))) / (2 * a)
    y_side = o[:, 1] + t_side * d[:, 1]
    side_ok = (disc >= 0) & (a > 1e-12) & (t_side > 0) & (np.abs(y_side) <= h)
    t = np.where(side_ok, t_side, np.inf)
    axis = np.zeros(len(o), dtype=np.int64)
    with np.errstate(divide="ignore", invalid="ignore"):
        for cap in (h, -h):
            tc = (cap - o[:, 1]) / d[:, 1]
            xc, zc = o[:, 0] + tc * d[:, 0], o[:, 2] + tc * d[:, 2]
            ok = (tc > 0) & (xc * xc + zc * zc <= r * r) & (tc < t)
            t = np.where(ok, tc, t)
            axis = np.where(ok, 1, axis)
    return t, axis


def render(prims: list[Prim], camera: Camera, *, amodal: bool = False) -> Render:
    h, w = camera.height, camera.width
    rays = camera.pixel_rays().reshape(-1, 3) @ camera.rotation().T  # world directions with camera z = 1
    origin = np.array(camera.position, dtype=float)
    depth = np.full(h * w, np.inf)
    ids = np.zeros(h * w, dtype=np.int32)
    shade = np.zeros(h * w, dtype=np.float64)
    colour = np.zeros((h * w, 3), dtype=np.float64)
    sil: dict[int, list[np.ndarray]] = {}
    light = np.array([0.3, 0.9, 0.4])
    light /= np.linalg.norm(light)
    for p in prims:
        u0, u1, v0, v1 = camera.pixel_box(_corners(p))
        if u0 >= u1 or v0 >= v1:
            continue
        idx = (np.arange(v0, v1)[:, None] * w + np.arange(u0, u1)[None, :]).ravel()
        d_l = rays[idx] @ p.R
        o_l = (origin - p.centre) @ p.R
        o_l = np.broadcast_to(o_l, d_l.shape)
        if p.kind == BOX:
            t, axis = _hit_box(o_l, d_l, p.half)
            normal_l = np.zeros_like(d_l)
            normal_l[np.arange(len(axis)), axis] = 1.0
        else:
            t, axis = _hit_cylinder(o_l, d_l, float(p.half[0]), float(p.half[1]))
            hitp = o_l + d_l * np.where(np.isfinite(t), t, 0)[:, None]
            normal_l = np.where(axis[:, None] == 1, np.array([0.0, 1.0, 0.0]), hitp * np.array([1.0, 0.0, 1.0]))
            normal_l /= np.maximum(np.linalg.norm(normal_l, axis=1, keepdims=True), 1e-9)
        hit = np.isfinite(t)
        if amodal and p.instance and hit.any():
            sil.setdefault(p.instance, []).append(idx[hit])
        closer = hit & (t < depth[idx])
        if not closer.any():
            continue
        k = idx[closer]
        depth[k] = t[closer]
        ids[k] = p.instance
        n_w = normal_l[closer] @ p.R.T
        shade[k] = 0.45 + 0.55 * np.abs(n_w @ light)
        colour[k] = p.colour
    depth = np.where(np.isfinite(depth), depth, 0.0)
    rgb = np.clip(colour * shade[:, None], 0, 255).astype(np.uint8).reshape(h, w, 3)
    am = {i: np.unique(np.concatenate(parts)) for i, parts in sil.items()}
    return Render(rgb, depth.reshape(h, w), ids.reshape(h, w), am)


__all__ = ["BOX", "CYLINDER", "Prim", "Render", "render"]
