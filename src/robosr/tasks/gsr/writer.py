"""Write tasks as a GSR-bench ``saved_configs.yaml`` (the schema of FORMAT.md §1).

The stored ``scene_graph`` is authoritative; the object arrays are rebuilt from
the graph so GSR-bench's simulator can place the objects: boxes, lid boxes,
GSR-named mugs and cubes (with ``colorIndex``, ordered so the per-colour
counters reproduce the node names), LIBERO assets and the cabinet with its
drawers' ``isOpen``.  Poses come from node geometry when present, otherwise a
plausible deterministic layout is synthesised (stacked boxes higher up,
contents near their container, drawer contents at the drawer's height).
Configs numbered beyond 180 (procedural suites larger than GSR's ranges) also
carry ``suite`` and ``level``, since their number no longer implies the cell.
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Iterable
from datetime import datetime, timedelta
from pathlib import Path
from typing import Any

import yaml

from robosr.errors import GsrFormatError
from robosr.fsio import atomic_write_text
from robosr.schema.graph import SceneGraph
from robosr.schema.vocab import COLOURS
from robosr.schema.wire import to_wire
from robosr.tasks.task import Task

_GSR_CM = re.compile(r"^(?P<c>[a-z]+)_(?P<kind>cube|mug)(?P<k>\d+)$")
_HEX = {"red": "#ff4444", "yellow": "#ffdd44", "blue": "#4488ff", "green": "#44cc44", "white": "#f0f0f0"}
ASSET_SOURCE = {
    "short_cabinet": "articulated", "porcelain_mug": "turbosquid", "white_yellow_mug": "turbosquid",
    "red_coffee_mug": "turbosquid", "yellow_book": "turbosquid", "black_book": "turbosquid", "plate": "scanned",
    "red_bowl": "scanned", "akita_black_bowl": "scanned", "white_bowl": "scanned",
}
HEIGHT = {"box": 6.5, "lid_box": 6.5, "mug": 4.5, "cube": 3.5, "cabinet": 11.5}
STACK_STEP = 8.5
DRAWER_HEIGHT = {"low": 5.0, "middle": 11.0, "high": 17.0}


def _unit(key: str) -> float:
    """A deterministic number in [0, 1) from a string."""
    return int.from_bytes(hashlib.sha256(key.encode()).digest()[:8], "big") / 2**64


def _positions(graph: SceneGraph) -> dict[str, tuple[tuple[float, float, float], float]]:
    """Pose of every object node: its geometry, or a synthesised spot consistent with the edges."""
    out: dict[str, tuple[tuple[float, float, float], float]] = {}
    for n in graph.nodes:
        if n.geometry is not None and n.geometry.pose is not None:
            out[n.id] = (n.geometry.pose.position, n.geometry.pose.yaw)

    def place(nid: str, depth: int = 0) -> tuple[tuple[float, float, float], float]:
        if nid in out:
            return out[nid]
        node = graph.node(nid)
        loc = graph.location(nid)
        base = HEIGHT.get(node.category, 4.0)
        jx, jz = _unit(nid + ":x") - 0.5, _unit(nid + ":z") - 0.5
        if loc is None or loc.object == "table" or depth > len(graph) or loc.object not in graph:
            pos = (round(110 * jx, 3), base, round(50 * jz, 3))
        else:
            parent = graph.node(loc.object)
            if parent.category == "drawer":
                cab = graph.parent_of(parent.id) or "short_cabinet"
                (cx, _cy, cz), _ = place(cab, depth + 1) if cab in graph else ((0.0, 0.0, 0.0), 0.0)
                level = parent.id.rsplit("_", 1)[-1]
                pos = (round(cx + 6 * jx, 3), DRAWER_HEIGHT.get(level, 5.0), round(cz + 6 * jz, 3))
            else:
                (px, py, pz), _ = place(parent.id, depth + 1)
                if loc.relation == "on" and node.category in ("box", "lid_box"):
                    pos = (round(px + 2 * jx, 3), py + STACK_STEP, round(pz + 2 * jz, 3))
                elif loc.relation == "on":
                    pos = (round(px + 2 * jx, 3), py + 6.0, round(pz + 2 * jz, 3))
                else:
                    pos = (round(px + 6 * jx, 3), py - 1.0, round(pz + 6 * jz, 3))
        out[nid] = (pos, round(6.2832 * _unit(nid + ":r") - 3.1416, 4))
        return out[nid]

    for n in graph.nodes:
        if n.category not in ("table", "drawer"):
            place(n.id)
    return out


def _pose(p: tuple[tuple[float, float, float], float]) -> dict[str, Any]:
    (x, y, z), yaw = p
    return {"position": {"x": float(x), "y": float(y), "z": float(z)}, "rotation": float(yaw)}


def config_from_task(task: Task, *, created: datetime | None = None) -> dict[str, Any]:
    """One ``configs:`` entry for ``task`` (its number is required)."""
    if task.number is None:
        raise GsrFormatError(f"task {task.id!r} has no config number; GSR-bench configs need one", path="number")
    g = task.graph
    poses = _positions(g)
    boxes: list[dict[str, Any]] = []
    lids: list[dict[str, Any]] = []
    mugs: list[tuple[int, dict[str, Any]]] = []
    cubes: list[tuple[int, dict[str, Any]]] = []
    assets: list[dict[str, Any]] = []
    box_index = {n.id: i for i, n in enumerate(x for x in g.nodes if x.category == "box")}
    for n in g.nodes:
        loc = g.location(n.id)
        if n.category in ("box", "lid_box") and n.colours and n.colours[0] in COLOURS:
            ci = COLOURS.index(n.colours[0])
            if n.category == "box":
                stacked = loc is not None and loc.relation == "on" and loc.object in box_index
                boxes.append({**_pose(poses[n.id]), "colorIndex": ci, "isStacked": stacked,
                              "stackedOn": box_index[loc.object] if stacked and loc is not None else None})
            else:
                lids.append({"name": f"lid_box_{len(lids)}", **_pose(poses[n.id]), "color": _HEX[n.colours[0]],
                             "colorIndex": ci, "isOpen": n.state == "open"})
        elif (m := _GSR_CM.match(n.id)) and m["c"] in COLOURS:
            placement = "on_table" if loc is None or loc.object == "table" else "in_box"
            entry = {**_pose(poses[n.id]), "colorIndex": COLOURS.index(m["c"]), "placement": placement,
                     "targetBoxIndex": None}
            (mugs if m["kind"] == "mug" else cubes).append((int(m["k"]), entry))
        elif n.category == "cabinet":
            drawers = [{"partName": d.rsplit("/", 1)[1], "isOpen": g.node(d).state == "open"}
                       for d in g.parts_of(n.id)]
            assets.append({"assetId": n.id, "category": "articulated", **_pose(poses[n.id]), "drawers": drawers})
        elif n.category not in ("table", "drawer"):
            assets.append({"assetId": n.id, "category": ASSET_SOURCE.get(n.id, "hope"), **_pose(poses[n.id])})
    nodes, edges = to_wire(g)
    extra: dict[str, Any] = {}
    if not 1 <= task.number <= 180 and task.suite and task.level:
        extra = {"suite": task.suite, "level": task.level}  # outside GSR's ranges the number cannot say the cell
    when = created or datetime(2026, 1, 10, 9, 0, 0) + timedelta(minutes=task.number)
    return {
        "id": int(when.timestamp() * 1000) + task.number,
        "number": task.number,
        "name": f"配置_{task.number}",
        "created": when.strftime("%Y/%m/%d %H:%M:%S"),
        "boxes": boxes,
        "boxes_with_lid": lids,
        "mugs": [e for _, e in sorted(mugs, key=lambda t: t[0])],
        "cubes": [e for _, e in sorted(cubes, key=lambda t: t[0])],
        "libero_assets": assets,
        "scene_graph": {"nodes": nodes, "edges": edges},
        "task_query": task.instruction,
        **extra,
    }


def _configs(tasks: Iterable[Task]) -> list[dict[str, Any]]:
    configs = [config_from_task(t) for t in tasks]
    seen: set[int] = set()
    for c in configs:
        if c["number"] in seen:
            raise GsrFormatError(f"two tasks share config number {c['number']}", path="number")
        seen.add(c["number"])
    return configs


def dump_gsr_yaml(tasks: Iterable[Task]) -> str:
    """The YAML text of ``tasks`` as a GSR-bench config file."""
    return yaml.safe_dump({"configs": _configs(tasks)}, allow_unicode=True, sort_keys=False, default_flow_style=False)


def write_gsr_yaml(tasks: Iterable[Task], path: str | Path) -> int:
    """Write ``tasks`` as a GSR-bench ``saved_configs.yaml`` (atomically); returns the number written."""
    configs = _configs(tasks)
    atomic_write_text(path, yaml.safe_dump({"configs": configs}, allow_unicode=True, sort_keys=False,
                                           default_flow_style=False))
    return len(configs)
