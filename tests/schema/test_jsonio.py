"""Versioned robosr JSON: lossless, strict (unknown keys with their path), and its JSON Schema."""

from __future__ import annotations

import copy
import json
from typing import Any

import jsonschema
import pytest

from robosr.errors import SchemaError, UnknownKeyError, VersionError
from robosr.schema.graph import AABB, Edge, Geometry, Node, Pose, SceneGraph
from robosr.schema.jsonio import dumps, from_json_dict, json_schema, load_any, loads, to_json_dict
from robosr.schema.vocab import Affordances, Keypoint
from robosr.schema.wire import make_node
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from tests.corpus import CORPUS

SAMPLE = load_gsr_tasks(sample_configs_path())
GRAPHS = [t.graph for t in SAMPLE] + [t.graph() for t in CORPUS.values()]


def rich_graph() -> SceneGraph:
    """Every optional field in use: attributes, state, custom affordances with a keypoint, geometry."""
    mug = Node("red_mug1", "mug", (("colour", "red"), ("family", "red_mug")), None,
               Affordances(support=False, keypoints=(Keypoint("handle", (0.05, 0.0, 0.04)),)),
               Geometry(Pose((0.1, -0.2, 0.05), 1.5), AABB((0.0, -0.3, 0.0), (0.2, -0.1, 0.1))))
    return SceneGraph((make_node("table"), make_node("blue_lid_box", "open"), mug),
                      (Edge("red_mug1", "in", "blue_lid_box"), Edge("blue_lid_box", "on", "table")))


@pytest.mark.parametrize("graph", GRAPHS + [rich_graph()])
def test_round_trip(graph: SceneGraph) -> None:
    assert loads(dumps(graph)) == graph
    assert loads(dumps(graph, indent=2)) == graph
    assert from_json_dict(json.loads(json.dumps(to_json_dict(graph)))) == graph


def test_affordances_written_only_when_not_default() -> None:
    doc = to_json_dict(rich_graph())
    assert "affordances" not in doc["nodes"][1]
    assert doc["nodes"][2]["affordances"]["keypoints"] == {"handle": [0.05, 0.0, 0.04]}


def _doc() -> dict[str, Any]:
    return to_json_dict(rich_graph())


@pytest.mark.parametrize(
    ("where", "path"),
    [
        (lambda d: d, "$"),
        (lambda d: d["nodes"][2], "$.nodes[2]"),
        (lambda d: d["nodes"][2]["affordances"], "$.nodes[2].affordances"),
        (lambda d: d["nodes"][2]["geometry"], "$.nodes[2].geometry"),
        (lambda d: d["nodes"][2]["geometry"]["pose"], "$.nodes[2].geometry.pose"),
        (lambda d: d["nodes"][2]["geometry"]["aabb"], "$.nodes[2].geometry.aabb"),
    ],
)
def test_unknown_keys_rejected_at_every_level(where, path: str) -> None:  # type: ignore[no-untyped-def]
    doc = _doc()
    where(doc)["colour_typo"] = 1
    with pytest.raises(UnknownKeyError) as info:
        from_json_dict(doc)
    assert str(info.value).startswith(f"{path}: unknown key(s) ['colour_typo']")
    assert info.value.path == path


@pytest.mark.parametrize("version", [2, 0, "1", True, 1.0, None])
def test_version_errors(version: object) -> None:
    doc = _doc()
    doc["version"] = version
    with pytest.raises(VersionError, match=r"\$\.version: unsupported version"):
        from_json_dict(doc)


@pytest.mark.parametrize(
    ("mutate", "fragment"),
    [
        (lambda d: d.update(format="gsr"), "$.format: expected format 'robosr.scene_graph'"),
        (lambda d: d.pop("edges"), "$: missing required key(s) ['edges']"),
        (lambda d: d.update(nodes={}), "$.nodes: expected a list"),
        (lambda d: d["edges"].append(["a", "on"]), "$.edges[2]: expected [subject, relation, object]"),
        (lambda d: d["nodes"][0].pop("category"), "$.nodes[0]: missing required key(s) ['category']"),
        (lambda d: d["nodes"][0].update(id=7), "$.nodes[0].id: expected a string"),
        (lambda d: d["nodes"][0].update(attributes={"colour": 1}), "$.nodes[0].attributes: expected an object"),
        (lambda d: d["nodes"][2]["affordances"].update(container="yes"), "$.nodes[2].affordances.container"),
        (lambda d: d["nodes"][2]["affordances"].update(capacity=-1), "$.nodes[2].affordances.capacity"),
        (lambda d: d["nodes"][2]["geometry"]["pose"].update(position=[1, 2]), "$.nodes[2].geometry.pose.position"),
        (lambda d: d["nodes"][2]["geometry"]["pose"].update(yaw="north"), "$.nodes[2].geometry.pose.yaw"),
    ],
)
def test_malformed_documents_name_the_field(mutate, fragment: str) -> None:  # type: ignore[no-untyped-def]
    doc = _doc()
    mutate(doc)
    with pytest.raises(SchemaError) as info:
        from_json_dict(doc)
    assert fragment in str(info.value)


def test_loads_rejects_non_json() -> None:
    with pytest.raises(SchemaError, match="not valid JSON"):
        loads("{nodes: ")


def test_load_any_reads_both_forms(tmp_path) -> None:  # type: ignore[no-untyped-def]
    g = SAMPLE[0].graph
    robosr_file = tmp_path / "g.json"
    robosr_file.write_text(dumps(g))
    wire_file = tmp_path / "w.json"
    wire_file.write_text(json.dumps({"nodes": ["table", "red_cube1"], "edges": ["red_cube1(on)table"]}))
    assert load_any(robosr_file) == g
    assert load_any(wire_file).ids == ("table", "red_cube1")
    with pytest.raises(SchemaError, match="file not found"):
        load_any(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text("[1,")
    with pytest.raises(SchemaError, match="is not valid JSON"):
        load_any(tmp_path / "bad.json")


# -- JSON Schema ---------------------------------------------------------------------------
VALIDATOR = jsonschema.Draft202012Validator(json_schema())


def test_schema_is_a_valid_schema() -> None:
    jsonschema.Draft202012Validator.check_schema(json_schema())


@pytest.mark.parametrize("graph", GRAPHS + [rich_graph()])
def test_schema_accepts_real_documents(graph: SceneGraph) -> None:
    VALIDATOR.validate(to_json_dict(graph))


@pytest.mark.parametrize(
    "mutate",
    [
        lambda d: d.update(extra=1),
        lambda d: d.update(version=2),
        lambda d: d.update(format="other"),
        lambda d: d["nodes"][0].update(state="ajar"),
        lambda d: d["nodes"][0].update(colour="red"),
        lambda d: d["nodes"][0].pop("id"),
        lambda d: d["edges"].append(["a", "on"]),
        lambda d: d["edges"].append(["a", "On Top", "b"]),
        lambda d: d["nodes"][2]["geometry"]["pose"].update(position=[0, 0]),
        lambda d: d["nodes"][2]["affordances"].update(capacity=-2),
    ],
)
def test_schema_rejects_bad_documents(mutate) -> None:  # type: ignore[no-untyped-def]
    doc = copy.deepcopy(_doc())
    mutate(doc)
    assert not VALIDATOR.is_valid(doc)
