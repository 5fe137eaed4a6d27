"""GSR-bench import: the bundled sample, cells, and precise errors for bad YAML and configs."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import pytest
import yaml

from robosr.errors import GsrFormatError
from robosr.tasks.gsr.configs import cell_of, load_configs, load_gsr_tasks, number_range, sample_configs_path
from robosr.tasks.gsr.judge import JudgeKind
from robosr.world.goals import evaluate

EXPECTED = {
    1: ("SOD", "simple", JudgeKind.MOVE_ALL), 18: ("SOD", "general", JudgeKind.MOVE_ALL),
    59: ("SOD", "complex", JudgeKind.MOVE_ALL), 61: ("SAS", "simple", JudgeKind.MOVE_ALL),
    88: ("SAS", "general", JudgeKind.MOVE_ALL), 111: ("SAS", "complex", JudgeKind.MOVE_ALL),
    131: ("GCG", "simple", JudgeKind.COLOUR_BOX), 141: ("GCG", "general", JudgeKind.DISTINCT_DRAWER),
    180: ("GCG", "complex", JudgeKind.COLOUR_PER_DRAWER),
}


def test_bundled_sample() -> None:
    tasks = load_gsr_tasks(sample_configs_path())
    assert [t.number for t in tasks] == list(EXPECTED)
    for t in tasks:
        suite, level, kind = EXPECTED[t.number]  # type: ignore[index]
        assert (t.suite, t.level, t.cell, t.id, t.source) == (suite, level, f"{suite}/{level}", f"gsr-{t.number}", "gsr")
        assert t.judge is not None and t.judge.kind is kind and t.family == kind.value
        assert t.instruction and t.goal.description == t.instruction
        assert not evaluate(t.goal, t.graph).satisfied  # nothing is solved at the start
        assert "isStacked" not in t.meta and t.meta["name"] == f"配置_{t.number}"


def test_sample_selections() -> None:
    by_number = {t.number: t for t in load_gsr_tasks(sample_configs_path())}
    assert by_number[59].judge.objects == tuple(f"yellow_mug{k}" for k in range(1, 6))  # type: ignore[union-attr]
    assert "white_yellow_mug" in by_number[111].judge.objects  # type: ignore[union-attr]
    assert by_number[111].judge.target == "short_cabinet/drawer_middle"  # type: ignore[union-attr]
    assert by_number[141].judge.objects == ("milk", "popcorn", "yellow_book")  # type: ignore[union-attr]


def test_geometry_comes_from_positions() -> None:
    t = load_gsr_tasks(sample_configs_path())[0]
    geo = t.graph.node("red_cube1").geometry
    assert geo is not None and geo.pose is not None and len(geo.pose.position) == 3


@pytest.mark.parametrize(
    ("number", "cell"),
    [(1, ("SOD", "simple")), (15, ("SOD", "simple")), (16, ("SOD", "general")), (30, ("SOD", "general")),
     (31, ("SOD", "complex")), (60, ("SOD", "complex")), (61, ("SAS", "simple")), (75, ("SAS", "simple")),
     (76, ("SAS", "general")), (90, ("SAS", "general")), (91, ("SAS", "complex")), (120, ("SAS", "complex")),
     (121, ("GCG", "simple")), (135, ("GCG", "simple")), (136, ("GCG", "general")), (150, ("GCG", "general")),
     (151, ("GCG", "complex")), (180, ("GCG", "complex"))],
)
def test_cells(number: int, cell: tuple[str, str]) -> None:
    assert cell_of(number) == cell
    lo, hi = number_range(*cell)
    assert lo <= number <= hi


@pytest.mark.parametrize("number", [0, 181, -3])
def test_cell_out_of_range(number: int) -> None:
    with pytest.raises(GsrFormatError, match=f"config number {number} is outside 1..180"):
        cell_of(number)


def test_unknown_cell() -> None:
    with pytest.raises(GsrFormatError, match="no GSR cell XYZ/simple"):
        number_range("XYZ", "simple")


BASE: dict[str, Any] = {
    "id": 1, "number": 5, "name": "配置_5", "created": "2026/01/10",
    "task_query": "move all red_cubes into blue_box",
    "cubes": [{"colorIndex": 0, "position": {"x": 0.1, "y": 0.0, "z": 0.2}, "placement": "on_table"}],
    "scene_graph": {"nodes": ["table", "blue_box", "red_cube1"], "edges": ["blue_box(on)table", "red_cube1(on)table"]},
}


def _write(tmp_path: Path, doc: Any, name: str = "configs.yaml") -> Path:
    p = tmp_path / name
    p.write_text(doc if isinstance(doc, str) else yaml.safe_dump(doc, allow_unicode=True), encoding="utf-8")
    return p


def test_minimal_config_loads(tmp_path: Path) -> None:
    tasks = load_gsr_tasks(_write(tmp_path, {"configs": [BASE]}))
    assert len(tasks) == 1 and tasks[0].judge is not None and tasks[0].judge.objects == ("red_cube1",)


@pytest.mark.parametrize(
    ("mutate", "fragments"),
    [
        (lambda c: c.update(isStacked=True), ["configs[0]", "unknown key(s) ['isStacked']"]),
        (lambda c: c.pop("task_query"), ["configs[0]", "missing key(s) ['task_query']"]),
        (lambda c: c.update(number="five"), ["configs[0].number", "expected an integer"]),
        (lambda c: c.update(number=True), ["configs[0].number", "expected an integer"]),
        (lambda c: c.update(task_query="  "), ["configs[0].task_query", "non-empty string"]),
        (lambda c: c.update(scene_graph={"nodes": []}), ["configs[0].scene_graph", "expected {nodes"]),
        (lambda c: c["scene_graph"].update(edges="a(on)b"), ["configs[0].scene_graph.edges", "list of strings"]),
        (lambda c: c.update(cubes={}), ["configs[0].cubes", "expected a list"]),
        (lambda c: c["scene_graph"]["nodes"].append("bad box"), ["number 5.scene_graph", "nodes[3]", "'bad box'"]),
        (lambda c: c["scene_graph"]["edges"].append("x-on-y"), ["number 5.scene_graph", "edges[2]"]),
        (lambda c: c.update(task_query="dance a little"), ["number 5.task_query", "config 5", "no destination"]),
        (lambda c: c.update(number=999), ["number 999.number", "outside 1..180"]),
        (lambda c: c["cubes"][0]["position"].update(x="left"), ["number 5.cubes[0].position", "numeric x, y, z"]),
        (lambda c: c.update(cubes=["red"]), ["number 5.cubes[0]", "expected an object"]),
    ],
)
def test_bad_configs_name_the_config_and_field(tmp_path: Path, mutate, fragments: list[str]) -> None:  # type: ignore[no-untyped-def]
    cfg = copy.deepcopy(BASE)
    mutate(cfg)
    path = _write(tmp_path, {"configs": [cfg]})
    with pytest.raises(GsrFormatError) as info:
        load_gsr_tasks(path)
    msg = str(info.value)
    assert str(path) in msg
    for f in fragments:
        assert f in msg, msg


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("configs: [\n  - {number: 1", "is not valid YAML"),
        ("- 1\n- 2\n", "expected a top-level 'configs:' list"),
        ("configs: {}\n", "expected a top-level 'configs:' list"),
        ("configs: []\nextra: 1\n", "expected a top-level 'configs:' list"),
        ("configs:\n  - 7\n", "configs[0]: expected a config object, got int"),
    ],
)
def test_bad_yaml(tmp_path: Path, text: str, fragment: str) -> None:
    path = _write(tmp_path, text)
    with pytest.raises(GsrFormatError) as info:
        load_configs(path)
    assert fragment in str(info.value) and str(path) in str(info.value)


def test_duplicate_numbers_and_missing_file(tmp_path: Path) -> None:
    path = _write(tmp_path, {"configs": [BASE, BASE]})
    with pytest.raises(GsrFormatError, match=r"config number 5 appears twice \(configs\[0\] and \[1\]\)"):
        load_gsr_tasks(path)
    with pytest.raises(GsrFormatError, match="file not found"):
        load_gsr_tasks(tmp_path / "nope.yaml")
    (tmp_path / "latin1.yaml").write_bytes("configs: [] # \xe9".encode("latin-1"))
    with pytest.raises(GsrFormatError, match="not UTF-8"):
        load_gsr_tasks(tmp_path / "latin1.yaml")


def test_configs_beyond_180_carry_their_cell() -> None:
    from robosr.errors import GsrFormatError
    from robosr.tasks.gsr.configs import config_to_task, parse_config

    base = {"number": 200, "scene_graph": {"nodes": ["table", "red_box", "red_cube1"],
                                           "edges": ["red_box(on)table", "red_cube1(on)table"]},
            "task_query": "move all red_cubes into red_box"}
    with pytest.raises(GsrFormatError, match=r"outside 1\.\.180"):
        config_to_task(parse_config(base))
    task = config_to_task(parse_config({**base, "suite": "SOD", "level": "general"}))
    assert task.cell == "SOD/general"
    with pytest.raises(GsrFormatError):
        config_to_task(parse_config({**base, "suite": "XXX", "level": "general"}))
