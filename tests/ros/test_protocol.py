"""The topic protocol's payloads (FORMAT.md §6): exact forms and strict reading."""

from __future__ import annotations

import json

import pytest
from hypothesis import given
from hypothesis import strategies as st

from robosr.errors import InfrastructureError, ProtocolError
from robosr.ros import protocol as P


def test_task_cmd_forms() -> None:
    assert P.task_cmd_text(18, "  put the red   cube\n in the box ") == "配置_18: put the red cube in the box"
    assert P.task_cmd_text(None, "open drawer_low") == "task: open drawer_low"
    assert P.parse_task_cmd("配置_18: put the red cube in the box") == (18, "put the red cube in the box")
    assert P.parse_task_cmd("task: open drawer_low") == (None, "open drawer_low")
    with pytest.raises(ProtocolError, match="/task_cmd"):
        P.parse_task_cmd("hello")


@given(st.integers(1, 10**6), st.text(st.characters(blacklist_categories=("Cs",)), min_size=1).filter(str.split))
def test_task_cmd_round_trip(number: int, query: str) -> None:
    assert P.parse_task_cmd(P.task_cmd_text(number, query)) == (number, P.collapse(query))


def test_graph_payload_is_compact_and_ordered() -> None:
    text = P.graph_payload(["table", "red_box"], ["red_box(on)table"], 1234)
    assert text == '{"timestamp":1234,"nodes":["table","red_box"],"edges":["red_box(on)table"]}'
    g = P.parse_graph_payload(text)
    assert g == P.WireGraph(1234, ("table", "red_box"), ("red_box(on)table",))


@pytest.mark.parametrize(("text", "why"), [
    ('{"timestamp": 1, "nodes": [', "not valid JSON"),
    ("[1, 2]", "JSON object"),
    ('{"timestamp": 1, "nodes": [], "edges": [], "extra": 1}', "unknown keys"),
    ('{"nodes": [], "edges": []}', "timestamp"),
    ('{"timestamp": true, "nodes": [], "edges": []}', "timestamp"),
    ('{"timestamp": 1, "nodes": [1], "edges": []}', "'nodes'"),
    ('{"timestamp": 1, "nodes": []}', "'edges'"),
])
def test_malformed_graphs_are_protocol_errors(text: str, why: str) -> None:
    with pytest.raises(ProtocolError, match=why) as info:
        P.parse_graph_payload(text)
    assert isinstance(info.value, InfrastructureError)  # the machinery's fault, never the agent's


def test_agent_over_round_trip() -> None:
    g = P.WireGraph(5, ("table", "red_cube1"), ("red_cube1(on)table",))
    text = P.agent_over_text("Task completed.", g)
    assert "\n\nCurrent Scene Graph: Current scene graph: {" in text
    assert json.loads(text.split("Current scene graph: ", 1)[1]) == g.doc()
    assert P.parse_agent_over(text) == ("Task completed.", g)
    assert P.parse_agent_over("just text") == ("just text", None)


def test_types_and_data() -> None:
    assert P.canonical_type("std_msgs/msg/Bool") == P.canonical_type("std_msgs/Bool") == P.BOOL
    with pytest.raises(ProtocolError):
        P.canonical_type("sensor_msgs/Image")
    assert P.check_data(P.AGENT_TRIGGER, True) is True
    with pytest.raises(ProtocolError, match="Bool"):
        P.check_data(P.AGENT_TRIGGER, "true")
    with pytest.raises(ProtocolError, match="String"):
        P.check_data(P.SCENE_GRAPH, 3)
    assert P.TOPICS[P.SCENE_GRAPH_INIT].depth == 1 and P.TOPICS[P.SCENE_GRAPH].depth == 10
