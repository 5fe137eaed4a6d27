"""Scene-graph representation: typed nodes, relations, wire/JSON/text forms, validation, diffs."""

from robosr.schema.diff import SceneDiff, StateChange, apply_diff, diff
from robosr.schema.graph import AABB, CLOSED, OPEN, Edge, Geometry, Node, Pose, SceneGraph
from robosr.schema.jsonio import dumps, from_json_dict, json_schema, load_any, loads, to_json_dict
from robosr.schema.text import render_compact, render_edges
from robosr.schema.validate import Problem, ProblemCode, ValidationReport, validate
from robosr.schema.vocab import (
    DEFAULT_CATEGORIES,
    DEFAULT_RELATIONS,
    TABLE,
    Affordances,
    CategoryVocabulary,
    Keypoint,
    RelationKind,
    RelationSpec,
    RelationVocabulary,
)
from robosr.schema.wire import from_wire, from_wire_doc, make_node, to_wire, to_wire_json

__all__ = [
    "AABB", "CLOSED", "DEFAULT_CATEGORIES", "DEFAULT_RELATIONS", "OPEN", "TABLE", "Affordances",
    "CategoryVocabulary", "Edge", "Geometry", "Keypoint", "Node", "Pose", "Problem", "ProblemCode",
    "RelationKind", "RelationSpec", "RelationVocabulary", "SceneDiff", "SceneGraph", "StateChange",
    "ValidationReport", "apply_diff", "diff", "dumps", "from_json_dict", "from_wire", "from_wire_doc",
    "json_schema", "load_any", "loads", "make_node", "render_compact", "render_edges", "to_json_dict",
    "to_wire", "to_wire_json", "validate",
]
