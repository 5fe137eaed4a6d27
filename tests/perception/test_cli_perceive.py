"""``robosr gsr render``, ``robosr perceive frame`` and ``robosr perceive eval``, in-process."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from robosr.cli.main import main
from robosr.tasks.gsr.configs import sample_configs_path

SUMMARY_KEYS = {"frames", "from", "noise", "exact_graph_rate", "edge_precision", "edge_recall", "edge_f1",
                "state_accuracy", "per_relation", "ms_per_frame"}


def test_render_then_perceive_frame(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r"
    assert main(["gsr", "render", str(sample_configs_path()), "--number", "1", "--out", str(out),
                 "--width", "320", "--height", "240"]) == 0
    assert {p.name for p in out.iterdir()} == {"rgb.png", "depth.npy", "masks.png", "masks.json", "camera.json",
                                              "graph.json"}
    graph = tmp_path / "perceived.json"
    assert main(["perceive", "frame", "--depth", str(out / "depth.npy"), "--masks", str(out / "masks.png"),
                 "--camera", str(out / "camera.json"), "--rgb", str(out / "rgb.png"), "--out", str(graph)]) == 0
    got, want = json.loads(graph.read_text()), json.loads((out / "graph.json").read_text())
    assert len(got["edges"]) == len(want["edges"]) == 10  # names are perception's own: counts and relations
    assert sorted(e.split(")")[0].split("(")[1] + e.split(")")[1] for e in got["edges"]) == \
        sorted(e.split(")")[0].split("(")[1] + e.split(")")[1] for e in want["edges"])
    objects = json.loads((tmp_path / "objects.json").read_text())["objects"]
    assert {"yaw", "keypoints", "centre"} <= set(objects[0])


def test_perceive_frame_reports_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r"
    main(["gsr", "render", str(sample_configs_path()), "--number", "1", "--out", str(out), "--width", "160",
          "--height", "120"])
    cam = json.loads((out / "camera.json").read_text())
    cam["width"] = 200
    (out / "camera.json").write_text(json.dumps(cam))
    code = main(["perceive", "frame", "--depth", str(out / "depth.npy"), "--masks", str(out / "masks.png"),
                 "--camera", str(out / "camera.json"), "--out", str(tmp_path / "g.json")])
    assert code == 2 and "camera is 200x120 but the images are 160x120" in capsys.readouterr().err


def test_perceive_eval_from_poses_writes_the_summary(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["perceive", "eval", "--configs", str(sample_configs_path()), "--from", "poses",
                 "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "summary.json").read_text())
    assert set(doc) == SUMMARY_KEYS
    assert doc["frames"] == 9 and doc["exact_graph_rate"] == 1.0 and doc["from"] == "poses"
    assert len((tmp_path / "frames.jsonl").read_text().splitlines()) == 9
    assert main(["perceive", "eval", "--out", str(tmp_path)]) == 2  # no source given
    assert main(["perceive", "eval", "--generate", "1", "--from", "poses", "--noise", "heavy",
                 "--out", str(tmp_path)]) == 2  # noise needs rendered frames
    assert "needs rendered frames" in capsys.readouterr().err
