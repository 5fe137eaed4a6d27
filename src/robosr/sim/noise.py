"""Sensor and segmentation noise, at fixed documented levels.

=========  ===========  ===========  ============  =========  ======  ===============
level      depth sigma  missing px   mask edge     dropped    merged  label/colour swap
=========  ===========  ===========  ============  =========  ======  ===============
clean      0            0            0             0          0       0
moderate   0.5 % of z   2 %          +-1 px        3 %        1 %     1 %
heavy      1.5 % of z   6 %          +-3 px        9 %        3 %     3 %
=========  ===========  ===========  ============  =========  ======  ===============

Depth noise is Gaussian and proportional to depth; missing pixels get depth 0; every instance's
mask is eroded or dilated (a fair coin) by the edge width; each instance is independently dropped,
merged into a touching neighbour (its pixels take the neighbour's id), or has its category swapped
with another instance's or its colour replaced (a fair coin), with the listed probabilities.  The
draw is a function of the seed only.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from robosr.errors import ConfigError
from robosr.perception.frame import Frame, Label
from robosr.schema.vocab import COLOURS


@dataclass(frozen=True, slots=True)
class NoiseLevel:
    name: str
    depth_sigma: float  # fraction of depth
    missing: float  # fraction of pixels
    edge_px: int
    drop: float
    merge: float
    swap: float


LEVELS = {
    "clean": NoiseLevel("clean", 0.0, 0.0, 0, 0.0, 0.0, 0.0),
    "moderate": NoiseLevel("moderate", 0.005, 0.02, 1, 0.03, 0.01, 0.01),
    "heavy": NoiseLevel("heavy", 0.015, 0.06, 3, 0.09, 0.03, 0.03),
}


def noise_level(name: str) -> NoiseLevel:
    try:
        return LEVELS[name]
    except KeyError:
        raise ConfigError(f"unknown noise level {name!r}; known: {', '.join(LEVELS)}") from None


def _shift_max(a: np.ndarray) -> np.ndarray:
    """For every pixel, the id of some 4-neighbour (the largest), used to grow masks into background."""
    out = np.zeros_like(a)
    out[1:, :] = np.maximum(out[1:, :], a[:-1, :])
    out[:-1, :] = np.maximum(out[:-1, :], a[1:, :])
    out[:, 1:] = np.maximum(out[:, 1:], a[:, :-1])
    out[:, :-1] = np.maximum(out[:, :-1], a[:, 1:])
    return out


def _edges(ids: np.ndarray, grow: np.ndarray, px: int) -> np.ndarray:
    """Dilate instances with ``grow[id]`` into the background, erode the others, ``px`` times."""
    from robosr.perception.fit import erode_ids

    out = ids.copy()
    for _ in range(px):
        eroded = erode_ids(out)
        shrink = (out > 0) & ~grow[out] & (eroded == 0)
        nb = _shift_max(np.where(grow[out], out, 0))
        expand = (out == 0) & (nb > 0)
        out = np.where(shrink, 0, out)
        out = np.where(expand, nb, out)
    return out


def apply_noise(frame: Frame, level: NoiseLevel | str, seed: int) -> Frame:
    lv = noise_level(level) if isinstance(level, str) else level
    if lv.name == "clean":
        return frame
    rng = np.random.default_rng(seed)
    depth = frame.depth * (1.0 + rng.normal(0.0, lv.depth_sigma, frame.depth.shape))
    depth[rng.random(depth.shape) < lv.missing] = 0.0
    ids = frame.masks.copy()
    labels = dict(frame.labels)
    present = sorted(labels)
    top = int(ids.max()) + 1 if ids.size else 1
    grow = np.zeros(max(top, max(present, default=0) + 1), dtype=bool)
    for i in present:
        grow[i] = rng.random() < 0.5
    ids = _edges(ids, grow, lv.edge_px)
    for i in present:
        r = rng.random()
        if r < lv.drop:
            ids[ids == i] = 0
            labels.pop(i, None)
        elif r < lv.drop + lv.merge:
            mask = ids == i
            ring = (_shift_max(mask.astype(np.int64)) > 0) & ~mask
            nb = [j for j in np.unique(ids[ring]).tolist() if j and j != i and j in labels]
            if nb:
                ids[mask] = int(rng.choice(nb))
                labels.pop(i, None)
        elif r < lv.drop + lv.merge + lv.swap:
            lb = labels[i]
            others = [labels[j].category for j in labels if labels[j].category != lb.category]
            if rng.random() < 0.5 and others:
                labels[i] = replace(lb, category=str(rng.choice(others)))
            else:
                colours = [c for c in COLOURS if c != lb.colour]
                labels[i] = Label(lb.category, str(rng.choice(colours)), lb.score)
    alive = set(np.unique(ids).tolist()) - {0}
    labels = {i: lb for i, lb in labels.items() if i in alive}
    ids = np.where(np.isin(ids, list(labels)), ids, 0)
    return Frame(depth, ids, labels, frame.rgb)


__all__ = ["LEVELS", "NoiseLevel", "apply_noise", "noise_level"]
