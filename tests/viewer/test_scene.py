"""The scene picture: every node drawn once, containment drawn as nesting, geometry consistent."""

from __future__ import annotations

import itertools
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosr.schema.wire import to_wire
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.viewer.scene import Box, changed_nodes, layout, scene_svg

SVG = "{http://www.w3.org/2000/svg}"
SAMPLES = [(t.number, *to_wire(t.graph)) for t in load_gsr_tasks(sample_configs_path())]


def _groups(svg: str) -> tuple[dict[str, ET.Element], dict[ET.Element, ET.Element]]:
    root = ET.fromstring(svg)
    parent = {c: p for p in root.iter() for c in p}
    groups: dict[str, ET.Element] = {}
    for g in root.iter(f"{SVG}g"):
        if "data-id" in g.attrib:
            assert g.attrib["data-id"] not in groups, f"{g.attrib['data-id']} drawn twice"
            groups[g.attrib["data-id"]] = g
    return groups, parent


def _holder(g: ET.Element, parent: dict[ET.Element, ET.Element]) -> tuple[str, str]:
    """(relation group 'inside'/'on', id of the object group that holds ``g``)."""
    wrap = parent[g]
    return wrap.attrib["class"], parent[wrap].attrib["data-id"]


@pytest.mark.parametrize(("number", "nodes", "edges"), SAMPLES, ids=[f"config{n}" for n, _, _ in SAMPLES])
def test_sample_config_svg_nests_every_node(number: int, nodes: list[str], edges: list[str]) -> None:
    svg = scene_svg(nodes, edges)
    groups, parent = _groups(svg)
    names = [n.split("(")[0] for n in nodes]
    assert set(groups) == set(names)
    for n in nodes:  # open/closed state is drawn (class and label)
        if "(" in n:
            name, state = n[:-1].split("(")
            assert state in groups[name].attrib["class"].split()
            assert f"({state})" in "".join(groups[name].itertext())
    for e in edges:
        subj, rest = e.split("(", 1)
        rel, obj = rest.split(")", 1)
        assert _holder(groups[subj], parent) == ("inside" if rel == "in" else "on", obj), e
    for name in names:
        if "/" in name:  # drawers sit inside their cabinet, top to bottom high, middle, low
            assert _holder(groups[name], parent) == ("inside", name.split("/")[0])
    cabinets = [g for g in groups.values() if "cabinet" in g.attrib["class"].split()]
    for cab in cabinets:
        inside = next(c for c in cab if c.attrib.get("class") == "inside")
        order = [c.attrib["data-id"].split("/")[1] for c in inside if "drawer" in c.attrib["class"].split()]
        assert order == ["drawer_high", "drawer_middle", "drawer_low"]


def _check_geometry(b: Box) -> None:
    for c in b.inside:
        assert b.x <= c.x and c.x + c.w <= b.x + b.w and b.y < c.y and c.y + c.h <= b.y + b.h, (b.id, c.id)
        _check_geometry(c)
    for c in b.on:
        assert c.y + c.h <= b.y, (b.id, c.id)  # stacked above its support
        _check_geometry(c)
    for group in (b.inside, b.on):  # siblings never overlap
        for left, right in itertools.pairwise(group):
            assert left.x + left.w <= right.x or left.y + left.h <= right.y, (left.id, right.id)


@pytest.mark.parametrize(("number", "nodes", "edges"), SAMPLES, ids=[f"config{n}" for n, _, _ in SAMPLES])
def test_sample_config_geometry(number: int, nodes: list[str], edges: list[str]) -> None:
    scene = layout(nodes, edges)
    for r in scene.roots:
        _check_geometry(r)
        assert r.x >= 0 and r.x + r.w <= scene.width and r.y >= 0 and r.y + r.h <= scene.height


@st.composite
def _graphs(draw: st.DrawFn) -> tuple[list[str], list[str]]:
    n = draw(st.integers(1, 12))
    kinds = draw(st.lists(st.sampled_from(["cube", "box", "lid_box"]), min_size=n, max_size=n))
    names = [f"red_{k}{i}" for i, k in enumerate(kinds)]
    nodes = ["table"] + [nm + ("(closed)" if k == "lid_box" and draw(st.booleans()) else "") for nm, k in zip(names, kinds)]
    edges = []
    for i, nm in enumerate(names):  # parent among earlier objects (a forest on the table) or the table
        p = draw(st.integers(-1, i - 1))
        rel = draw(st.sampled_from(["in", "on"]))
        edges.append(f"{nm}(on)table" if p < 0 else f"{nm}({rel}){names[p]}")
    return nodes, edges


@settings(max_examples=60, deadline=None)
@given(_graphs())
def test_random_graphs_lay_out_without_overlap(graph: tuple[list[str], list[str]]) -> None:
    nodes, edges = graph
    scene = layout(nodes, edges)
    assert {b.id for b in scene.boxes()} == {n.split("(")[0] for n in nodes}
    for r in scene.roots:
        _check_geometry(r)
    groups, _ = _groups(scene_svg(nodes, edges))
    assert set(groups) == {n.split("(")[0] for n in nodes}


def test_hand_unknown_parent_and_cycles_are_still_drawn() -> None:
    nodes = ["table", "red_box", "red_cube1", "a", "b"]
    edges = ["red_box(on)table", "red_cube1(in)hand", "a(on)b", "b(on)a", "red_box(in)ghost_box"]
    scene = layout(nodes, edges)
    ids = [b.id for b in scene.boxes()]
    assert sorted(ids) == sorted(["table", "red_box", "red_cube1", "a", "b", "hand"])
    kinds = {b.id: b.kind for b in scene.boxes()}
    assert kinds["hand"] == "hand" and kinds["red_cube1"] == "item"


def test_changed_nodes_reports_moves_and_state_flips() -> None:
    before = (["table", "red_box", "red_cube1", "c/drawer_low(closed)", "c"], ["red_cube1(on)table", "red_box(on)table"])
    after = (["table", "red_box", "red_cube1", "c/drawer_low(open)", "c"], ["red_cube1(in)red_box", "red_box(on)table"])
    assert changed_nodes(*before, *after) == {"red_cube1", "c/drawer_low"}
    svg = scene_svg(*after, changed=["red_cube1"])
    groups, _ = _groups(svg)
    assert "changed" in groups["red_cube1"].attrib["class"].split()
    assert "changed" not in groups["red_box"].attrib["class"].split()


def test_draw_cli_svg_and_png(tmp_path: Path) -> None:
    from robosr.cli.main import main

    svg = tmp_path / "scene.svg"
    assert main(["draw", "--configs", str(sample_configs_path()), "--number", "180", "--out", str(svg)]) == 0
    groups, _ = _groups(svg.read_text(encoding="utf-8"))
    assert "short_cabinet/drawer_middle" in groups
    wire = tmp_path / "g.json"
    wire.write_text('{"nodes": ["table", "red_box", "red_cube1"], "edges": ["red_box(on)table", "red_cube1(in)red_box"]}')
    assert main(["draw", str(wire), "--out", str(tmp_path / "g.svg")]) == 0
    assert main(["draw", "--configs", str(sample_configs_path()), "--number", "99999", "--out", str(svg)]) == 2
    assert main(["draw", str(wire), "--out", str(tmp_path / "g.gif")]) == 2
    pytest.importorskip("matplotlib")
    png = tmp_path / "scene.png"
    assert main(["draw", str(wire), "--out", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_rgb_mask_overlay(tmp_path: Path) -> None:
    np = pytest.importorskip("numpy")
    from PIL import Image

    from robosr.cli.main import main

    rgb = np.full((60, 80, 3), 200, dtype=np.uint8)
    ids = np.zeros((60, 80), dtype=np.uint16)
    ids[10:30, 10:30] = 1
    ids[35:55, 40:70] = 2
    Image.fromarray(rgb).save(tmp_path / "rgb.png")
    Image.fromarray(ids).save(tmp_path / "masks.png")
    (tmp_path / "masks.json").write_text('{"format": "robosr.masks", "version": 1, "instances": ['
                                         '{"id": 1, "category": "cube", "colour": "red", "score": 0.9},'
                                         '{"id": 2, "category": "box", "colour": "blue", "score": 0.8}]}')
    wire = tmp_path / "g.json"
    wire.write_text('{"nodes": ["table", "blue_box", "red_cube1"], "edges": ["blue_box(on)table", "red_cube1(on)table"]}')
    out = tmp_path / "overlay.png"
    assert main(["draw", str(wire), "--rgb", str(tmp_path / "rgb.png"), "--masks", str(tmp_path / "masks.png"),
                 "--out", str(out)]) == 0
    img = np.asarray(Image.open(out).convert("RGB"))
    assert img.shape[1] > 80  # the relation list beside the image
    assert (img[20, 20] != 200).any() and (img[45, 55] != 200).any() and (img[5, 5] == 200).all()
    assert main(["draw", "--rgb", str(tmp_path / "rgb.png"), "--out", str(out)]) == 2  # masks missing
