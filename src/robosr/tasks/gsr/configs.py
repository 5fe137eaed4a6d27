"""Read GSR-bench ``saved_configs.yaml`` into robosr tasks.

Only ``scene_graph``, positions and ``task_query`` are authoritative (FORMAT.md
§1); stale generator fields (``isStacked``, ``placement`` ...) are kept out of
the task.  Suite and level come from the config number.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from robosr.errors import GsrFormatError, InstructionError, WireFormatError
from robosr.schema.graph import Geometry, Pose
from robosr.schema.validate import ProblemCode, validate
from robosr.schema.vocab import COLOURS
from robosr.schema.wire import from_wire
from robosr.tasks.gsr.judge import evaluator_goal, read_instruction
from robosr.tasks.task import Task
from robosr.textio import parse_yaml, read_text

CONFIG_KEYS = {"id", "number", "name", "created", "boxes", "boxes_with_lid", "mugs", "cubes", "libero_assets",
               "scene_graph", "task_query", "suite", "level"}
"""GSR-bench's keys, plus optional ``suite``/``level`` that robosr writes for generated configs numbered
beyond 180 (GSR-bench ignores unknown keys; the number alone decides the cell within 1..180)."""
REQUIRED_KEYS = {"number", "scene_graph", "task_query"}
OBJECT_ARRAYS = ("boxes", "boxes_with_lid", "mugs", "cubes", "libero_assets")

_CELLS = (
    ("SOD", "simple", 1, 15), ("SOD", "general", 16, 30), ("SOD", "complex", 31, 60),
    ("SAS", "simple", 61, 75), ("SAS", "general", 76, 90), ("SAS", "complex", 91, 120),
    ("GCG", "simple", 121, 135), ("GCG", "general", 136, 150), ("GCG", "complex", 151, 180),
)


def cell_of(number: int) -> tuple[str, str]:
    """``(suite, level)`` of a GSR-bench config number (1..180)."""
    for suite, level, lo, hi in _CELLS:
        if lo <= number <= hi:
            return suite, level
    raise GsrFormatError(f"config number {number} is outside 1..180, so it has no suite/level", path="$.number")


def number_range(suite: str, level: str) -> tuple[int, int]:
    for s, lv, lo, hi in _CELLS:
        if s == suite and lv == level:
            return lo, hi
    raise GsrFormatError(f"no GSR cell {suite}/{level}")


@dataclass(frozen=True, slots=True)
class GsrConfig:
    number: int
    task_query: str
    nodes: tuple[str, ...]
    edges: tuple[str, ...]
    raw: Mapping[str, Any]


def _geometry(cfg: Mapping[str, Any], path: str) -> dict[str, Geometry]:
    """Poses of the config's objects, named the way the scene graph names them."""
    out: dict[str, Geometry] = {}
    counters: dict[str, int] = {}

    def pose(obj: Mapping[str, Any], p: str) -> Geometry | None:
        pos = obj.get("position")
        if not isinstance(pos, Mapping):
            return None
        try:
            xyz = (float(pos["x"]), float(pos["y"]), float(pos["z"]))
            yaw = float(obj.get("rotation") or 0.0)
        except (KeyError, TypeError, ValueError, OverflowError):
            raise GsrFormatError("position needs numeric x, y, z", path=f"{p}.position") from None
        if not all(math.isfinite(v) for v in (*xyz, yaw)):
            raise GsrFormatError(f"position and rotation must be finite numbers, got {xyz} and {yaw}",
                                 path=f"{p}.position")
        return Geometry(Pose(xyz, yaw))

    for key, kind in (("boxes", "box"), ("boxes_with_lid", "lid_box"), ("mugs", "mug"), ("cubes", "cube")):
        for i, obj in enumerate(cfg.get(key) or []):
            if not isinstance(obj, Mapping):
                raise GsrFormatError("expected an object", path=f"{path}.{key}[{i}]")
            ci = obj.get("colorIndex")
            if not isinstance(ci, int) or not 0 <= ci < len(COLOURS):
                continue
            colour = COLOURS[ci]
            if kind in ("box", "lid_box"):
                name = f"{colour}_{kind}"
            else:
                counters[f"{colour}_{kind}"] = counters.get(f"{colour}_{kind}", 0) + 1
                name = f"{colour}_{kind}{counters[f'{colour}_{kind}']}"
            g = pose(obj, f"{path}.{key}[{i}]")
            if g is not None:
                out[name] = g
    for i, obj in enumerate(cfg.get("libero_assets") or []):
        if isinstance(obj, Mapping) and isinstance(obj.get("assetId"), str):
            g = pose(obj, f"{path}.libero_assets[{i}]")
            if g is not None:
                out[obj["assetId"]] = g
    return out


def parse_config(cfg: Any, path: str = "$") -> GsrConfig:
    if not isinstance(cfg, Mapping):
        raise GsrFormatError(f"expected a config object, got {type(cfg).__name__}", path=path)
    unknown = set(cfg) - CONFIG_KEYS
    if unknown:
        raise GsrFormatError(f"unknown key(s) {sorted(unknown)}; GSR-bench configs have {sorted(CONFIG_KEYS)}",
                             path=path)
    missing = REQUIRED_KEYS - set(cfg)
    if missing:
        raise GsrFormatError(f"missing key(s) {sorted(missing)}", path=path)
    number = cfg["number"]
    if not isinstance(number, int) or isinstance(number, bool):
        raise GsrFormatError(f"expected an integer, got {number!r}", path=f"{path}.number")
    for key, kinds in (("id", (int, str)), ("name", (str,)), ("created", (str,))):
        value = cfg.get(key)
        if value is not None and (not isinstance(value, kinds) or isinstance(value, bool)):
            want = " or ".join("an integer" if k is int else "a string" for k in kinds)
            raise GsrFormatError(f"expected {want}, got a {type(value).__name__}", path=f"{path}.{key}")
    query = cfg["task_query"]
    if not isinstance(query, str) or not query.strip():
        raise GsrFormatError(f"expected a non-empty string, got {query!r}", path=f"{path}.task_query")
    sg = cfg["scene_graph"]
    if not isinstance(sg, Mapping) or set(sg) - {"nodes", "edges"} or not {"nodes", "edges"} <= set(sg):
        raise GsrFormatError("expected {nodes: [...], edges: [...]}", path=f"{path}.scene_graph")
    for key in ("nodes", "edges"):
        if not isinstance(sg[key], list) or not all(isinstance(x, str) for x in sg[key]):
            raise GsrFormatError("expected a list of strings", path=f"{path}.scene_graph.{key}")
    for key in OBJECT_ARRAYS:
        if key in cfg and cfg[key] is not None and not isinstance(cfg[key], list):
            raise GsrFormatError("expected a list", path=f"{path}.{key}")
    return GsrConfig(number, query, tuple(sg["nodes"]), tuple(sg["edges"]), cfg)


def load_configs(path: str | Path) -> list[GsrConfig]:
    p = Path(path)
    return parse_configs_text(read_text(p, GsrFormatError), str(p))


def parse_configs_text(text: str, source: str = "<string>") -> list[GsrConfig]:
    doc = parse_yaml(text, source, GsrFormatError)
    if not isinstance(doc, Mapping) or set(doc) != {"configs"} or not isinstance(doc["configs"], list):
        raise GsrFormatError(f"{source}: expected a top-level 'configs:' list and nothing else")
    configs = [parse_config(c, f"{source}: configs[{i}]") for i, c in enumerate(doc["configs"])]
    seen: dict[int, int] = {}
    for i, c in enumerate(configs):
        if c.number in seen:
            raise GsrFormatError(f"config number {c.number} appears twice (configs[{seen[c.number]}] and [{i}])",
                                 path=source)
        seen[c.number] = i
    return configs


def config_to_task(cfg: GsrConfig, path: str = "$") -> Task:
    """The robosr task for one config: graph, instruction, cell, official judge and evaluator goal."""
    suite, level = cfg.raw.get("suite"), cfg.raw.get("level")
    if not (1 <= cfg.number <= 180 and suite is None and level is None):
        if suite is None or level is None:
            raise GsrFormatError(f"config number {cfg.number} is outside 1..180, so it has no suite/level "
                                 "(add 'suite' and 'level' keys)", path=f"{path}.number")
        number_range(str(suite), str(level))  # validates the pair
    else:
        suite, level = cell_of(cfg.number)
    try:
        graph = from_wire(cfg.nodes, cfg.edges, geometry=_geometry(cfg.raw, path))
    except WireFormatError as exc:
        raise GsrFormatError(str(exc), path=f"{path}.scene_graph") from None
    report = validate(graph)
    # a container holding more than its capacity is a state the simulator can show (it only refuses to
    # add more): the world model handles it, so it does not stop a benchmark file from loading
    fatal = [p for p in report.problems if p.code is not ProblemCode.OVER_CAPACITY]
    if fatal:
        listed = "; ".join(str(p) for p in fatal[:5])
        more = f" (and {len(fatal) - 5} more)" if len(fatal) > 5 else ""
        raise GsrFormatError(f"invalid scene graph of config {cfg.number}: {listed}{more}",
                             path=f"{path}.scene_graph")
    try:
        spec = read_instruction(cfg.task_query, graph)
    except InstructionError as exc:
        raise GsrFormatError(f"config {cfg.number}: {exc}", path=f"{path}.task_query") from None
    goal = evaluator_goal(spec, graph, cfg.task_query)
    return Task(
        id=f"gsr-{cfg.number}",
        instruction=cfg.task_query,
        graph=graph,
        goal=goal,
        suite=str(suite),
        level=str(level),
        number=cfg.number,
        source="gsr",
        judge=spec,
        family=spec.kind.value,
        meta={"config_id": cfg.raw.get("id"), "name": cfg.raw.get("name")},
    )


def load_gsr_tasks(path: str | Path) -> list[Task]:
    """Every config of a ``saved_configs.yaml`` as a task."""
    configs = load_configs(path)
    if not configs:
        raise GsrFormatError(f"{path}: the 'configs:' list is empty; there are no configs to read")
    return [config_to_task(c, f"{path}: number {c.number}") for c in configs]


def sample_configs_path() -> Path:
    """The bundled 9-config GSR-bench sample (one per suite x level)."""
    return Path(str(resources.files("robosr.tasks.gsr").joinpath("data/saved_configs_sample.yaml")))
