"""The ``llm`` goal parser against the local fake OpenAI server: few-shot prompt, JSON-schema reply,
validation by the goal grammar and grounding."""

from __future__ import annotations

import json
from typing import Any

import pytest

from robosr.agents.goalparse import RefusalReason, build_parser
from robosr.bench.goal_accuracy import goal_accuracy
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from tests.agents.fake_openai import FakeServer, Reply, completion

pytest.importorskip("openai")

TASK = {t.number: t for t in load_gsr_tasks(sample_configs_path())}[1]


def _parse(reply: str, **opts: Any):  # type: ignore[no-untyped-def]
    server = FakeServer(lambda body, i: Reply(body=completion(reply)))
    try:
        p = build_parser("llm", base_url=server.url, model="m", api_key_env="ROBOSR_TEST_NO_KEY", **opts)
        return p.parse(TASK.instruction, TASK.graph), server.requests
    finally:
        server.close()


def test_json_schema_reply_is_parsed_and_grounded() -> None:
    out, reqs = _parse(json.dumps({"goal": "every red cube in blue_box"}))
    assert out.ok and goal_accuracy(out.goal, TASK.goal, TASK.graph).correct
    body = reqs[0][2]
    assert body["response_format"]["type"] == "json_schema"
    msgs = body["messages"]
    assert msgs[0]["role"] == "system" and msgs[-1]["content"].endswith("Goal:")
    assert TASK.instruction in msgs[-1]["content"] and len(msgs) > 3  # few-shot pairs before the question


def test_plain_text_and_bad_replies_are_typed_refusals() -> None:
    out, reqs = _parse("every red cube in blue_box", json_schema=False)
    assert out.ok and "response_format" not in reqs[0][2]
    bad, _ = _parse(json.dumps({"goal": "put the cubes in the box"}))
    assert bad.reason is RefusalReason.SYNTAX and "expected one of" in bad.detail
    ghost, _ = _parse(json.dumps({"goal": "purple_cube9 in blue_box"}))
    assert ghost.reason is RefusalReason.GROUNDING and "purple_cube9" in ghost.detail
