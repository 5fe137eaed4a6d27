"""Render small scenes, perceive them, check the graphs (and yaw, keypoints, identities, metrics)."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
import yaml

from robosr.perception.bodies import BODIES
from robosr.perception.camera import Camera, default_camera
from robosr.perception.gsr import config_objects
from robosr.perception.metrics import score_frame
from robosr.perception.objects import ObjectGeometry
from robosr.perception.pipeline import Perceiver
from robosr.perception.rules import RULE_SETS
from robosr.schema.wire import to_wire
from robosr.sim.clutter import amodal_occlusion, clutter_camera, clutter_scene
from robosr.sim.noise import apply_noise
from robosr.sim.scene import build_scene, render_scene
from robosr.tasks.gsr.configs import sample_configs_path

CONFIGS = {c["number"]: c for c in yaml.safe_load(sample_configs_path().read_text(encoding="utf-8"))["configs"]}
CAM = default_camera(480, 360)
CLOSE = Camera.look_at((0.0, 40.0, 40.0), (0.0, 2.0, 0.0), width=240, height=180, fov_x_deg=60.0)


def _mug(name: str, x: float, z: float, yaw: float, colour: str = "red") -> ObjectGeometry:
    return ObjectGeometry(name, "mug", (x, 4.5, z), BODIES["mug"].half, yaw, colour,
                          keypoints=(("handle", (0.0, 0.0, 0.0)),))


@pytest.mark.parametrize("number", [59, 141])
def test_rendered_sample_configs_give_their_observable_graph(number: int) -> None:
    objs, _ = config_objects(CONFIGS[number])
    frame, render = render_scene(build_scene(objs), CAM)
    p = Perceiver().perceive(frame, CAM)
    truth = RULE_SETS.get("gsr")().build().graph(objs)
    assert set(to_wire(truth)[1]) == set(CONFIGS[number]["scene_graph"]["edges"])
    scene = build_scene(objs)
    counts = {scene.owners[i]: int((render.ids == i).sum()) for i in scene.owners}
    visible = [n for n, c in counts.items() if c >= 12]
    score = score_frame(p.graph, p.objects, truth, objs, visible)
    assert score.exact, score.to_json()
    if number == 141:  # objects inside the stacked boxes are partly hidden: full recall is lower
        assert score.full_tp < score.full_total


def test_mug_yaw_and_handle_keypoint() -> None:
    yaw = -0.9  # handle towards the camera (a hidden handle gives no keypoint)
    frame, _ = render_scene(build_scene([_mug("red_mug1", 0.0, 0.0, yaw)]), CLOSE)
    (mug,) = Perceiver().perceive(frame, CLOSE).objects
    assert abs(math.remainder(mug.yaw - yaw, 2 * math.pi)) < 0.2
    (name, handle), = mug.keypoints
    assert name == "handle" and math.dist(handle, (3 * math.cos(yaw), 4.5, -3 * math.sin(yaw))) < 0.6


def test_identities_survive_a_move_and_a_frame_out_of_view() -> None:
    a, b = _mug("red_mug1", -6.0, 0.0, 0.0), _mug("red_mug2", 6.0, 0.0, 0.0)
    perceiver = Perceiver()
    first = perceiver.perceive(render_scene(build_scene([a, b]), CLOSE)[0], CLOSE)
    name_of_left = min(first.objects, key=lambda o: o.centre[0]).name
    moved = replace(a, centre=(-6.0, 4.5, 8.0))  # the left mug slides towards the camera
    second = perceiver.perceive(render_scene(build_scene([moved, b]), CLOSE)[0], CLOSE)
    assert min(second.objects, key=lambda o: o.centre[0]).name == name_of_left
    third = perceiver.perceive(render_scene(build_scene([b]), CLOSE)[0], CLOSE)  # the left mug is gone
    assert [o.name for o in third.objects] != [name_of_left]


def test_noise_is_seeded_and_moderate_still_perceives_a_sample() -> None:
    objs, _ = config_objects(CONFIGS[1])
    frame, _ = render_scene(build_scene(objs), CAM)
    n1, n2 = apply_noise(frame, "moderate", 3), apply_noise(frame, "moderate", 3)
    assert (n1.depth == n2.depth).all() and (n1.masks == n2.masks).all()
    hit = frame.depth > 0
    assert (n1.depth[hit] != frame.depth[hit]).mean() > 0.95
    assert 0.015 < (n1.depth[hit] == 0).mean() < 0.025  # 2 % missing depth
    p = Perceiver().perceive(n1, CAM)
    truth = RULE_SETS.get("gsr")().build().graph(objs)
    score = score_frame(p.graph, p.objects, truth, objs, [o.name for o in objs])
    assert sum(score.tp.values()) >= 8  # of 10 edges, even with dropped or merged instances


def test_clutter_scene_relations() -> None:
    objs = clutter_scene(1)
    cam = clutter_camera(480, 360)
    scene = build_scene(objs)
    frame, render = render_scene(scene, cam, amodal=True)
    truth_objs = amodal_occlusion(objs, scene.owners, render)
    rules = RULE_SETS.get("full")().build()
    truth = rules.graph(truth_objs)
    rels = {e.relation for e in truth.edges}
    assert {"adjacent", "tilted_against", "partially_occluded"} <= rels
    p = Perceiver(rules=rules).perceive(frame, cam)
    score = score_frame(p.graph, p.objects, truth, truth_objs, [o.name for o in objs])
    assert score.tp.get("adjacent", 0) >= 2 and score.tp.get("tilted_against", 0) >= 1
    assert score.fp.get("adjacent", 0) == 0
