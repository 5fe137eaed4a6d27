"""``partially_occluded``: one definition for perception and ground truth (robosr.perception.occlusion)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosr.perception.fit import fit_object, instance_points, quantiles, support_height
from robosr.perception.occlusion import fitted_occluders, fitted_silhouette, min_pixels_for, occluders_from_silhouettes
from robosr.perception.rules import Tolerances
from robosr.sim.clutter import amodal_occlusion, clutter_camera, clutter_scene
from robosr.sim.scene import build_scene, render_scene

CAM = clutter_camera(320, 240)


def test_threshold_is_a_share_of_the_amodal_silhouette() -> None:
    ids = np.zeros(200, dtype=np.int64)
    ids[:100] = 1  # B's silhouette is pixels 0..99, B visible on most of it
    ids[:5] = 2  # A covers 5 % of it
    ids[5:8] = 3  # C covers 3 %
    sils = {1: np.arange(100)}
    assert occluders_from_silhouettes(sils, ids, min_fraction=0.04, min_pixels=3) == {1: {2}}
    assert occluders_from_silhouettes(sils, ids, min_fraction=0.03, min_pixels=3) == {1: {2, 3}}
    assert occluders_from_silhouettes(sils, ids, min_fraction=0.04, min_pixels=6) == {}
    # only what is in front counts; a part counts as its parent
    front = {1: np.arange(100) >= 2}
    assert occluders_from_silhouettes(sils, ids, in_front=front, min_fraction=0.04, min_pixels=3) == {}
    assert occluders_from_silhouettes(sils, ids, min_fraction=0.07, min_pixels=3, parent={3: 2}) == {1: {2}}
    assert min_pixels_for(20, 640, 480) == 20 and min_pixels_for(20, 320, 240) == 5


@pytest.mark.parametrize("seed", [1, 4])
def test_fitted_silhouettes_of_true_poses_give_the_ground_truth(seed: int) -> None:
    """Perception's side of the definition, fed the true bodies, reproduces the renderer's amodal
    ground truth: the two sides differ only in where the silhouette comes from."""
    objs = clutter_scene(seed)
    scene = build_scene(objs)
    frame, render = render_scene(scene, CAM, amodal=True)
    truth = {o.name: set(o.occluded_by) for o in amodal_occlusion(objs, scene.owners, render)}
    assert any(truth.values())
    inst = {name: i for i, name in scene.owners.items()}
    for o in objs:  # the silhouettes agree pixel for pixel (up to pixels grazed at the outline)
        sil, _ = fitted_silhouette(o, CAM)
        ref = render.amodal.get(inst[o.name], np.zeros(0, dtype=np.int64))
        inter = len(np.intersect1d(sil, ref))
        assert inter >= 0.97 * max(len(sil), len(ref)), o.name
    tol = Tolerances()
    by_id = {inst[o.name]: o for o in objs if inst[o.name] in frame.labels}
    found = fitted_occluders(by_id, frame.masks, frame.depth, CAM, min_fraction=tol.occlusion_min_fraction,
                             min_pixels=tol.occlusion_min_pixels)
    got = {o.name: {scene.owners[j] for j in found.get(inst[o.name], ())} for o in objs}
    assert got == truth


def test_leaning_book_fit_recovers_yaw_tilt_and_centre() -> None:
    objs = clutter_scene(2)
    scene = build_scene(objs)
    frame, _ = render_scene(scene, CAM)
    pts = instance_points(frame, CAM)
    support = support_height(frame, CAM)
    books = [(i, o) for i, name in scene.owners.items() for o in objs if o.name == name and o.category == "book"]
    assert books
    for i, o in books:
        f = fit_object(pts[i], frame.labels[i], CAM.position, support_y=support)
        assert abs(math.degrees(f.tilt - o.tilt)) < 2.5, o.name
        assert abs(math.degrees(math.remainder(f.yaw - o.yaw, 2 * math.pi))) < 4.0, o.name
        assert math.dist(f.centre, o.centre) < 0.6, o.name


def test_cylinder_fit_finds_the_top_of_the_can() -> None:
    objs = clutter_scene(3)
    scene = build_scene(objs)
    frame, _ = render_scene(scene, CAM)
    pts = instance_points(frame, CAM)
    cans = [(i, o) for i, name in scene.owners.items() for o in objs if o.name == name and o.category == "can"
            and i in pts and len(pts[i]) > 100]
    assert cans
    for i, o in cans:
        f = fit_object(pts[i], frame.labels[i], CAM.position)
        assert abs(f.centre[1] - o.centre[1]) < 0.1, o.name
        assert math.hypot(f.centre[0] - o.centre[0], f.centre[2] - o.centre[2]) < 0.45, o.name


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1e3, 1e3), min_size=1, max_size=60), st.lists(st.floats(0, 100), min_size=1, max_size=4))
def test_quantiles_match_numpy_percentile(values: list[float], qs: list[float]) -> None:
    a = np.asarray(values)
    assert np.allclose(quantiles(a, qs), np.percentile(a, qs))
