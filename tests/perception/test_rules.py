"""Geometry -> graph rules: the gsr rule set reproduces every bundled sample graph from positions."""

from __future__ import annotations

import copy
import math

import pytest
import yaml

from robosr.perception.gsr import check_config, config_objects
from robosr.perception.objects import ObjectGeometry
from robosr.perception.rules import RULE_SETS, Tolerances, locate
from robosr.perception.spatial import footprint_gap
from robosr.tasks.gsr.configs import sample_configs_path

CONFIGS = yaml.safe_load(sample_configs_path().read_text(encoding="utf-8"))["configs"]


@pytest.mark.parametrize("cfg", CONFIGS, ids=lambda c: str(c["number"]))
def test_gsr_rules_rebuild_every_sample_graph_exactly(cfg: dict) -> None:
    check = check_config(cfg, RULE_SETS.get("gsr")().build())
    assert check.exact, check.to_json()


def test_a_moved_cube_changes_the_rebuilt_graph() -> None:
    cfg = copy.deepcopy(next(c for c in CONFIGS if c["number"] == 1))
    cfg["cubes"][0]["position"] = dict(cfg["boxes"][0]["position"], y=4.0)  # drop it into the box
    check = check_config(cfg)
    assert not check.exact
    assert check.missing_edges == ("red_cube1(on)table",) and check.extra_edges == ("red_cube1(in)blue_box",)


def test_unknown_asset_is_reported() -> None:
    cfg = copy.deepcopy(next(c for c in CONFIGS if c["number"] == 88))
    cfg["libero_assets"][0]["assetId"] = "mystery_jar"
    check = check_config(cfg)
    assert any("mystery_jar" in n for n in check.notes)
    assert "mystery_jar(on)table" in check.extra_edges


def test_lying_asset_rests_on_its_side() -> None:
    cfg = next(c for c in CONFIGS if c["number"] == 141)
    milk = next(o for o in config_objects(cfg)[0] if o.name == "milk")
    assert milk.half[1] == pytest.approx(2.2)  # lying in the blue box, not upright (5.7)


def test_tolerances_are_parameters() -> None:
    cube = ObjectGeometry("red_cube1", "cube", (0.0, 5.8, 0.0), (1.5, 1.5, 1.5))  # centre 3.8 above the top
    assert locate([cube])["red_cube1"].relation == "out"
    assert locate([cube], Tolerances(table_centre_band=(-1.0, 4.0)))["red_cube1"].relation == "on"


def _obj(name: str, x: float, z: float, *, tilt: float = 0.0, yaw: float = 0.0, cat: str = "item",
         half: tuple[float, float, float] = (1.0, 2.0, 1.0)) -> ObjectGeometry:
    y = 2.0 + half[1] * math.cos(tilt) + half[2] * math.sin(tilt)
    return ObjectGeometry(name, cat, (x, y, z), half, yaw, tilt=tilt)


def test_full_rules_find_adjacent_and_tilted() -> None:
    a, b, far = _obj("a", 0, 0), _obj("b", 2.5, 0), _obj("c", 30, 0)
    book = _obj("book", -2.0, 0.0, tilt=math.radians(25), yaw=math.pi / 2, half=(1.0, 3.0, 0.3))
    graph = RULE_SETS.get("full")().build().graph([a, b, far, book])
    rels = {str(e) for e in graph.edges if e.relation not in ("on", "in", "out")}
    assert "a(adjacent)b" in rels
    assert "book(tilted_against)a" in rels
    assert not any("c" in (e.split("(")[0], e.split(")")[1]) for e in rels)
    assert footprint_gap(a, b) == pytest.approx(0.5)
