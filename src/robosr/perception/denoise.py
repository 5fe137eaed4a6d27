"""Depth noise: estimate it from the frame, and smooth it inside instances when it is large.

Depth noise moves back-projected points along their rays, and the fit reads tail statistics (the
top band of heights, the lowest percentile) that noise biases outwards: at 1.5 % of depth (the
``heavy`` level) a cube's top is read about a noise sigma too high and it floats off the table.
So the frame's relative depth noise is estimated first — from second differences of depth along
image rows inside instances (zero on a plane up to perspective, ``sqrt(6) * sigma`` for noise; the
median ignores folds and edges) — and, only above :data:`SMOOTH_ABOVE`, each pixel's depth is
replaced by the mean of the valid pixels of a ``(2 * SMOOTH_RADIUS + 1)``-square window that lies
wholly inside its instance and on one surface (pixels nearer an instance's edge or a depth step keep
their depth).  Clean frames are
untouched.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np

SMOOTH_ABOVE = 0.002
"""Relative depth noise (sigma / depth) above which instance depth is smoothed."""
SMOOTH_RADIUS = 2


def relative_depth_noise(depth: np.ndarray, ids: np.ndarray, row_step: int = 4) -> float:
    """Robust estimate of sigma / depth from second differences along rows inside instances."""
    import numpy as np

    z, i = depth[::row_step], ids[::row_step]
    a, b, c = z[:, :-2], z[:, 1:-1], z[:, 2:]
    same = (i[:, 1:-1] > 0) & (i[:, :-2] == i[:, 1:-1]) & (i[:, 2:] == i[:, 1:-1]) & (a > 0) & (b > 0) & (c > 0)
    if np.count_nonzero(same) < 50:
        return 0.0
    d2 = (a[same] - 2 * b[same] + c[same]) / b[same]
    return float(1.4826 * np.median(np.abs(d2)) / np.sqrt(6.0))


def _box_sum(a: np.ndarray, r: int) -> np.ndarray:
    """Sum over the (2r+1)-square window (zero outside the array), by an integral image."""
    import numpy as np

    k = 2 * r + 1
    s = np.zeros((a.shape[0] + k, a.shape[1] + k))
    s[1:, 1:] = np.pad(a.astype(np.float64), r).cumsum(0).cumsum(1)
    return s[k:, k:] - s[:-k, k:] - s[k:, :-k] + s[:-k, :-k]


def smooth_instance_depth(depth: np.ndarray, ids: np.ndarray, sigma: float, radius: int = SMOOTH_RADIUS) -> np.ndarray:
    """Depth with each pixel whose window lies inside its instance, on one surface, set to the
    window's valid mean.

    "Inside its instance": the window's sums of ids and of squared ids are those of the pixel's id
    repeated (exact in float64 for 16-bit ids), i.e. no other id or background in it; "on one
    surface": the window's depth variance is below ``(2 sigma z)^2`` (``sigma`` the relative noise),
    so a step within an instance (a drawer's front wall over its floor) is not blurred."""
    import numpy as np

    out = depth.copy()
    rows, cols = np.nonzero(ids.any(1))[0], np.nonzero(ids.any(0))[0]
    if not len(rows):
        return out
    v0, v1 = max(0, rows[0] - radius), min(ids.shape[0], rows[-1] + radius + 1)
    u0, u1 = max(0, cols[0] - radius), min(ids.shape[1], cols[-1] + radius + 1)
    i = ids[v0:v1, u0:u1].astype(np.float64)
    z = depth[v0:v1, u0:u1]
    n = float((2 * radius + 1) ** 2)
    core = (i > 0) & (z > 0) & (_box_sum(i, radius) == n * i) & (_box_sum(i * i, radius) == n * i * i)
    valid = z > 0
    zv = np.where(valid, z, 0.0)
    count = np.maximum(_box_sum(valid, radius), 1.0)
    mean = _box_sum(zv, radius) / count
    var = _box_sum(zv * zv, radius) / count - mean * mean
    core &= var < (2 * sigma * z) ** 2
    crop = out[v0:v1, u0:u1]
    crop[core] = mean[core]
    return out


def denoised_depth(depth: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """``depth`` itself when its noise is small, else smoothed inside instances (module docstring)."""
    sigma = relative_depth_noise(depth, ids)
    if sigma <= SMOOTH_ABOVE:
        return depth
    return smooth_instance_depth(depth, ids, sigma)


__all__ = ["SMOOTH_ABOVE", "SMOOTH_RADIUS", "denoised_depth", "relative_depth_noise", "smooth_instance_depth"]
