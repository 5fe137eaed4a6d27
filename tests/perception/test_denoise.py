"""Depth-noise estimate and instance-wise smoothing (robosr.perception.denoise)."""

from __future__ import annotations

import numpy as np
import pytest

from robosr.perception.camera import default_camera
from robosr.perception.denoise import denoised_depth, relative_depth_noise, smooth_instance_depth
from robosr.perception.frame import Frame
from robosr.schema.wire import from_wire
from robosr.sim.layout import layout
from robosr.sim.noise import LEVELS, apply_noise
from robosr.sim.scene import build_scene, render_scene

CAM = default_camera(320, 240)
GRAPH = from_wire(["table", "red_box", "blue_cube", "yellow_mug", "short_cabinet", "short_cabinet/drawer_low(open)",
                   "short_cabinet/drawer_middle(closed)", "short_cabinet/drawer_high(closed)"],
                  ["red_box(on)table", "blue_cube(on)table", "yellow_mug(on)table", "short_cabinet(on)table"])


@pytest.fixture(scope="module")
def frame() -> Frame:
    return render_scene(build_scene(layout(GRAPH).objects()), CAM)[0]


def test_clean_frames_are_untouched(frame: Frame) -> None:
    assert relative_depth_noise(frame.depth, frame.masks) < 1e-4
    assert denoised_depth(frame.depth, frame.masks) is frame.depth


@pytest.mark.parametrize("level", ["moderate", "heavy"])
def test_noise_is_estimated_and_reduced(frame: Frame, level: str) -> None:
    noisy = apply_noise(frame, level, 3)
    sigma = relative_depth_noise(noisy.depth, noisy.masks)
    assert sigma == pytest.approx(LEVELS[level].depth_sigma, rel=0.25)
    smooth = denoised_depth(noisy.depth, noisy.masks)
    inside = (noisy.masks > 0) & (noisy.depth > 0) & (frame.depth > 0) & (noisy.masks == frame.masks)
    before = np.median(np.abs(noisy.depth - frame.depth)[inside])
    after = np.median(np.abs(smooth - frame.depth)[inside])
    assert after < 0.6 * before
    assert np.array_equal(smooth[noisy.masks == 0], noisy.depth[noisy.masks == 0])  # background untouched


def test_a_step_inside_an_instance_is_not_blurred() -> None:
    ids = np.ones((20, 20), dtype=np.int64)
    rng = np.random.default_rng(0)
    depth = np.where(np.arange(20)[None, :] < 10, 50.0, 60.0) + rng.normal(0, 0.25, (20, 20))
    out = smooth_instance_depth(depth, ids, sigma=0.005)
    assert np.abs(out[:, 8] - 50.0).max() < 1.5 and np.abs(out[:, 11] - 60.0).max() < 1.5
    assert np.abs(out[5:15, 3:6] - 50.0).std() < 0.6 * np.abs(depth[5:15, 3:6] - 50.0).std()
