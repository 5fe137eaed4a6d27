"""Naming perceived objects and keeping their identities across frames.

Names follow GSR-bench (``<colour>_cube<k>``, ``<colour>_box``, asset ids), chosen by robosr, never by
the segmenter.  Identities are kept by optimal assignment (scipy ``linear_sum_assignment``) on 3D
centroids between the known tracks and the new detections of the same *family* (colour + kind or
asset id), gated at ``gate`` scene units; a detection left over is then matched to a left-over track
of its family wherever it is (the object was moved — appearance re-identification), and only then
does it start a new track.  Tracks not seen in a frame are kept (hidden in a container, occluded).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from robosr.perception.objects import ObjectGeometry

_BIG = 1e9


def family(o: ObjectGeometry) -> str:
    if o.asset is not None:
        return o.asset
    if o.category in ("cube", "mug", "box", "lid_box") and o.colour:
        return f"{o.colour}_{o.category}"
    return f"{o.colour}_{o.category}" if o.colour else o.category


def assignment(a: Sequence[tuple[float, float, float]], b: Sequence[tuple[float, float, float]],
               fam_a: Sequence[str], fam_b: Sequence[str], gate: float, family_penalty: float | None = None
               ) -> list[tuple[int, int]]:
    """Optimal pairs ``(i, j)`` between centroids ``a`` and ``b``: same family (or, with ``family_penalty``,
    any family at that extra cost), distance below ``gate``."""
    if not a or not b:
        return []
    import numpy as np
    from scipy.optimize import linear_sum_assignment

    pa, pb = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    cost = np.linalg.norm(pa[:, None, :] - pb[None, :, :], axis=-1)
    diff = np.asarray(fam_a)[:, None] != np.asarray(fam_b)[None, :]
    if family_penalty is None:
        cost = np.where(diff, _BIG, cost)
    else:
        cost = cost + diff * family_penalty
    cost = np.where(cost < gate, cost, _BIG)
    rows, cols = linear_sum_assignment(cost)
    return [(int(i), int(j)) for i, j in zip(rows, cols) if cost[i, j] < _BIG]


@dataclass
class Tracker:
    gate: float = 6.0
    tracks: dict[str, tuple[str, tuple[float, float, float]]] = field(default_factory=dict)  # name -> (family, centre)

    def _new_name(self, fam: str, o: ObjectGeometry) -> str:
        if o.category in ("cube", "mug") and o.asset is None:
            k = 1
            while f"{fam}{k}" in self.tracks:
                k += 1
            return f"{fam}{k}"
        if fam not in self.tracks:
            return fam
        k = 2
        while f"{fam}{k}" in self.tracks:
            k += 1
        return f"{fam}{k}"

    def assign(self, objs: Sequence[ObjectGeometry]) -> list[ObjectGeometry]:
        """``objs`` named: kept identities where they match a track, new names otherwise."""
        names = list(self.tracks)
        fams = [self.tracks[n][0] for n in names]
        det_fam = [family(o) for o in objs]
        pairs = assignment([self.tracks[n][1] for n in names], [o.centre for o in objs], fams, det_fam, self.gate)
        named: dict[int, str] = {j: names[i] for i, j in pairs}
        used = set(named.values())
        left_tracks = [n for n in names if n not in used]
        for j in sorted((j for j in range(len(objs)) if j not in named), key=lambda j: objs[j].centre):
            cands = [n for n in left_tracks if self.tracks[n][0] == det_fam[j]]
            if cands:
                best = min(cands, key=lambda n: math.dist(self.tracks[n][1], objs[j].centre))
                named[j] = best
                left_tracks.remove(best)
        order = sorted(range(len(objs)), key=lambda j: (det_fam[j], objs[j].centre[0], objs[j].centre[2]))
        for j in order:
            if j not in named:
                named[j] = self._new_name(det_fam[j], objs[j])
                self.tracks[named[j]] = (det_fam[j], objs[j].centre)
        out = []
        for j, o in enumerate(objs):
            self.tracks[named[j]] = (det_fam[j], o.centre)
            out.append(o.with_name(named[j]))
        return out


__all__ = ["Tracker", "assignment", "family"]
