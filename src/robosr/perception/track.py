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
    """``closed``: the set of objects is known (``seed``); detections matching no track are dropped.
    ``swap_gate``: a detection this close to a left-over track of another family keeps that track
    (a label or colour error of the segmenter on an object that did not move)."""

    gate: float = 6.0
    swap_gate: float = 2.5
    closed: bool = False
    tracks: dict[str, tuple[str, tuple[float, float, float]]] = field(default_factory=dict)  # name -> (family, centre)
    last_names: list[str | None] = field(default_factory=list, init=False)  # per detection of the last frame
    moved: set[str] = field(default_factory=set)  # tracks known to have just moved (the robot moved them)

    def seed(self, objs: Sequence[ObjectGeometry]) -> None:
        """Start from known objects (names and places), e.g. a map of the scene."""
        for o in objs:
            self.tracks[o.name] = (family(o), o.centre)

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
        left_dets = [j for j in range(len(objs)) if j not in named]
        swaps = assignment([self.tracks[n][1] for n in left_tracks], [objs[j].centre for j in left_dets],
                           [""] * len(left_tracks), [""] * len(left_dets), self.swap_gate)
        for i, k in swaps:
            named[left_dets[k]] = left_tracks[i]
        left_tracks = [n for n in left_tracks if n not in set(named.values())]
        for j in sorted((j for j in range(len(objs)) if j not in named), key=lambda j: objs[j].centre):
            cands = [n for n in left_tracks if self.tracks[n][0] == det_fam[j]]
            cands = [n for n in cands if n in self.moved] or cands  # a track known to have moved first
            if cands:
                best = min(cands, key=lambda n: math.dist(self.tracks[n][1], objs[j].centre))
                named[j] = best
                left_tracks.remove(best)
        order = sorted(range(len(objs)), key=lambda j: (det_fam[j], objs[j].centre[0], objs[j].centre[2]))
        for j in order:
            if j not in named and not self.closed:
                named[j] = self._new_name(det_fam[j], objs[j])
                self.tracks[named[j]] = (det_fam[j], objs[j].centre)
        self.last_names = [named.get(j) for j in range(len(objs))]
        out = []
        for j, o in enumerate(objs):
            if j not in named:
                continue  # closed world: not an object of the scene
            fam = self.tracks[named[j]][0] if named[j] in self.tracks else det_fam[j]
            self.tracks[named[j]] = (fam, o.centre)
            out.append(self._as_track(o.with_name(named[j]), fam, det_fam[j]))
        return out

    @staticmethod
    def _as_track(o: ObjectGeometry, fam: str, seen: str) -> ObjectGeometry:
        """A detection kept on a track of another family takes the track's colour (its label was wrong)."""
        if fam == seen or o.asset is not None:
            return o
        colour, _, kind = fam.partition("_")
        if kind == o.category:
            from dataclasses import replace

            return replace(o, colour=colour)
        return o


__all__ = ["Tracker", "assignment", "family"]
