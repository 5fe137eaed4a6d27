"""``--run-config run.yaml``: file values become click defaults, flags win, unknown keys are named."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from robosr.cli.main import main


def test_bench_gsr_run_config_with_flag_override(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    cfg = tmp_path / "run.yaml"
    cfg.write_text(f"agent: random\nmode: feedback\nmax-steps: 3\nplots: false\nout: {out}\n"
                   "agent_option: {seed: 5, end_probability: 0.25}\n")
    assert main(["bench", "gsr", "--run-config", str(cfg), "--mode", "reference"]) == 0
    run = json.loads((out / "run.json").read_text())
    assert run["agent"] == "random" and run["mode"] == "reference"  # the flag overrides the file
    assert run["max_steps"] == 3 and run["options"] == {"seed": 5, "end_probability": 0.25}
    assert not list(out.glob("*.png"))  # plots: false came from the file
    assert "| random | reference |" in capsys.readouterr().out
    # a repeatable flag replaces the file's list (click's default_map semantics)
    out2 = tmp_path / "run2"
    assert main(["bench", "gsr", "--run-config", str(cfg), "--out", str(out2), "-O", "seed=9"]) == 0
    assert json.loads((out2 / "run.json").read_text())["options"] == {"seed": 9, "end_probability": 0.05}


def test_run_config_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("agent: planner\nagnet: interpreter\n")
    assert main(["bench", "gsr", "--run-config", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "unknown key 'agnet'" in err and "agent_option" in err
    bad.write_text("- agent\n")
    assert main(["bench", "gsr", "--run-config", str(bad)]) == 2
    assert "expected a mapping" in capsys.readouterr().err
    assert main(["bench", "gsr", "--run-config", str(tmp_path / "none.yaml")]) == 2
    assert "not found" in capsys.readouterr().err
    bad.write_text("mode: [unclosed\n")
    assert main(["bench", "gsr", "--run-config", str(bad)]) == 2
    assert "not valid YAML" in capsys.readouterr().err
    bad.write_text("agent: planner\nmax_steps: many\n")  # click converts the file's values like typed ones
    assert main(["bench", "gsr", "--run-config", str(bad), "--out", str(tmp_path / "x")]) == 2
    assert "Invalid value for '--max-steps'" in capsys.readouterr().err


def test_data_build_run_config(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ds"
    cfg = tmp_path / "data.yaml"
    cfg.write_text(f"preset: smoke\nsamples: 120\nseed: 3\nout: {out}\n")
    assert main(["data", "build", "--run-config", str(cfg), "--seed", "4"]) == 0
    manifest = json.loads((out / ".robosr" / "manifest.json").read_text())
    assert manifest["config"]["seed"] == 4 and manifest["config"]["samples"] == 120
    prov = manifest["provenance"]
    assert prov["robosr"] and prov["python"] and "pyarrow" in prov["packages"]
    cfg.write_text("presett: smoke\n")
    assert main(["data", "build", "--run-config", str(cfg)]) == 2
    assert "unknown key 'presett'" in capsys.readouterr().err


def test_json_values_and_scene_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = tmp_path / "d.yaml"
    cfg.write_text(f"out: {tmp_path / 'ds'}\nsource: [{{name: nosuchsource}}]\n")
    assert main(["data", "build", "--run-config", str(cfg)]) == 2  # the mapping reached the source parser as JSON
    assert "nosuchsource" in capsys.readouterr().err
    scene = tmp_path / "scene.json"
    assert main(["gsr", "scene", "--number", "131", "--wire", "--out", str(scene)]) == 0
    doc = json.loads(scene.read_text())
    assert set(doc) == {"nodes", "edges"} and "table" in doc["nodes"]
    assert main(["validate", str(scene)]) == 0
    assert main(["gsr", "scene", "--number", "2"]) == 2
    assert "it has 1, 18, 59" in capsys.readouterr().err
