"""Camera schema and frame validation: clear errors for bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from robosr.errors import CameraError, FrameError, RobosrError
from robosr.perception.camera import Camera, default_camera
from robosr.perception.frame import Frame, Label, load_depth, load_masks, save_depth_png, save_masks


def test_camera_json_round_trip_and_unknown_keys(tmp_path: Path) -> None:
    cam = default_camera(64, 48)
    cam.save(tmp_path / "camera.json")
    assert Camera.load(tmp_path / "camera.json") == cam
    doc = cam.to_json()
    doc["fov"] = 60
    with pytest.raises(CameraError, match="unknown key"):
        Camera.from_json(doc)


def test_missing_intrinsics_and_bad_pose_are_named() -> None:
    doc = default_camera(64, 48).to_json()
    del doc["K"]
    with pytest.raises(CameraError, match="missing 'K' \\(camera intrinsics\\)"):
        Camera.from_json(doc)
    doc = default_camera(64, 48).to_json()
    doc["T_world_camera"][0][0] = 2.0
    with pytest.raises(CameraError, match="orthonormal"):
        Camera.from_json(doc)
    assert issubclass(CameraError, RobosrError)


def test_pixel_centres_and_back_projection_invert_projection() -> None:
    cam = default_camera(64, 48)
    us, vs = np.array([0.0, 10.0, 63.0]), np.array([0.0, 20.0, 47.0])
    z = np.array([50.0, 80.0, 120.0])
    pts = cam.back_project(us, vs, z)
    u, v, zz = cam.project(pts)
    assert np.allclose(u, us + 0.5) and np.allclose(v, vs + 0.5) and np.allclose(zz, z)
    centre = cam.back_project(np.array([cam.cx - 0.5]), np.array([cam.cy - 0.5]), np.array([10.0]))[0]
    forward = cam.rotation()[:, 2]
    assert np.allclose(centre - np.array(cam.position), 10.0 * forward)  # the principal ray is +z


def _frame(h: int = 4, w: int = 5) -> Frame:
    masks = np.zeros((h, w), dtype=np.int64)
    masks[1:3, 1:3] = 7
    return Frame(np.full((h, w), 50.0), masks, {7: Label("cube", "red", 0.9)})


def test_frame_errors() -> None:
    f = _frame()
    f.validate()
    with pytest.raises(FrameError, match="mask image is 4x4 but depth is 5x4"):
        Frame(f.depth, f.masks[:, :4], f.labels).validate()
    bad = f.depth.copy()
    bad[0, 0] = np.nan
    with pytest.raises(FrameError, match="1 NaN"):
        Frame(bad, f.masks, f.labels).validate()
    with pytest.raises(FrameError, match="empty mask"):
        Frame(f.depth, f.masks, {**f.labels, 9: Label("mug")}).validate()
    with pytest.raises(FrameError, match="no label"):
        Frame(f.depth, f.masks, {}).validate()
    with pytest.raises(FrameError, match="camera is 64x48"):
        f.validate(default_camera(64, 48))


def test_png_depth_and_masks_round_trip(tmp_path: Path) -> None:
    cam = default_camera(5, 4)
    f = _frame()
    save_depth_png(tmp_path / "d.png", f.depth, cam)
    assert np.allclose(load_depth(tmp_path / "d.png", cam), f.depth, atol=cam.depth_png_scale)
    save_masks(tmp_path / "m.png", f.masks, f.labels)
    ids, labels = load_masks(tmp_path / "m.png")
    assert (ids == f.masks).all() and labels == dict(f.labels)
    (tmp_path / "m.json").write_text(json.dumps({"format": "robosr.masks", "version": 1, "instances": [
        {"id": 7, "category": "cube", "name": "red_cube1"}]}))
    with pytest.raises(FrameError, match="only id, category, colour, score"):
        load_masks(tmp_path / "m.png")


def test_perception_and_sim_import_no_heavy_libraries() -> None:
    import subprocess
    import sys

    code = ("import sys, robosr.perception.pipeline, robosr.perception.segment, robosr.sim.env, robosr.sim.evaluate; "
            "print(sorted(m for m in ('torch', 'transformers') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"
