"""One frame in, one scene graph out: segment -> back-project and clean -> fit -> name/track -> rules."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from robosr.perception.fit import fit_instances, instance_points, support_height
from robosr.perception.objects import ObjectGeometry
from robosr.perception.rules import RULE_SETS, RuleSet
from robosr.perception.segment import SEGMENTERS, Segmenter
from robosr.perception.track import Tracker
from robosr.schema.graph import SceneGraph

if TYPE_CHECKING:
    import numpy as np

    from robosr.perception.camera import Camera
    from robosr.perception.frame import Frame

OCCLUSION_DEPTH_MARGIN = 0.5
"""A pixel of another instance hides a body point when it is this much closer (scene units)."""


def _samples(o: ObjectGeometry, n: int = 7) -> np.ndarray:
    """Points filling the object's fitted body (amodal: hidden parts included)."""
    import numpy as np

    g = (np.arange(n) + 0.5) / n * 2 - 1
    local = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3) * np.asarray(o.half)
    if o.category in ("mug", "can", "bowl", "plate") and not o.tilt:
        local = local[local[:, 0] ** 2 + local[:, 2] ** 2 <= o.half[0] ** 2]
    c, s = math.cos(o.yaw), math.sin(o.yaw)
    ct, st = math.cos(o.tilt), math.sin(o.tilt)
    r = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]) @ np.array([[1, 0, 0], [0, ct, -st], [0, st, ct]])
    return local @ r.T + np.asarray(o.centre)


def occluders(objs: Mapping[int, ObjectGeometry], masks: np.ndarray, depth: np.ndarray, camera: Camera,
              min_fraction: float) -> dict[int, set[int]]:
    """Instance -> instances in front of at least ``min_fraction`` of its fitted (amodal) body's projection."""
    import numpy as np

    out: dict[int, set[int]] = {}
    h, w = masks.shape
    for i, o in objs.items():
        u, v, z = camera.project(_samples(o))
        ok = (z > 0) & (u >= 0) & (u < w) & (v >= 0) & (v < h)
        if not ok.any():
            continue
        uu, vv = u[ok].astype(np.int64), v[ok].astype(np.int64)
        ids, d = masks[vv, uu], depth[vv, uu]
        front = (ids != i) & (ids > 0) & (d > 0) & (d < z[ok] - OCCLUSION_DEPTH_MARGIN)
        if not front.any():
            continue
        js, counts = np.unique(ids[front], return_counts=True)
        for j, c in zip(js, counts):
            if c >= min_fraction * ok.sum() and int(j) in objs:
                out.setdefault(i, set()).add(int(j))
    return out


@dataclass(frozen=True, slots=True)
class Perception:
    objects: tuple[ObjectGeometry, ...]
    graph: SceneGraph
    instance_names: Mapping[int, str]  # mask id -> object name
    ms: float


@dataclass
class Perceiver:
    """Stateful across frames (the tracker keeps identities); ``stride`` subsamples pixels."""

    rules: RuleSet = field(default_factory=lambda: RULE_SETS.get("gsr")().build())
    segmenter: Segmenter = field(default_factory=lambda: SEGMENTERS.get("masks")().build())
    tracker: Tracker = field(default_factory=Tracker)
    stride: int = 1

    def perceive(self, frame: Frame, camera: Camera) -> Perception:
        t0 = time.perf_counter()
        frame.validate(camera)
        masks, labels = self.segmenter.segment(frame)
        from robosr.perception.frame import Frame as _Frame

        seg = _Frame(frame.depth, masks, labels, frame.rgb)
        points = instance_points(seg, camera, self.stride)
        fitted = fit_instances(points, labels, camera, support_height(seg, camera))
        ids = list(fitted)
        named = self.tracker.assign([fitted[i] for i in ids])
        by_name = {o.name: o for o in named}
        kept = [i for i, o in zip(ids, self.tracker.last_names) if o is not None]
        by_id = {i: by_name[n] for i, n in zip(ids, self.tracker.last_names) if n is not None}
        ids = kept
        if self.rules.spatial:
            occ = occluders(by_id, masks, frame.depth, camera, self.rules.tolerances.occlusion_min_fraction)
            by_id = {i: replace(o, occluded_by=tuple(sorted(by_id[j].name for j in occ.get(i, ()) if j in by_id)))
                     for i, o in by_id.items()}
        objs = tuple(by_id[i] for i in ids)
        graph = self.rules.graph(objs)
        return Perception(objs, graph, {i: o.name for i, o in by_id.items()}, (time.perf_counter() - t0) * 1e3)


__all__ = ["OCCLUSION_DEPTH_MARGIN", "Perceiver", "Perception", "occluders"]
