"""The skill action interface: requests from commands, strict reading, the published schema, execution."""

from __future__ import annotations

import json
import time

import jsonschema
import pytest

from robosr.bench.symbolic import SymbolicEnvironment
from robosr.errors import ProtocolError
from robosr.ros.skills import execute_skill, parse_request, parse_result, request_for, result_json, schema_path
from tests.bench.tiny import tiny_task


def _schema() -> dict:
    return json.loads(schema_path().read_text(encoding="utf-8"))


def test_request_from_command_validates_against_the_schema() -> None:
    req = request_for("put red_cube1 into red_box", "r1", boxes={"red_cube1": (1, 2, 30, 40)},
                      masks={"red_cube1": {"size": [4, 4], "counts": [3, 5, 8]}}, keypoints={"red_cube1": (0.1, 0, 0.02)})
    assert (req.primitive, req.object, req.target, req.relation, req.box) == ("move", "red_cube1", "red_box", "in",
                                                                             (1, 2, 30, 40))
    doc = json.loads(req.to_json())
    jsonschema.validate(doc, _schema())
    assert parse_request(req.to_json()) == parse_request(json.dumps(doc))
    assert parse_request(req.to_json()).text() == "move red_cube1 in red_box"
    drawer = request_for("open short_cabinet/drawer_low", "r2")
    assert drawer.part == "short_cabinet/drawer_low" and drawer.text() == "open short_cabinet/drawer_low"
    jsonschema.validate(json.loads(drawer.to_json()), _schema())


@pytest.mark.parametrize(("doc", "why"), [
    ({"primitive": "fly"}, "primitive"),
    ({"extra": 1}, "unknown keys"),
    ({"version": 2}, "version"),
    ({"target": None}, "needs 'target'"),
    ({"box": [1, 2, 3]}, "'box'"),
    ({"request_id": ""}, "request_id"),
])
def test_bad_requests_are_refused_with_the_field(doc: dict, why: str) -> None:
    base = json.loads(request_for("move red_cube1 in red_box", "r1").to_json())
    base.update(doc)
    with pytest.raises(ProtocolError, match=why):
        parse_request(json.dumps(base))
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(base, _schema())


def test_execute_skill_on_the_world_model() -> None:
    env = SymbolicEnvironment("gsr")
    env.reset(tiny_task())
    fired: list[int] = []
    ok = parse_result(execute_skill(env, request_for("move red_cube1 in red_box", "a").to_json(), lambda: fired.append(1)))
    assert ok["success"] and ok["status"] == "executed" and ok["request_id"] == "a" and fired == [1]
    again = parse_result(execute_skill(env, request_for("move red_cube1 in red_box", "b").to_json()))
    assert not again["success"] and again["status"] == "refused" and again["reason"] == "already_there"
    bad = parse_result(execute_skill(env, '{"request_id": "c"}'))
    assert bad["status"] == "invalid_request" and bad["request_id"] == "c"
    for text in (ok, again, bad):
        jsonschema.validate(text, _schema())
    assert "red_cube1(in)red_box" in {str(e) for e in env.observe().edges}
    jsonschema.validate(json.loads(result_json("x", "timeout", "no completion")), _schema())


@pytest.mark.ros
@pytest.mark.timeout(30)
def test_skill_requests_over_rosbridge_reach_the_simulator_node() -> None:
    import threading

    from robosr.ros.rosbridge import RosbridgeClient, RosbridgeServer
    from robosr.ros.sim import SimNode, SimTiming
    from robosr.ros.skills import SkillClient

    task = tiny_task()
    server = RosbridgeServer("127.0.0.1", 0)
    client = RosbridgeClient(server.url)
    client.subscribe("/task_cmd", lambda d: None)  # an agent is there, so the simulator starts the config
    graphs: list[str] = []
    client.subscribe("/scene_graph", graphs.append)
    triggers: list[bool] = []
    client.subscribe("/agent_trigger", triggers.append)
    sim = SimNode(server, [task], timing=SimTiming(rate_hz=20, start_delay=0, episode_timeout=10))
    thread = threading.Thread(target=sim.run, daemon=True)
    thread.start()
    try:
        skills = SkillClient(client)
        time.sleep(0.2)
        ok = skills.request(request_for("move red_cube1 in red_box", "k1"))
        bad = skills.request(request_for("move red_cube1 in red_box", "k2"))
    finally:
        sim.stop()
        thread.join(10)
        client.close()
        server.close()
    assert ok["success"] and ok["request_id"] == "k1"
    assert not bad["success"] and bad["reason"] == "already_there"
    assert triggers == [True]  # the executed request raised the trigger, the refused one did not
    assert any("red_cube1(in)red_box" in g for g in graphs)
