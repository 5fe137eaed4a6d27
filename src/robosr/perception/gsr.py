"""Rebuild a GSR-bench config's scene graph from its object ``position``s alone.

:func:`config_objects` reads the raw config mapping (FORMAT.md §1; names follow the benchmark:
``<colour>_box``, ``<colour>_lid_box``, ``<colour>_mug<k>`` / ``<colour>_cube<k>`` counted per colour,
assets by id) into :class:`ObjectGeometry`; the vertical half extent of a LIBERO asset, whose mesh
is not public, is the resting half-height of :mod:`robosr.perception.bodies` that puts its bottom on
a surface beneath it.  :func:`check_config` compares the rebuilt graph with the stored one and says,
per config, what differs and why it may (unknown assets, unplaceable bodies).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from robosr.errors import GsrFormatError
from robosr.perception.bodies import BODIES, TABLE_TOP, body_of, category_of, resting_half_heights
from robosr.perception.objects import ObjectGeometry, cabinet_drawers
from robosr.perception.rules import RuleSet, Tolerances
from robosr.schema.vocab import COLOURS

REST_TOLERANCE = 0.6
"""An asset rests on a surface when its bottom is within this of it (scene units)."""


@dataclass(frozen=True, slots=True)
class ConfigCheck:
    """Outcome of rebuilding one config: ``exact`` when nodes and edges match the stored graph."""

    number: int
    exact: bool
    missing_nodes: tuple[str, ...] = ()
    extra_nodes: tuple[str, ...] = ()
    missing_edges: tuple[str, ...] = ()
    extra_edges: tuple[str, ...] = ()
    order_differs: bool = False
    notes: tuple[str, ...] = ()  # e.g. assets without a known body size

    def to_json(self) -> dict[str, Any]:
        return {"number": self.number, "exact": self.exact, "missing_nodes": list(self.missing_nodes),
                "extra_nodes": list(self.extra_nodes), "missing_edges": list(self.missing_edges),
                "extra_edges": list(self.extra_edges), "order_differs": self.order_differs,
                "notes": list(self.notes)}


def _xyz(obj: Mapping[str, Any], path: str) -> tuple[float, float, float]:
    pos = obj.get("position")
    try:
        return (float(pos["x"]), float(pos["y"]), float(pos["z"]))  # type: ignore[index]
    except (KeyError, TypeError, ValueError):
        raise GsrFormatError("expected position {x, y, z} with numbers", path=f"{path}.position") from None


def _surfaces(x: float, z: float, boxes: Sequence[ObjectGeometry]) -> list[float]:
    """Heights of the surfaces under (x, z): the table, box floors and box tops."""
    out = [TABLE_TOP]
    for b in boxes:
        if abs(x - b.centre[0]) < b.half[0] and abs(z - b.centre[2]) < b.half[2]:
            out += [b.bottom + 1.0, b.support_top]
    return out


def _rest_half(asset: str, y: float, x: float, z: float, boxes: Sequence[ObjectGeometry]) -> float:
    options = resting_half_heights(body_of(category_of(asset), asset))
    surf = _surfaces(x, z, boxes)
    residual = [(min(abs(y - h - s) for s in surf), i) for i, h in enumerate(options)]
    best, i = min(residual)
    return options[i] if best <= REST_TOLERANCE else options[0]


def _colour(obj: Mapping[str, Any], path: str) -> str | None:
    ci = obj.get("colorIndex")
    if not isinstance(ci, int) or isinstance(ci, bool) or not 0 <= ci < len(COLOURS):
        return None
    return COLOURS[ci]


def config_objects(cfg: Mapping[str, Any], path: str = "$") -> tuple[list[ObjectGeometry], list[str]]:
    """Objects of a raw GSR config in the benchmark's node order, and notes on what had to be guessed."""
    notes: list[str] = []
    boxes: list[ObjectGeometry] = []
    for key, kind in (("boxes", "box"), ("boxes_with_lid", "lid_box")):
        for i, obj in enumerate(cfg.get(key) or []):
            colour = _colour(obj, f"{path}.{key}[{i}]")
            if colour is None:
                notes.append(f"{key}[{i}] has no valid colorIndex; skipped")
                continue
            state = None
            if kind == "lid_box":
                state = "open" if obj.get("isOpen") else "closed"
            boxes.append(ObjectGeometry(f"{colour}_{kind}", kind, _xyz(obj, f"{path}.{key}[{i}]"),
                                        BODIES[kind].half, float(obj.get("rotation") or 0.0), colour, state=state))
    out: list[ObjectGeometry] = list(boxes)
    counters: dict[str, int] = {}
    for key, kind in (("mugs", "mug"), ("cubes", "cube")):
        for i, obj in enumerate(cfg.get(key) or []):
            colour = _colour(obj, f"{path}.{key}[{i}]")
            if colour is None:
                notes.append(f"{key}[{i}] has no valid colorIndex; skipped")
                continue
            fam = f"{colour}_{kind}"
            counters[fam] = counters.get(fam, 0) + 1
            out.append(ObjectGeometry(f"{fam}{counters[fam]}", kind, _xyz(obj, f"{path}.{key}[{i}]"),
                                      BODIES[kind].half, float(obj.get("rotation") or 0.0), colour))
    for i, obj in enumerate(cfg.get("libero_assets") or []):
        p = f"{path}.libero_assets[{i}]"
        asset = obj.get("assetId")
        if not isinstance(asset, str):
            notes.append(f"libero_assets[{i}] has no assetId; skipped")
            continue
        x, y, z = _xyz(obj, p)
        yaw = float(obj.get("rotation") or 0.0)
        category = category_of(asset)
        if asset not in BODIES:
            notes.append(f"{asset}: no body size known (LIBERO mesh not public); a 4x4x4 box was assumed")
        body = body_of(category, asset)
        if category == "cabinet":
            opened = {d.get("partName") for d in obj.get("drawers") or [] if isinstance(d, Mapping) and d.get("isOpen")}
            drawers = cabinet_drawers((x, y, z), yaw, {str(o) for o in opened})
            out.append(ObjectGeometry(asset, category, (x, y, z), body.half, yaw, asset=asset, drawers=drawers))
            continue
        hy = _rest_half(asset, y, x, z, boxes)
        hx, _, hz = body.half
        out.append(ObjectGeometry(asset, category, (x, y, z), (hx, hy, hz), yaw, asset=asset))
    return out, notes


def rebuild_config(cfg: Mapping[str, Any], rules: RuleSet | None = None, path: str = "$") -> tuple[
        list[str], list[str], list[str]]:
    """``(nodes, edges, notes)`` rebuilt from the config's positions by ``rules`` (default: ``gsr``)."""
    from robosr.schema.wire import to_wire

    objs, notes = config_objects(cfg, path)
    graph = (rules or RuleSet(Tolerances(), spatial=False)).graph(objs)
    nodes, edges = to_wire(graph)
    return nodes, edges, notes


def check_config(cfg: Mapping[str, Any], rules: RuleSet | None = None, path: str = "$") -> ConfigCheck:
    """Compare the graph rebuilt from positions with the config's stored ``scene_graph``."""
    number = int(cfg.get("number") or 0)
    sg = cfg.get("scene_graph") or {}
    want_nodes, want_edges = list(sg.get("nodes") or []), list(sg.get("edges") or [])
    nodes, edges, notes = rebuild_config(cfg, rules, path)
    mn = tuple(n for n in want_nodes if n not in nodes)
    en = tuple(n for n in nodes if n not in want_nodes)
    me = tuple(e for e in want_edges if e not in edges)
    ee = tuple(e for e in edges if e not in want_edges)
    same_sets = not (mn or en or me or ee)
    order = same_sets and (nodes != want_nodes or edges != want_edges)
    return ConfigCheck(number, same_sets and not order, mn, en, me, ee, order, tuple(notes))


__all__ = ["REST_TOLERANCE", "ConfigCheck", "check_config", "config_objects", "rebuild_config"]
