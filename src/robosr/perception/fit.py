"""Per-instance point clouds and their fit: back-projection, cleaning, box fit, yaw, tilt, keypoints.

Vectorised numpy over the whole image, then per instance on its points:

* **cleaning**: noisy depth is smoothed inside instances (:mod:`robosr.perception.denoise`; clean
  frames are untouched), the mask is eroded by one pixel (mask-edge bleed: boundary pixels mix the depth of
  the object and what is behind it; an instance too small to survive keeps its raw pixels), pixels
  without depth are dropped, and depth outliers outside ``[q1 - 3 IQR - 0.5, q3 + 3 IQR + 0.5]``
  of the instance's camera z are removed;
* **extent**: the top is the 99th percentile height; the vertical half extent is the category's body
  size (GEOMETRY.md) — for assets that may lie on their side, the smallest resting half-height that
  covers the observed vertical extent; an open lid box is recognised by its standing lid;
* **footprint and yaw**: the minimum-area rectangle (2-degree search) of the points in the top band,
  or the bounding square for cylinders; the long side is the body's local x;
* **keypoints**: a mug's handle is the points beyond the body radius at handle height; it fixes the
  mug's yaw and the ``handle`` keypoint a grasp controller needs;
* **tilt**: for vertically elongated bodies, the principal axis of the points (PCA) gives the lean.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

from robosr.perception.bodies import (
    BODIES,
    BOX_HALF,
    CABINET_HALF,
    DRAWER_LOCAL_Y,
    DRAWER_TRAVEL,
    LID_HALF,
    MUG_HANDLE,
    Shape,
    body_of,
    category_of,
    resting_half_heights,
)
from robosr.perception.frame import Frame, Label
from robosr.perception.objects import ObjectGeometry, cabinet_drawers, rotate_yaw

if TYPE_CHECKING:
    import numpy as np

    from robosr.perception.camera import Camera

MIN_POINTS = 6
TOP_BAND = 2.0
"""The top height is the median of the points within this of the 97th height percentile (scene units)."""
_ANGLES: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None


def quantiles(a: np.ndarray, qs: Sequence[float]) -> list[float]:
    """``np.percentile(a, qs)`` (linear interpolation) of a 1-D array, by one partition: the same
    values without percentile's per-call overhead, which dominated the per-instance fit."""
    import numpy as np

    n = len(a)
    pos = [q / 100 * (n - 1) for q in qs]
    ks = sorted({min(n - 1, int(p) + d) for p in pos for d in (0, 1)})
    part = np.partition(a, ks)
    out = []
    for p in pos:
        lo = int(p)
        hi = min(n - 1, lo + 1)
        out.append(float(part[lo] + (part[hi] - part[lo]) * (p - lo)))
    return out


def erode_ids(ids: np.ndarray) -> np.ndarray:
    """Instance ids with every pixel whose 4-neighbourhood is not all the same id set to 0."""
    import numpy as np

    out = ids.copy()
    same = np.ones(ids.shape, dtype=bool)
    same[1:, :] &= ids[1:, :] == ids[:-1, :]
    same[:-1, :] &= ids[:-1, :] == ids[1:, :]
    same[:, 1:] &= ids[:, 1:] == ids[:, :-1]
    same[:, :-1] &= ids[:, :-1] == ids[:, 1:]
    same[0, :] = same[-1, :] = False
    same[:, 0] = same[:, -1] = False
    out[~same] = 0
    return out


def instance_points(frame: Frame, camera: Camera, stride: int = 1) -> dict[int, np.ndarray]:
    """Cleaned world points (N, 3) of every labelled instance (see the module docstring)."""
    import numpy as np

    from robosr.perception.denoise import denoised_depth

    ids = frame.masks[::stride, ::stride]
    depth = denoised_depth(frame.depth, frame.masks)[::stride, ::stride]
    eroded = erode_ids(frame.masks)[::stride, ::stride]
    out: dict[int, np.ndarray] = {}
    raw_counts = np.bincount(ids.ravel(), minlength=1) if ids.size else np.zeros(1, dtype=np.int64)
    ero_counts = np.bincount(eroded.ravel(), minlength=len(raw_counts))
    small = {int(i) for i in np.flatnonzero((ero_counts[: len(raw_counts)] < MIN_POINTS) & (raw_counts > 0)) if i}
    use = eroded.copy()
    if small:
        keep = np.isin(ids, list(small))
        use[keep] = ids[keep]
    valid = (use > 0) & (depth > 0)
    vs, us = np.nonzero(valid)
    if not len(vs):
        return out
    sel = use[vs, us]
    z = depth[vs, us]
    order = np.argsort(sel.astype(np.uint16) if sel.max() < 65536 else sel, kind="stable")  # radix sort
    sel, us, vs, z = sel[order], us[order], vs[order], z[order]
    pts = camera.back_project(us * stride + (stride - 1) / 2, vs * stride + (stride - 1) / 2, z)
    uniq, starts = np.unique(sel, return_index=True)
    bounds = list(starts[1:]) + [len(sel)]
    for i, a, b in zip(uniq, starts, bounds):
        zz = z[a:b]
        q1, q3 = quantiles(zz, (25, 75))
        iqr = q3 - q1
        ok = (zz >= q1 - 3 * iqr - 0.5) & (zz <= q3 + 3 * iqr + 0.5)
        out[int(i)] = pts[a:b][ok]
    return out


def _min_area_rect(xz: np.ndarray) -> tuple[float, float, float, float, float]:
    """``(cx, cz, theta, e1, e2)``: centre, angle of the first side from +x (towards +z), half sides."""
    import numpy as np

    global _ANGLES
    if len(xz) > 12:
        from scipy.spatial import ConvexHull, QhullError

        with contextlib.suppress(QhullError):  # degenerate (collinear) points: use them all
            xz = xz[ConvexHull(xz).vertices]  # the rectangle only depends on the hull
    if _ANGLES is None:
        a = np.radians(np.arange(0.0, 90.0, 2.0))
        _ANGLES = (a, np.stack([np.cos(a), np.sin(a)]), np.stack([-np.sin(a), np.cos(a)]))  # angles, (2, A) x2
    ang, d1, d2 = _ANGLES
    p1, p2 = xz @ d1, xz @ d2
    w1 = p1.max(0) - p1.min(0)
    w2 = p2.max(0) - p2.min(0)
    k = int(np.argmin(w1 * w2))
    m1 = (p1[:, k].max() + p1[:, k].min()) / 2
    m2 = (p2[:, k].max() + p2[:, k].min()) / 2
    c = m1 * d1[:, k] + m2 * d2[:, k]
    return float(c[0]), float(c[1]), float(ang[k]), float(w1[k] / 2), float(w2[k] / 2)


def _wrap(a: float, period: float) -> float:
    return (a + period / 2) % period - period / 2


def resolve_category(label: str) -> tuple[str, str | None]:
    """``(category, asset)`` of a segmenter's category word (an asset id names its body)."""
    if label in ("cube", "mug", "box", "lid_box", "drawer", "cabinet", "item", "bowl", "plate", "book", "can"):
        return label, None
    if label in BODIES:
        return category_of(label), label
    return "item", None


def fit_object(pts: np.ndarray, label: Label, camera_pos: Sequence[float], tilt_min: float = math.radians(12),
               tilt_max: float = math.radians(65), support_y: float | None = None) -> ObjectGeometry:
    """Geometry of one instance from its cleaned points (``name`` is left empty for the tracker)."""
    import numpy as np

    category, asset = resolve_category(label.category)
    body = body_of(category, asset)
    y = pts[:, 1]
    p97, y_low = quantiles(y, (97, 1))
    y_top = float(np.median(y[y > p97 - TOP_BAND]))  # robust to depth noise: the top face's median height
    extent = y_top - y_low
    hx, hy, hz = body.half
    generic = asset is None and category not in BODIES  # no body size known: measure it
    if body.shape is Shape.BOX and body.rests_on_any_face and hy > 1.25 * max(hx, hz) and len(pts) >= 10:
        lean = _lean(pts, camera_pos, (hx, hy, hz), support_y, tilt_min / 2)
        p99, p1 = quantiles(pts[:, 1], (99, 1))
        span = p99 - p1
        if lean is not None and tilt_min <= lean[0] <= tilt_max and \
                span >= 0.7 * 2 * (hy * math.cos(lean[0]) + hz * math.sin(lean[0])):  # upright, leaning on something
            tilt, yaw, centre = lean
            return ObjectGeometry("", category, centre, body.half, yaw, label.colour, asset, tilt=tilt,
                                  score=label.score, pixels=len(pts))
    state = None
    if category == "lid_box":
        is_open = extent > 14.0
        state = "open" if is_open else "closed"
        cy = y_top - (BOX_HALF[1] + 2 * LID_HALF[2] if is_open else BOX_HALF[1] + 2 * LID_HALF[1])
    elif generic:
        hy = max(extent / 2, 0.2)
        cy = y_top - hy
    else:
        if body.rests_on_any_face:
            opts = sorted(resting_half_heights(body))
            hy = next((h for h in opts if 2 * h >= extent - 0.4), opts[-1])
            if support_y is not None and y_top - 2 * hy - support_y > 1.0:  # bottom hidden: stands on the table?
                hy = next((h for h in opts if abs(y_top - 2 * h - support_y) < 1.0), hy)
            if hy != body.half[1]:
                rest = sorted((v for v in body.half), reverse=True)
                rest.remove(hy)
                hx, hz = rest[0], rest[1]
        cy = y_top - hy
    cylinder = body.shape is Shape.CYLINDER and hy == body.half[1]
    if cylinder:
        sel = pts[y > y_top - min(1.0, hy)]
    else:  # the whole visible body above its support gives the footprint
        sel = pts[y > cy - hy + 0.3]
        if state == "open":
            sel = sel[sel[:, 1] < cy + BOX_HALF[1] + 0.5]
    if len(sel) < 4:
        sel = pts
    xz = sel[:, [0, 2]]
    cam = np.array([camera_pos[0], camera_pos[2]], dtype=float)
    yaw = 0.0
    tilt = 0.0
    keypoints: tuple[tuple[str, tuple[float, float, float]], ...] = ()
    if cylinder:
        lo, hi = xz.min(0), xz.max(0)
        c = (lo + hi) / 2
        for a in (0, 1):  # amodal completion: a partly hidden (or edge-eroded) disk extends away from the camera
            e = (hi[a] - lo[a]) / 2
            if e < hx - 0.3:
                c[a] += math.copysign(hx - e, c[a] - cam[a])
        cx, cz = float(c[0]), float(c[1])
        r = np.hypot(pts[:, 0] - cx, pts[:, 2] - cz)
        disk = y[(r < 0.6 * hx) & (y > p97 - TOP_BAND)]
        if len(disk) >= 10:  # the top band's median mixes in the upper side: the disk's interior alone
            top = float(np.median(disk))
            if top > y_top:  # (a hollow body's interior is lower: keep the band's estimate)
                cy += top - y_top
                y_top = top
    else:
        cx, cz, theta, e1, e2 = _min_area_rect(xz)
        u1, u2 = np.array([math.cos(theta), math.sin(theta)]), np.array([-math.sin(theta), math.cos(theta)])
        if e1 < e2:
            theta += math.pi / 2
            u1, u2, e1, e2 = u2, -u1, e2, e1
        yaw = _wrap(-theta, math.pi / 2 if category == "cube" else math.pi)
        if generic:
            hx, hz = e1, e2
        else:  # amodal completion with the body's size: the hidden part lies away from the camera
            c = np.array([cx, cz])
            for u, e, prior in ((u1, e1, hx), (u2, e2, hz)):
                if e < prior - 0.4:
                    c = c + math.copysign(prior - e, float(u @ (c - cam))) * u
            cx, cz = float(c[0]), float(c[1])
    if any(k == "handle" for k, _ in body.keypoints) and hy == body.half[1]:
        d = pts[:, [0, 2]] - np.array([cx, cz])
        r = np.hypot(d[:, 0], d[:, 1])
        h = pts[(r > body.half[0] + 0.45) & (np.abs(pts[:, 1] - cy) < 1.6)]
        if len(h) >= 3:
            v = h[:, [0, 2]].mean(0) - np.array([cx, cz])
            yaw = math.atan2(-float(v[1]), float(v[0]))
            kp = rotate_yaw(MUG_HANDLE, yaw)
            keypoints = (("handle", (cx + kp[0], cy + kp[1], cz + kp[2])),)
    centre = (cx, cy, cz)
    return ObjectGeometry("", category, centre, (hx, hy, hz), yaw, label.colour, asset, state=state, tilt=tilt,
                          keypoints=keypoints, score=label.score, pixels=len(pts))


def _lean(pts: np.ndarray, camera_pos: Sequence[float], half: tuple[float, float, float],
          support_y: float | None = None, upright_below: float = 0.0) -> tuple[float, float, tuple[float, float, float]] | None:
    """``(tilt, yaw, centre)`` of a leaning flat body (a book) from its points.

    A body tilted by ``tilt`` towards its local +z has the face normal ``(sin yaw cos tilt, -sin tilt,
    cos yaw cos tilt)``; the least principal axis of the points starts it, and the orientation whose
    box around the points is smallest refines it (the seen side faces of a thin body bias PCA).  The
    centre is completed amodally with the body's size: along the width the hidden part lies away from the camera; along the height, at the
    bottom when the lowest point is clear of the support, else at the top; and ``half[2]`` behind
    the seen face."""
    import numpy as np

    mean = pts.mean(0)
    cov = np.cov((pts - mean).T)
    w, v = np.linalg.eigh(cov)
    if w[2] < 1.3 * w[1]:
        return None  # not elongated enough to have a direction
    n = v[:, 0] if v[1, 0] <= 0 else -v[:, 0]
    horiz = math.hypot(float(n[0]), float(n[2]))
    if horiz < 1e-6:
        return None  # lying flat
    tilt = math.atan2(-float(n[1]), horiz)
    if tilt < upright_below:
        return None  # upright: not leaning (spares the refinement)
    tilt, yaw = _refine_lean(pts - mean, tilt, math.atan2(float(n[0]), float(n[2])))
    across, up, n = _lean_axes(tilt, yaw)
    cam = np.asarray(camera_pos, dtype=float)
    rel = pts - mean
    hx, hy, hz = half
    s_w, s_u = rel @ across, rel @ up
    cw = (float(s_w.max()) + float(s_w.min())) / 2
    ew = (float(s_w.max()) - float(s_w.min())) / 2
    if ew < hx - 0.3:  # the hidden part of the width lies away from the camera
        cw += math.copysign(hx - ew, float(across @ (mean + across * cw - cam)))
    lo, hi = float(s_u.min()), float(s_u.max())
    cu = (lo + hi) / 2
    if (hi - lo) / 2 < hy - 0.3:
        bottom_hidden = support_y is not None and float(pts[:, 1].min()) > support_y + 1.0
        cu = hi - hy if bottom_hidden else lo + hy
    face = mean + across * cw + up * cu
    normal = n if float(n @ (face - cam)) >= 0 else -n  # pointing away from the camera, into the body
    s_n = rel @ normal
    near = s_n[s_n < quantiles(s_n, (5,))[0] + 0.4]  # the seen face (side faces span the thickness behind it)
    c = face + normal * (float(np.median(near)) + hz)
    return tilt, yaw, (float(c[0]), float(c[1]), float(c[2]))


def _lean_axes(tilt: float, yaw: float) -> np.ndarray:
    """Rows: local x (across), local y (up) and local z (face normal) of a body leaning by ``tilt``."""
    import numpy as np

    st, ct, sy, cy = math.sin(tilt), math.cos(tilt), math.sin(yaw), math.cos(yaw)
    return np.array([[cy, 0.0, -sy], [sy * st, ct, cy * st], [sy * ct, -st, cy * ct]])


def _refine_lean(rel: np.ndarray, tilt: float, yaw: float) -> tuple[float, float]:
    """Coordinate descent on (tilt, yaw) for the least volume of the points' box (2-98 % extents)."""
    import numpy as np

    sample = rel[:: max(1, len(rel) // 400)]

    def volumes(cands: list[tuple[float, float]]) -> np.ndarray:
        axes = np.stack([_lean_axes(t, y) for t, y in cands])  # (C, 3, 3)
        q = np.percentile(np.einsum("nk,cjk->cnj", sample, axes), [2, 98], axis=1)  # (2, C, 3)
        return np.prod(q[1] - q[0], axis=1)

    best = float(volumes([(tilt, yaw)])[0])
    for step in (math.radians(4), math.radians(2), math.radians(1), math.radians(0.5)):
        while True:
            cands = [(tilt + step, yaw), (tilt - step, yaw), (tilt, yaw + step), (tilt, yaw - step)]
            v = volumes(cands)
            k = int(np.argmin(v))
            if not v[k] < best - 1e-12:
                break
            best, (tilt, yaw) = float(v[k]), cands[k]
    return tilt, yaw


def attach_drawers(cabinet: ObjectGeometry, drawer_pts: Sequence[np.ndarray]) -> ObjectGeometry:
    """Give a fitted cabinet its drawers: part from the height in the cabinet, open when slid out.

    The cabinet's front is the side its drawers are seen on (its yaw is flipped by pi if needed); a
    drawer that was not seen is reported closed (the belief keeps what was last seen)."""
    from dataclasses import replace

    import numpy as np

    yaw = cabinet.yaw
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])  # world offset -> cabinet frame (yaw^-1)
    locals_ = [(pts - np.asarray(cabinet.centre)) @ rot.T for pts in drawer_pts if len(pts)]
    if locals_ and float(np.mean(np.concatenate([lp[:, 2] for lp in locals_]))) < 0:
        yaw = _wrap(yaw + math.pi, 2 * math.pi)
        locals_ = [lp * np.array([-1.0, 1.0, -1.0]) for lp in locals_]
    opened: set[str] = set()
    seen: set[str] = set()
    for lp in locals_:
        part = min(DRAWER_LOCAL_Y, key=lambda k: abs(DRAWER_LOCAL_Y[k] - float(np.median(lp[:, 1]))))
        seen.add(part)
        if quantiles(lp[:, 2], (95,))[0] > CABINET_HALF[2] + DRAWER_TRAVEL / 2:
            opened.add(part)
    return replace(cabinet, yaw=yaw, drawers=cabinet_drawers(cabinet.centre, yaw, opened, seen))


def support_height(frame: Frame, camera: Camera, step: int = 8) -> float | None:
    """Height of the dominant support plane (the table) from background pixels: the median height of
    a sparse sample of pixels that have depth but no instance."""
    import numpy as np

    ids, depth = frame.masks[::step, ::step], frame.depth[::step, ::step]
    vs, us = np.nonzero((ids == 0) & (depth > 0))
    if len(vs) < 20:
        return None
    pts = camera.back_project(us * step + 0.0, vs * step + 0.0, depth[vs, us])
    return float(np.median(pts[:, 1]))


def fit_instances(points: Mapping[int, np.ndarray], labels: Mapping[int, Label], camera: Camera,
                  support_y: float | None = None) -> dict[int, ObjectGeometry]:
    """Fit every instance; drawers are folded into the nearest cabinet."""
    import numpy as np

    out: dict[int, ObjectGeometry] = {}
    drawers: list[np.ndarray] = []
    for i, pts in points.items():
        if len(pts) < 3:
            continue
        if resolve_category(labels[i].category)[0] == "drawer":
            drawers.append(pts)
            continue
        out[i] = fit_object(pts, labels[i], camera.position, support_y=support_y)
    cabinets = [i for i, o in out.items() if o.category == "cabinet"]
    for i in cabinets:
        mine = [d for d in drawers if len(cabinets) == 1
                or min(cabinets, key=lambda j: float(np.linalg.norm(np.array(out[j].centre) - d.mean(0)))) == i]
        out[i] = attach_drawers(out[i], mine)
    return out


__all__ = ["MIN_POINTS", "TOP_BAND", "attach_drawers", "erode_ids", "fit_instances", "fit_object", "instance_points", "quantiles",
           "support_height",
           "resolve_category"]
