"""Versioned robosr JSON for scene graphs, with strict reading and a JSON Schema.

Document shape (``format`` and ``version`` are required)::

    {"format": "robosr.scene_graph", "version": 1,
     "nodes": [{"id": "red_cube1", "category": "cube", "attributes": {"colour": "red"},
                "state": null, "affordances": {...}, "geometry": {...}}, ...],
     "edges": [["red_cube1", "in", "blue_box"], ...]}

``affordances`` is written only where it differs from the category default of
the vocabulary in use; unknown keys anywhere are rejected with their path.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from robosr.errors import SchemaError, UnknownKeyError, VersionError, WireFormatError
from robosr.schema.graph import AABB, Edge, Geometry, Node, Pose, SceneGraph, make_attributes
from robosr.schema.vocab import DEFAULT_CATEGORIES, Affordances, CategoryVocabulary, Keypoint

FORMAT = "robosr.scene_graph"
VERSION = 1


def _check_keys(
    doc: Any, path: str, required: set[str], optional: frozenset[str] | set[str] = frozenset()
) -> Mapping[str, Any]:
    if not isinstance(doc, Mapping):
        raise SchemaError(f"expected an object, got {type(doc).__name__}", path=path)
    unknown = set(doc) - required - optional
    if unknown:
        raise UnknownKeyError(
            f"unknown key(s) {sorted(unknown)}; allowed: {sorted(required | optional)}", path=path
        )
    missing = required - set(doc)
    if missing:
        raise SchemaError(f"missing required key(s) {sorted(missing)}", path=path)
    return doc


def _vec3(value: Any, path: str) -> tuple[float, float, float]:
    if (
        not isinstance(value, list | tuple)
        or len(value) != 3
        or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
    ):
        raise SchemaError(f"expected [x, y, z] numbers, got {value!r}", path=path)
    return (float(value[0]), float(value[1]), float(value[2]))


def _str(value: Any, path: str) -> str:
    if not isinstance(value, str):
        raise SchemaError(f"expected a string, got {value!r}", path=path)
    return value


# -- writing -------------------------------------------------------------------
def _aff_to_json(a: Affordances) -> dict[str, Any]:
    out: dict[str, Any] = {
        "container": a.container,
        "support": a.support,
        "openable": a.openable,
        "movable": a.movable,
        "capacity": a.capacity,
    }
    if a.keypoints:
        out["keypoints"] = {k.name: list(k.position) for k in a.keypoints}
    return out


def node_to_json(node: Node, categories: CategoryVocabulary = DEFAULT_CATEGORIES) -> dict[str, Any]:
    out: dict[str, Any] = {"id": node.id, "category": node.category}
    if node.attributes:
        out["attributes"] = dict(node.attributes)
    if node.state is not None:
        out["state"] = node.state
    if node.affordances != categories.defaults(node.category):
        out["affordances"] = _aff_to_json(node.affordances)
    if node.geometry is not None:
        geo: dict[str, Any] = {}
        if node.geometry.pose is not None:
            geo["pose"] = {"position": list(node.geometry.pose.position), "yaw": node.geometry.pose.yaw}
        if node.geometry.aabb is not None:
            geo["aabb"] = {"min": list(node.geometry.aabb.min), "max": list(node.geometry.aabb.max)}
        out["geometry"] = geo
    return out


def to_json_dict(graph: SceneGraph, categories: CategoryVocabulary = DEFAULT_CATEGORIES) -> dict[str, Any]:
    return {
        "format": FORMAT,
        "version": VERSION,
        "nodes": [node_to_json(n, categories) for n in graph.nodes],
        "edges": [[e.subject, e.relation, e.object] for e in graph.edges],
    }


def dumps(graph: SceneGraph, *, indent: int | None = None) -> str:
    return json.dumps(to_json_dict(graph), indent=indent, ensure_ascii=False)


# -- reading -------------------------------------------------------------------
def _aff_from_json(doc: Any, path: str) -> Affordances:
    d = _check_keys(doc, path, set(), {"container", "support", "openable", "movable", "capacity", "keypoints"})
    for key in ("container", "support", "openable", "movable"):
        if key in d and not isinstance(d[key], bool):
            raise SchemaError(f"expected true/false, got {d[key]!r}", path=f"{path}.{key}")
    cap = d.get("capacity")
    if cap is not None and (not isinstance(cap, int) or isinstance(cap, bool) or cap < 0):
        raise SchemaError(f"expected a non-negative integer or null, got {cap!r}", path=f"{path}.capacity")
    kps = d.get("keypoints", {})
    if not isinstance(kps, Mapping):
        raise SchemaError("expected an object of name -> [x, y, z]", path=f"{path}.keypoints")
    base = Affordances()
    return Affordances(
        container=d.get("container", base.container),
        support=d.get("support", base.support),
        openable=d.get("openable", base.openable),
        movable=d.get("movable", base.movable),
        capacity=cap,
        keypoints=tuple(Keypoint(k, _vec3(v, f"{path}.keypoints.{k}")) for k, v in kps.items()),
    )


def node_from_json(doc: Any, path: str, categories: CategoryVocabulary = DEFAULT_CATEGORIES) -> Node:
    d = _check_keys(doc, path, {"id", "category"}, {"attributes", "state", "affordances", "geometry"})
    node_id = _str(d["id"], f"{path}.id")
    category = _str(d["category"], f"{path}.category")
    attrs = d.get("attributes", {})
    if not isinstance(attrs, Mapping) or not all(isinstance(v, str) for v in attrs.values()):
        raise SchemaError("expected an object of string values", path=f"{path}.attributes")
    state = d.get("state")
    if state is not None:
        _str(state, f"{path}.state")
    aff = (
        _aff_from_json(d["affordances"], f"{path}.affordances")
        if "affordances" in d
        else categories.defaults(category)
    )
    geometry = None
    if "geometry" in d:
        g = _check_keys(d["geometry"], f"{path}.geometry", set(), {"pose", "aabb"})
        pose = aabb = None
        if "pose" in g:
            p = _check_keys(g["pose"], f"{path}.geometry.pose", {"position"}, {"yaw"})
            yaw = p.get("yaw", 0.0)
            if not isinstance(yaw, int | float) or isinstance(yaw, bool):
                raise SchemaError(f"expected a number, got {yaw!r}", path=f"{path}.geometry.pose.yaw")
            pose = Pose(_vec3(p["position"], f"{path}.geometry.pose.position"), float(yaw))
        if "aabb" in g:
            b = _check_keys(g["aabb"], f"{path}.geometry.aabb", {"min", "max"})
            aabb = AABB(_vec3(b["min"], f"{path}.geometry.aabb.min"), _vec3(b["max"], f"{path}.geometry.aabb.max"))
        geometry = Geometry(pose, aabb)
    return Node(node_id, category, make_attributes(attrs), state, aff, geometry)


def from_json_dict(doc: Any, categories: CategoryVocabulary = DEFAULT_CATEGORIES) -> SceneGraph:
    d = _check_keys(doc, "$", {"format", "version", "nodes", "edges"})
    if d["format"] != FORMAT:
        raise SchemaError(f"expected format {FORMAT!r}, got {d['format']!r}", path="$.format")
    if type(d["version"]) is not int or d["version"] != VERSION:  # True == 1 and 1.0 == 1 are not versions
        raise VersionError(f"unsupported version {d['version']!r}; this robosr reads version {VERSION}", path="$.version")
    if not isinstance(d["nodes"], list):
        raise SchemaError("expected a list", path="$.nodes")
    if not isinstance(d["edges"], list):
        raise SchemaError("expected a list", path="$.edges")
    nodes = tuple(node_from_json(n, f"$.nodes[{i}]", categories) for i, n in enumerate(d["nodes"]))
    edges = []
    for i, e in enumerate(d["edges"]):
        if not isinstance(e, list) or len(e) != 3 or not all(isinstance(x, str) for x in e):
            raise SchemaError(f"expected [subject, relation, object] strings, got {e!r}", path=f"$.edges[{i}]")
        edges.append(Edge(e[0], e[1], e[2]))
    return SceneGraph(nodes, tuple(edges))


def loads(text: str) -> SceneGraph:
    from robosr.textio import parse_json

    return from_json_dict(parse_json(text, "scene graph", SchemaError))


def load_any(path: str | Path) -> SceneGraph:
    """Read a robosr JSON scene graph, or a GSR wire JSON (``{"nodes": [str], "edges": [str]}``)."""
    from robosr.schema.wire import from_wire_doc
    from robosr.textio import load_json

    p = Path(path)
    doc = load_json(p, SchemaError)
    try:
        if isinstance(doc, Mapping) and "format" in doc:
            return from_json_dict(doc)
        return from_wire_doc(doc)
    except (SchemaError, WireFormatError) as exc:  # name the file, keep the precise class
        raise type(exc)(f"{p}: {exc}") from None


_VEC3 = {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}


def json_schema() -> dict[str, Any]:
    """JSON Schema (draft 2020-12) of the robosr scene-graph document."""
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://robosr.dev/schema/scene_graph/v1.json",
        "title": "robosr scene graph",
        "type": "object",
        "additionalProperties": False,
        "required": ["format", "version", "nodes", "edges"],
        "properties": {
            "format": {"const": FORMAT},
            "version": {"const": VERSION},
            "nodes": {"type": "array", "items": {"$ref": "#/$defs/node"}},
            "edges": {
                "type": "array",
                "items": {
                    "type": "array",
                    "prefixItems": [{"type": "string"}, {"type": "string", "pattern": "^[a-z][a-z0-9_]*$"},
                                    {"type": "string"}],
                    "minItems": 3,
                    "maxItems": 3,
                },
            },
        },
        "$defs": {
            "node": {
                "type": "object",
                "additionalProperties": False,
                "required": ["id", "category"],
                "properties": {
                    "id": {"type": "string", "minLength": 1},
                    "category": {"type": "string"},
                    "attributes": {"type": "object", "additionalProperties": {"type": "string"}},
                    "state": {"enum": ["open", "closed", None]},
                    "affordances": {
                        "type": "object",
                        "additionalProperties": False,
                        "properties": {
                            "container": {"type": "boolean"},
                            "support": {"type": "boolean"},
                            "openable": {"type": "boolean"},
                            "movable": {"type": "boolean"},
                            "capacity": {"type": ["integer", "null"], "minimum": 0},
                            "keypoints": {"type": "object", "additionalProperties": _VEC3},
                        },
                    },
                    "geometry": {
                        "type": "object",
                        "additionalProperties": False,
                        "properties": {
                            "pose": {
                                "type": "object",
                                "additionalProperties": False,
                                "required": ["position"],
                                "properties": {"position": _VEC3, "yaw": {"type": "number"}},
                            },
                            "aabb": {
                                "type": "object",
                                "additionalProperties": False,
                                "required": ["min", "max"],
                                "properties": {"min": _VEC3, "max": _VEC3},
                            },
                        },
                    },
                },
            }
        },
    }
