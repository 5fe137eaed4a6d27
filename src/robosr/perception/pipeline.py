"""One frame in, one scene graph out: segment -> back-project and clean -> fit -> name/track -> rules."""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from robosr.perception.fit import fit_instances, instance_points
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
"""A neighbouring pixel of another instance is in front when it is this much closer (scene units)."""


def occluders(masks: np.ndarray, depth: np.ndarray, min_pixels: int) -> dict[int, set[int]]:
    """Instance -> instances seen in front of it along their shared mask boundary."""
    import numpy as np

    out: dict[int, set[int]] = {}
    pairs = []
    for a_sl, b_sl in (((slice(None), slice(1, None)), (slice(None), slice(None, -1))),
                       ((slice(1, None), slice(None)), (slice(None, -1), slice(None)))):
        ia, ib = masks[a_sl], masks[b_sl]
        za, zb = depth[a_sl], depth[b_sl]
        edge = (ia != ib) & (ia > 0) & (ib > 0) & (za > 0) & (zb > 0)
        front_b = edge & (zb < za - OCCLUSION_DEPTH_MARGIN)
        front_a = edge & (za < zb - OCCLUSION_DEPTH_MARGIN)
        pairs.append(np.stack([ia[front_b], ib[front_b]], 1))
        pairs.append(np.stack([ib[front_a], ia[front_a]], 1))
    allp = np.concatenate(pairs) if pairs else np.zeros((0, 2), dtype=np.int64)
    if not len(allp):
        return out
    uniq, counts = np.unique(allp, axis=0, return_counts=True)
    for (a, b), c in zip(uniq, counts):
        if c >= min_pixels:
            out.setdefault(int(a), set()).add(int(b))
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
        fitted = fit_instances(points, labels, camera)
        ids = list(fitted)
        named = self.tracker.assign([fitted[i] for i in ids])
        by_id = dict(zip(ids, named))
        if self.rules.spatial:
            occ = occluders(masks, frame.depth, self.rules.tolerances.occlusion_min_pixels)
            by_id = {i: replace(o, occluded_by=tuple(sorted(by_id[j].name for j in occ.get(i, ()) if j in by_id)))
                     for i, o in by_id.items()}
        objs = tuple(by_id[i] for i in ids)
        graph = self.rules.graph(objs)
        return Perception(objs, graph, {i: o.name for i, o in by_id.items()}, (time.perf_counter() - t0) * 1e3)


__all__ = ["OCCLUSION_DEPTH_MARGIN", "Perceiver", "Perception", "occluders"]
