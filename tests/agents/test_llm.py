"""The OpenAI-compatible ``llm`` agent through the official client, against a real local fake server:
the protocol, sampling presets, feedback, and the endpoint fault suite (issue 10)."""

from __future__ import annotations

import functools
import json
import socket
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosr.agents.base import AGENTS, Observation, build_agent
from robosr.agents.endpoint import TokenUsage
from robosr.bench.records import EndReason, StepStatus
from robosr.bench.runner import run_episode
from robosr.errors import ConfigError, EndpointConfigError, InfrastructureError
from robosr.prompts import REFERENCE_SYSTEM, ROBOSR_SYSTEM
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from tests.agents.fake_openai import FakeServer, Reply, completion, planner_backend, sse

pytest.importorskip("openai")

SAMPLE = {t.number: t for t in load_gsr_tasks(sample_configs_path())}
HI = [{"role": "user", "content": "hi"}]
Respond = Callable[[dict[str, Any], int], Reply]


@pytest.fixture
def serve() -> Iterator[Callable[[Respond], FakeServer]]:
    servers: list[FakeServer] = []

    def start(respond: Respond) -> FakeServer:
        servers.append(FakeServer(respond))
        return servers[-1]

    yield start
    for s in servers:
        s.close()


def llm(server: FakeServer, **options: Any) -> Any:
    return build_agent("llm", base_url=server.url, model=options.pop("model", "m"),
                       api_key_env=options.pop("api_key_env", "ROBOSR_TEST_NO_KEY"), **options)


# -- protocol --------------------------------------------------------------------------------
@pytest.mark.parametrize("stream", [True, False])
def test_reference_episode_end_to_end_with_the_gsr_preset(serve, stream: bool) -> None:  # type: ignore[no-untyped-def]
    task = SAMPLE[61]
    server = serve(planner_backend(task, stream=stream))
    agent = llm(server, model="qwen3-8b", stream=stream)
    rec = run_episode(task, agent, mode="reference")
    assert rec.end_reason is EndReason.AGENT_END and rec.official_success and rec.strict_success
    path, headers, body = server.requests[0]
    assert path == "/v1/chat/completions" and "authorization" not in {k.lower() for k in headers}
    assert body["model"] == "qwen3-8b" and (body["temperature"], body["top_p"], body["top_k"]) == (1.0, 0.9, 5)
    assert body["max_tokens"] == 2048 and body["chat_template_kwargs"] == {"enable_thinking": False}
    assert body.get("stream", False) is stream
    msgs = body["messages"]
    assert [m["role"] for m in msgs] == ["system", "user", "user"] and msgs[0]["content"] == REFERENCE_SYSTEM
    assert msgs[2]["content"] == f" and user query is {task.instruction}"
    second = server.requests[1][2]["messages"][1]["content"]
    assert second.startswith(f"The previous action '{rec.steps[0].command}' was executed successfully.")
    turns = len(rec.steps)
    assert len(server.requests) == turns == agent.calls
    assert agent.last_usage == TokenUsage(10, 3) and agent.usage == TokenUsage(10 * turns, 3 * turns)


def test_local_preset_overrides_and_label(serve) -> None:  # type: ignore[no-untyped-def]
    server = serve(lambda body, n: sse("Action: END", usage=None))
    agent = llm(server, sampling="local", max_tokens=32)
    assert agent.complete(HI) == "Action: END" and agent.last_usage is None
    body = server.requests[0][2]
    assert body["temperature"] == 0.0 and body["max_tokens"] == 32
    assert "top_k" not in body and "top_p" not in body and "chat_template_kwargs" not in body
    cfg = agent.config
    assert cfg.label() == "m (reference, local+max_tokens=32)"
    assert cfg.settings()["paper_comparable"] is False
    assert AGENTS.get("llm")(model="m").settings()["paper_comparable"] is True


def test_api_key_header_and_seed(serve, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.setenv("ROBOSR_TEST_KEY", "sk-test-1234567890abcdef")
    server = serve(lambda body, n: sse("END"))
    llm(server, api_key_env="ROBOSR_TEST_KEY", seed=5).complete(HI)
    _, headers, body = server.requests[0]
    assert {k.lower(): v for k, v in headers.items()}["authorization"] == "Bearer sk-test-1234567890abcdef" and body["seed"] == 5


def test_feedback_shows_the_refused_reply_and_the_reason(serve) -> None:  # type: ignore[no-untyped-def]
    task = SAMPLE[61]  # the lid box is closed: moving a cube in first is refused
    server = serve(planner_backend(task, first="move red_cube1 in blue_lid_box"))
    rec = run_episode(task, llm(server), mode="feedback")
    assert rec.steps[0].status is StepStatus.REFUSED and rec.official_success
    msgs = server.requests[1][2]["messages"]
    assert [m["role"] for m in msgs] == ["system", "user", "user", "assistant", "user"]
    assert msgs[3]["content"] == "Action: move red_cube1 in blue_lid_box"
    last = msgs[4]["content"]
    assert last.startswith("The command 'move red_cube1 in blue_lid_box' was not executed: rule 8")
    assert not last.rstrip().endswith(("END", "END'", "END'."))


def test_an_unreadable_reply_is_shown_back_without_ending_on_a_quotable_end(serve) -> None:  # type: ignore[no-untyped-def]
    task = SAMPLE[1]
    server = serve(lambda body, n: sse("I would move the cube") if n == 1 else sse("Action: END"))
    rec = run_episode(task, llm(server), mode="feedback")
    assert rec.steps[0].status is StepStatus.UNPARSEABLE and rec.end_reason is EndReason.AGENT_END
    msgs = server.requests[1][2]["messages"]
    assert msgs[3] == {"role": "assistant", "content": "I would move the cube"}
    assert msgs[4]["content"].startswith("Your previous reply was not executed: ")
    assert msgs[4]["content"].splitlines()[-1] == "Reply with the next step as one line 'Action: <command>'."


def test_robosr_prompt_in_feedback_mode_sees_refusals_and_history(serve) -> None:  # type: ignore[no-untyped-def]
    task = SAMPLE[61]
    server = serve(planner_backend(task, first="move red_cube1 in blue_lid_box"))
    rec = run_episode(task, llm(server, prompt="robosr"), mode="feedback")
    assert rec.steps[0].status is StepStatus.REFUSED and rec.official_success
    second = server.requests[1][2]["messages"]
    assert second[0]["content"] == ROBOSR_SYSTEM and [m["role"] for m in second] == [
        "system", "user", "assistant", "user"]
    assert second[2]["content"] == "Action: move red_cube1 in blue_lid_box"
    assert second[3]["content"].startswith("The command 'move red_cube1 in blue_lid_box' was not executed: rule 8")
    # without the refused reply at hand (a fresh agent), the compact format's own line carries the reason
    fresh = llm(server, prompt="robosr").messages(Observation(
        task.id, task.instruction, task.graph, 0, "feedback", "move red_cube1 in blue_lid_box", False, "rule 8: x"))
    assert len(fresh) == 2 and "Last command refused: rule 8: x" in fresh[1]["content"]
    assert "Done: open blue_lid_box" in server.requests[3][2]["messages"][1]["content"]


def test_few_shot_examples_from_a_file(serve, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    shots = tmp_path / "shots.json"
    shots.write_text(json.dumps([{"user": "put a in b", "assistant": "Action: move a in b"}]))
    server = serve(lambda body, n: sse("Action: END"))
    agent = llm(server, few_shot=str(shots))
    task = SAMPLE[1]
    agent.act(Observation(task.id, task.instruction, task.graph, 0, "reference"))
    msgs = server.requests[0][2]["messages"]
    assert [m["role"] for m in msgs] == ["system", "user", "assistant", "user", "user"]
    assert msgs[2]["content"] == "Action: move a in b"
    assert agent.config.settings()["few_shot"]["examples"] == 1
    for bad, why in (("[]", "list of 1"), ('[{"user": "x"}]', "exactly"), ("{", "not valid JSON")):
        shots.write_text(bad)
        with pytest.raises(ConfigError, match=why):
            llm(server, few_shot=str(shots))
    with pytest.raises(ConfigError, match="no file"):
        llm(server, few_shot=str(tmp_path / "missing.json"))


def test_think_blocks_are_stripped_before_the_command_is_read(serve) -> None:  # type: ignore[no-untyped-def]
    task = SAMPLE[1]
    text = "<think>maybe\nAction: move red_cube1 in red_cube2\n</think>\nAction: move red_cube1 in blue_box"
    server = serve(lambda body, n: sse(text))
    obs = Observation(task.id, task.instruction, task.graph, 0, "reference")
    assert llm(server).act(obs) == "\nAction: move red_cube1 in blue_box"
    assert llm(server, strip_think=False).act(obs) == text


def test_config_validation(tmp_path: Path) -> None:
    assert "llm" in AGENTS and not AGENTS.get("llm").privileged
    for opts, why in (({}, "model"), ({"model": "m", "prompt": "chatty"}, "prompt"),
                      ({"model": "m", "base_url": "localhost:8000"}, "base_url"),
                      ({"model": "m", "retries": -1}, "retries"), ({"model": "m", "deadline": 0.0}, "deadline"),
                      ({"model": "m", "sampling": "hot"}, "sampling must be one of"),
                      ({"model": "m", "temperature": 3.0}, "temperature"), ({"model": "m", "top_k": 0}, "top_k"),
                      ({"model": "m", "extra_body": "[1]"}, "JSON object"),
                      ({"model": "m", "extra_body": '{"stream": false}'}, "override")):
        with pytest.raises(ConfigError, match=why):
            build_agent("llm", **opts)


def test_a_missing_openai_package_is_a_clear_error(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    import sys

    monkeypatch.setitem(sys.modules, "openai", None)
    with pytest.raises(ConfigError, match=r"pip install 'robosr\[llm\]'"):
        build_agent("llm", model="m")


# -- endpoint fault suite --------------------------------------------------------------------
def test_500_is_retried_then_succeeds(serve) -> None:  # type: ignore[no-untyped-def]
    server = serve(lambda body, n: Reply(500, {"error": "overloaded"}) if n <= 2 else sse("Action: END"))
    agent = llm(server, retries=3)
    assert agent.complete(HI) == "Action: END" and agent.calls == 3 and len(server.requests) == 3


def test_429_honours_retry_after(serve) -> None:  # type: ignore[no-untyped-def]
    server = serve(lambda body, n: Reply(429, {"error": {"message": "slow down"}}, {"Retry-After": "0.6"})
                   if n == 1 else sse("Action: END"))
    assert llm(server, retries=2).complete(HI) == "Action: END"
    assert server.times[1] - server.times[0] >= 0.55  # the client's own backoff would be <= 0.5 s


def test_a_retry_after_past_the_deadline_is_not_waited_for(serve) -> None:  # type: ignore[no-untyped-def]
    server = serve(lambda body, n: Reply(429, {"error": "later"}, {"Retry-After": "30"}))
    t0 = time.monotonic()
    with pytest.raises(InfrastructureError, match=r"HTTP 429.*in 30 s \(retry-after\).*1 s deadline"):
        llm(server, retries=3, deadline=1.0).complete(HI)
    assert time.monotonic() - t0 < 1.0 and len(server.requests) == 1


def test_5xx_and_429_after_retries_are_infrastructure(serve) -> None:  # type: ignore[no-untyped-def]
    server = serve(lambda body, n: Reply(503, {"error": "still warming up"}, {"Retry-After": "0.01"}))
    agent = llm(server, retries=2)
    with pytest.raises(InfrastructureError, match=r"HTTP 503 .*still warming up.*gave up after 3 attempts"):
        agent.complete(HI)
    assert agent.calls == 3
    server = serve(lambda body, n: Reply(429, {"error": "quota"}, {"Retry-After": "0.01"}))
    with pytest.raises(InfrastructureError, match="HTTP 429"):
        llm(server, retries=1).complete(HI)


@pytest.mark.parametrize(("status", "hint"), [(400, "rejected"), (401, "API key"), (403, "may not use"),
                                              (404, "base_url")])
def test_client_errors_stop_the_run_at_once(serve, status: int, hint: str) -> None:  # type: ignore[no-untyped-def]
    server = serve(lambda body, n: Reply(status, {"error": {"message": f"nope {status}"}}))
    agent = llm(server, retries=5)
    with pytest.raises(EndpointConfigError, match=rf"HTTP {status} .*nope {status}.*{hint}"):
        agent.complete(HI)
    assert agent.calls == 1
    with pytest.raises(EndpointConfigError):  # out of the episode, not into a record
        run_episode(SAMPLE[1], agent)


def test_hang_is_bounded_by_the_timeout(serve) -> None:  # type: ignore[no-untyped-def]
    server = serve(lambda body, n: Reply(hang=30.0))
    t0 = time.monotonic()
    with pytest.raises(InfrastructureError, match=r"sent nothing for 0.3 s.*gave up after 2 attempts"):
        llm(server, timeout=0.3, retries=1).complete(HI)
    assert time.monotonic() - t0 < 3.0


def test_trickle_is_cut_by_the_wall_clock_deadline(serve) -> None:  # type: ignore[no-untyped-def]
    server = serve(lambda body, n: Reply(body=completion("Action: END"), trickle=0.02))
    t0 = time.monotonic()
    with pytest.raises(InfrastructureError, match=r"within the 0.5 s deadline"):
        llm(server, timeout=5.0, deadline=0.5).complete(HI)
    assert time.monotonic() - t0 < 2.0  # the per-chunk timeout (5 s) never fires on a trickle


def test_connection_reset_is_infrastructure(serve) -> None:  # type: ignore[no-untyped-def]
    server = serve(lambda body, n: Reply(reset=True))
    with pytest.raises(InfrastructureError, match="cannot reach"):
        llm(server, retries=1).complete(HI)
    assert len(server.requests) == 2
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    dead = build_agent("llm", base_url=f"http://127.0.0.1:{port}/v1", model="m", retries=0)
    with pytest.raises(InfrastructureError, match="cannot reach"):
        dead.complete(HI)


@pytest.mark.parametrize("body", [b"<html>proxy error</html>", b'{"choices": []}', b"data: {not json}\n\n",
                                  b'{"object": "list"}'])
def test_garbage_is_infrastructure(serve, body: bytes) -> None:  # type: ignore[no-untyped-def]
    server = serve(lambda b, n: Reply(body=body, content_type="text/html"))
    with pytest.raises(InfrastructureError, match="chat-completions format"):
        llm(server).complete(HI)


def test_binary_reply_is_a_clear_error(serve) -> None:  # type: ignore[no-untyped-def]
    server = serve(lambda b, n: Reply(body=b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe", content_type="image/png"))
    with pytest.raises(InfrastructureError, match=r"not UTF-8 text \(binary reply starting b'\\x89PNG"):
        llm(server).complete(HI)


def test_huge_reply_is_capped_and_not_stored(serve) -> None:  # type: ignore[no-untyped-def]
    server = serve(lambda b, n: Reply(huge=30_000_000))
    agent = llm(server, max_reply_bytes=1_000_000)
    t0 = time.monotonic()
    rec = run_episode(SAMPLE[1], agent)
    assert time.monotonic() - t0 < 5.0 and server.sent < 30_000_000
    assert rec.end_reason is EndReason.INFRASTRUCTURE and "more than 1000000 bytes" in (rec.error or "")
    assert len(rec.error or "") < 500 and rec.steps[-1].reply == "" and len(rec.steps[-1].message) < 500


def test_mid_stream_error_event_is_infrastructure(serve) -> None:  # type: ignore[no-untyped-def]
    raw = b'data: {"choices": [{"delta": {"content": "Act"}}]}\n\ndata: {"error": {"message": "engine died"}}\n\n'
    server = serve(lambda b, n: Reply(body=raw, content_type="text/event-stream"))
    with pytest.raises(InfrastructureError, match=r"mid-stream.*engine died"):
        llm(server).complete(HI)


def test_unusable_content_is_the_agents_failure(serve) -> None:  # type: ignore[no-untyped-def]
    server = serve(lambda b, n: Reply(body=completion(None)))
    rec = run_episode(SAMPLE[1], llm(server))
    assert rec.end_reason is EndReason.UNPARSEABLE and rec.steps[0].reply == "" and rec.error is None


def test_an_endpoint_down_leaves_the_episode_unfinished(serve) -> None:  # type: ignore[no-untyped-def]
    server = serve(lambda b, n: Reply(502, "bad gateway", content_type="text/plain"))
    rec = run_episode(SAMPLE[1], llm(server, retries=0))
    assert rec.end_reason is EndReason.INFRASTRUCTURE and rec.steps[-1].status is StepStatus.ERROR
    assert "InfrastructureError: HTTP 502" in (rec.error or "")


def test_an_echoed_api_key_is_redacted_from_errors(serve, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.setenv("ROBOSR_TEST_KEY", "plainsecretvalue42")

    def echo(body: dict[str, Any], n: int) -> Reply:
        _, headers, _ = server.requests[-1]
        return Reply(500, {"error": "bad", "request_headers": headers})

    server = serve(echo)
    agent = llm(server, api_key_env="ROBOSR_TEST_KEY", retries=0)
    with pytest.raises(InfrastructureError) as info:
        agent.complete(HI)
    assert "HTTP 500" in str(info.value) and "plainsecretvalue42" not in str(info.value)
    rec = run_episode(SAMPLE[1], agent)
    assert "plainsecretvalue42" not in json.dumps([rec.error, rec.steps[-1].message])


@functools.cache
def offline_endpoint() -> Any:
    """An endpoint object for the parser tests (building the client is the slow part; no request is made)."""
    from robosr.agents.endpoint import Endpoint

    return Endpoint("http://127.0.0.1:9/v1", api_key="", timeout=1.0, deadline=1.0, retries=0, max_bytes=10_000)


@settings(max_examples=100, deadline=None)
@given(content=st.text(max_size=200), with_usage=st.booleans(), ascii_only=st.booleans())
def test_event_streams_and_json_replies_give_back_the_content(content: str, with_usage: bool,
                                                              ascii_only: bool) -> None:
    ep = offline_endpoint()
    usage = (5, 2) if with_usage else None
    raw = sse(content, usage=usage, ascii_only=ascii_only).body
    expected_usage = TokenUsage(5, 2) if with_usage else None
    assert ep._parse(raw, "text/event-stream") == (content, expected_usage)
    doc = json.dumps(completion(content, usage=usage), ensure_ascii=ascii_only).encode()
    assert ep._parse(doc, "application/json") == (content, expected_usage)
    assert ep._parse(sse(content + "\u2028\x85", usage=usage, ascii_only=False).body, "text/event-stream")[0] == (
        content + "\u2028\x85")


JSONISH = st.recursive(st.none() | st.booleans() | st.integers() | st.text(max_size=20),
                       lambda kids: st.lists(kids, max_size=3) | st.dictionaries(
                           st.sampled_from(["choices", "message", "content", "delta", "usage", "error", "x"]), kids,
                           max_size=3), max_leaves=12)


@settings(max_examples=200, deadline=None)
@given(raw=st.one_of(st.binary(max_size=200), JSONISH.map(lambda d: json.dumps(d).encode()),
                     JSONISH.map(lambda d: b"data: " + json.dumps(d).encode() + b"\n\n")),
       ctype=st.sampled_from(["application/json", "text/event-stream", "text/html", ""]))
def test_any_body_is_a_reply_or_an_infrastructure_error(raw: bytes, ctype: str) -> None:
    ep = offline_endpoint()
    try:
        text, usage = ep._parse(raw, ctype)
    except InfrastructureError as exc:
        assert len(str(exc)) < 600
    else:
        assert isinstance(text, str) and (usage is None or isinstance(usage, TokenUsage))


def test_deeply_nested_json_is_an_infrastructure_error() -> None:
    ep = offline_endpoint()
    deep = b"[" * 100_000 + b"]" * 100_000
    for ctype, body in (("application/json", deep), ("text/event-stream", b"data: " + deep + b"\n\n")):
        with pytest.raises(InfrastructureError, match="chat-completions format"):
            ep._parse(body, ctype)
