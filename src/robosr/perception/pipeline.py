"""One frame in, one scene graph out: segment -> back-project and clean -> fit -> name/track -> rules."""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from robosr.perception.fit import fit_instances, instance_points, support_height
from robosr.perception.objects import ObjectGeometry
from robosr.perception.occlusion import fitted_occluders
from robosr.perception.rules import RULE_SETS, RuleSet
from robosr.perception.segment import SEGMENTERS, Segmenter
from robosr.perception.track import Tracker
from robosr.schema.graph import SceneGraph

if TYPE_CHECKING:
    import numpy as np

    from robosr.perception.camera import Camera
    from robosr.perception.frame import Frame, Label

def _drawer_parents(points: Mapping[int, np.ndarray], labels: Mapping[int, Label],
                    fitted: Mapping[int, ObjectGeometry]) -> dict[int, int]:
    """Drawer instance -> the cabinet instance it was folded into (a part occludes as its parent)."""
    import numpy as np

    from robosr.perception.fit import resolve_category

    cabinets = [i for i, o in fitted.items() if o.drawers]
    if not cabinets:
        return {}
    out = {}
    for i, pts in points.items():
        if len(pts) and resolve_category(labels[i].category)[0] == "drawer":
            m = pts.mean(0)
            out[i] = min(cabinets, key=lambda j: float(np.linalg.norm(np.asarray(fitted[j].centre) - m)))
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
            tol = self.rules.tolerances
            occ = fitted_occluders(by_id, masks, frame.depth, camera, min_fraction=tol.occlusion_min_fraction,
                                   min_pixels=tol.occlusion_min_pixels, parent=_drawer_parents(points, labels, fitted))
            by_id = {i: replace(o, occluded_by=tuple(sorted(by_id[j].name for j in occ.get(i, ()) if j in by_id)))
                     for i, o in by_id.items()}
        objs = tuple(by_id[i] for i in ids)
        graph = self.rules.graph(objs)
        return Perception(objs, graph, {i: o.name for i, o in by_id.items()}, (time.perf_counter() - t0) * 1e3)


__all__ = ["Perceiver", "Perception"]
