"""The ``robosr`` CLI, called in-process: plan, gsr import, validate, schema, and --help everywhere."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import typer

from robosr.cli.main import app, main
from robosr.schema.jsonio import dumps
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.tasks.task import load_tasks
from tests.corpus import CORPUS

PLAN_KEYS = {"number", "suite", "level", "plan", "length", "official_progress", "strict_progress", "seconds"}
SAMPLE = load_gsr_tasks(sample_configs_path())


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_plan_json_all_sample_configs(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "plan", "--json")
    assert code == 0
    rows = [json.loads(line) for line in out.splitlines()]
    assert [r["number"] for r in rows] == [t.number for t in SAMPLE]
    for row, task in zip(rows, SAMPLE):
        assert set(row) == PLAN_KEYS
        assert (row["suite"], row["level"]) == (task.suite, task.level)
        assert row["suite"] in ("SOD", "SAS", "GCG") and row["level"] in ("simple", "general", "complex")
        assert row["official_progress"] == 1.0 and row["strict_progress"] == 1.0
        assert row["length"] == len(row["plan"]) and all(isinstance(c, str) for c in row["plan"])
        assert isinstance(row["seconds"], float) and row["seconds"] >= 0


def test_plan_explicit_file_and_number(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "plan", str(sample_configs_path()), "--number", "141", "--json")
    assert code == 0
    (row,) = [json.loads(line) for line in out.splitlines()]
    assert row["number"] == 141 and row["suite"] == "GCG" and row["level"] == "general" and row["length"] == 7


def test_plan_text_output(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "plan", "-n", "61")
    assert code == 0
    assert out.startswith("#61 SAS/simple 'move all red_cubes into blue_lid_box.': solved, 7 commands")
    assert "    1. open blue_lid_box" in out


def test_plan_unknown_number(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "plan", "--number", "999")
    assert code == 2 and out == ""
    assert err.startswith("error: --number 999: no config with that number") and "1, 18, 59" in err


def test_plan_bad_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("configs: [\n", encoding="utf-8")
    code, out, err = run(capsys, "plan", str(bad))
    assert code == 2 and out == ""
    assert err.startswith("error: ") and "is not valid YAML" in err and "Traceback" not in err
    code, _, err = run(capsys, "plan", str(tmp_path / "missing.yaml"))
    assert code == 2 and err.startswith("error: ") and "file not found" in err


def test_plan_reports_unsolved(capsys: pytest.CaptureFixture[str]) -> None:
    _, out, _ = run(capsys, "plan", "--number", "180", "--json", "--max-expansions", "3")
    row = json.loads(out)
    assert set(row) == PLAN_KEYS | {"status"}
    assert row["status"] == "limit" and row["plan"] == [] and row["length"] == 0 and row["strict_progress"] < 1.0


def test_gsr_import(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out_file = tmp_path / "tasks.jsonl"
    code, out, _ = run(capsys, "gsr", "import", str(sample_configs_path()), "--out", str(out_file))
    assert code == 0 and out.strip() == f"wrote 9 tasks to {out_file}"
    assert load_tasks(out_file) == SAMPLE
    code, _, err = run(capsys, "gsr", "import", str(tmp_path / "nope.yaml"), "-o", str(tmp_path / "x.jsonl"))
    assert code == 2 and err.startswith("error: ") and not (tmp_path / "x.jsonl").exists()


def test_validate_valid_files(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    robosr_file = tmp_path / "scene.json"
    robosr_file.write_text(dumps(CORPUS["drawer_source"].graph(), indent=2), encoding="utf-8")
    code, out, _ = run(capsys, "validate", str(robosr_file))
    assert code == 0 and out.strip() == f"{robosr_file}: valid"
    wire = tmp_path / "wire.json"
    t = CORPUS["stacked_boxes"]
    wire.write_text(json.dumps({"timestamp": 1, "nodes": list(t.nodes), "edges": list(t.edges)}), encoding="utf-8")
    assert run(capsys, "validate", str(wire))[0] == 0


def test_validate_lists_every_problem(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    wire = tmp_path / "broken.json"
    wire.write_text(json.dumps({"nodes": ["table", "red_box", "red_box", "red_cube1", "milk(open)"],
                                "edges": ["red_cube1(in)red_box", "red_cube1(on)table", "milk(on)ghost"]}))
    _, out, err = run(capsys, "validate", str(wire))
    lines = out.splitlines()
    assert lines == [
        "[duplicate_node] red_box: node id defined 2 times; ids must be unique",
        "[state_not_allowed] milk: has state 'open' but a 'item' is not openable",
        "[unknown_node] ghost: edge milk(on)ghost names unknown object 'ghost'",
        "[multiple_locations] red_cube1: is in/on several places at once (red_cube1(in)red_box, red_cube1(on)table); "
        "an object has one support or container",
    ]
    assert err.strip() == f"{wire}: 4 problem(s)"


@pytest.mark.parametrize(
    ("content", "fragment"),
    [
        ("{not json", "is not valid JSON"),
        ('{"nodes": ["table"], "edges": ["a (on) b"]}', "edges[0]: edge string 'a (on) b'"),
        ('{"nodes": [], "edges": [], "frame": 3}', "unknown keys ['frame']"),
        ('{"format": "robosr.scene_graph", "version": 7, "nodes": [], "edges": []}', "$.version: unsupported version"),
        ('{"format": "robosr.scene_graph", "version": 1, "nodes": [{"id": "a"}], "edges": []}',
         "$.nodes[0]: missing required key(s) ['category']"),
    ],
)
def test_validate_bad_files(capsys: pytest.CaptureFixture[str], tmp_path: Path, content: str, fragment: str) -> None:
    p = tmp_path / "g.json"
    p.write_text(content, encoding="utf-8")
    code, out, err = run(capsys, "validate", str(p))
    assert code == 2 and out == ""
    assert err.startswith("error: ") and fragment in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_validate_missing_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, _, err = run(capsys, "validate", str(tmp_path / "none.json"))
    assert code == 2 and err.startswith("error: file not found")


def test_schema_command(capsys: pytest.CaptureFixture[str]) -> None:
    from robosr.schema.jsonio import json_schema

    code, out, _ = run(capsys, "schema")
    assert code == 0 and json.loads(out) == json_schema()


def _command_paths(cmd: object, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    """Every command path; groups are recognised by their ``commands`` (typer may vendor its own click)."""
    paths = [prefix]
    for name, sub in sorted(getattr(cmd, "commands", {}).items()):
        paths += _command_paths(sub, (*prefix, name))
    return paths


PATHS = _command_paths(typer.main.get_command(app))


def test_core_commands_are_registered() -> None:
    assert {("plan",), ("validate",), ("schema",), ("gsr",), ("gsr", "import")} <= set(PATHS)


@pytest.mark.parametrize("path", PATHS, ids=lambda p: " ".join(p) or "robosr")
def test_help_for_every_command(capsys: pytest.CaptureFixture[str], path: tuple[str, ...]) -> None:
    code, out, _ = run(capsys, *path, "--help")
    assert code == 0
    assert "Usage:" in out and "--help" in out


def test_validate_exits_non_zero_on_problems(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    wire = tmp_path / "broken.json"
    wire.write_text(json.dumps({"nodes": ["table", "milk(open)"], "edges": []}))
    assert run(capsys, "validate", str(wire))[0] == 1


def test_plan_exits_1_when_a_config_is_unsolved(capsys: pytest.CaptureFixture[str]) -> None:
    assert run(capsys, "plan", "--number", "180", "--json", "--max-expansions", "3")[0] == 1


def test_usage_errors_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "plan", "--bogus")
    assert code == 2 and "No such option" in err
    code, _, err = run(capsys, "frobnicate")
    assert code == 2 and "No such command" in err
