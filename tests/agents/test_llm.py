"""The OpenAI-compatible ``llm`` agent against a real local HTTP server speaking chat completions."""

from __future__ import annotations

import json
import socket
import threading
import time
from collections.abc import Callable, Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

import pytest

from robosr.agents.base import AGENTS, build_agent
from robosr.bench.records import EndReason, StepStatus
from robosr.bench.runner import run_episode
from robosr.errors import BackendError, ConfigError
from robosr.planning.search import plan_graph
from robosr.prompts import REFERENCE_SYSTEM, ROBOSR_SYSTEM
from robosr.schema.wire import from_wire
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.tasks.task import Task

SAMPLE = {t.number: t for t in load_gsr_tasks(sample_configs_path())}
Reply = tuple[int, Any, float]  # status, JSON payload (or raw bytes), delay in seconds


def completion(content: str) -> dict[str, Any]:
    return {"id": "x", "object": "chat.completion", "model": "test",
            "choices": [{"index": 0, "message": {"role": "assistant", "content": content}, "finish_reason": "stop"}],
            "usage": {"prompt_tokens": 10, "completion_tokens": 3, "total_tokens": 13}}


class ChatServer:
    """A real HTTP server on 127.0.0.1 (ephemeral port) answering POST /v1/chat/completions."""

    def __init__(self, respond: Callable[[dict[str, Any], int], Reply]) -> None:
        self.respond = respond
        self.requests: list[tuple[str, dict[str, str], dict[str, Any]]] = []
        server = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self) -> None:
                body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
                server.requests.append((self.path, dict(self.headers), body))
                status, payload, delay = server.respond(body, len(server.requests))
                if delay:
                    time.sleep(delay)
                raw = payload if isinstance(payload, bytes) else json.dumps(payload).encode()
                try:
                    self.send_response(status)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(len(raw)))
                    self.end_headers()
                    self.wfile.write(raw)
                except (BrokenPipeError, ConnectionResetError):
                    pass

            def log_message(self, *args: object) -> None:
                pass

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"
        self.thread = threading.Thread(target=self.httpd.serve_forever, kwargs={"poll_interval": 0.02}, daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture
def serve() -> Iterator[Callable[[Callable[[dict[str, Any], int], Reply]], ChatServer]]:
    servers: list[ChatServer] = []

    def start(respond: Callable[[dict[str, Any], int], Reply]) -> ChatServer:
        servers.append(ChatServer(respond))
        return servers[-1]

    yield start
    for s in servers:
        s.close()


def planner_backend(task: Task, *, first: str | None = None) -> Callable[[dict[str, Any], int], Reply]:
    """Reads the scene graph out of the prompt and answers the planner's next command (or END)."""

    def respond(body: dict[str, Any], n: int) -> Reply:
        if first is not None and n == 1:
            return 200, completion(f"Action: {first}"), 0.0
        text = "\n".join(m["content"] for m in body["messages"] if m["role"] == "user")
        if "Current scene graph: " in text:
            doc, _ = json.JSONDecoder().raw_decode(text.split("Current scene graph: ", 1)[1])
            graph = from_wire(doc["nodes"], doc["edges"])
        else:  # robosr prompt: the compact scene is not wire JSON; replay the executed history instead
            graph = task.graph
            for line in text.splitlines():
                if line.startswith("Done: "):
                    from robosr.world.model import apply_command

                    for cmd in line[6:].split("; "):
                        graph = apply_command(graph, cmd).graph
        result = plan_graph(graph, task.goal, initial=task.graph)
        answer = "Action: END" if not result.texts else f"Reasoning: next step of the plan\nAction: {result.texts[0]}"
        return 200, completion(answer), 0.0

    return respond


def test_reference_episode_end_to_end_over_http(serve) -> None:  # type: ignore[no-untyped-def]
    for number in (61, 180):
        task = SAMPLE[number]
        server = serve(planner_backend(task))
        agent = build_agent("llm", base_url=server.url, model="qwen3-8b", api_key_env="ROBOSR_TEST_NO_KEY")
        rec = run_episode(task, agent, mode="reference")
        assert rec.end_reason is EndReason.AGENT_END and rec.official_success and rec.strict_success
        assert rec.agent == "llm" and not rec.privileged
        path, headers, body = server.requests[0]
        assert path == "/v1/chat/completions" and "Authorization" not in headers
        assert body["model"] == "qwen3-8b" and body["temperature"] == 1.0 and body["top_p"] == 0.9
        msgs = body["messages"]
        assert [m["role"] for m in msgs] == ["system", "user", "user"] and msgs[0]["content"] == REFERENCE_SYSTEM
        assert msgs[1]["content"].startswith("Current scene graph: ")
        assert msgs[2]["content"] == f" and user query is {task.instruction}"
        second = server.requests[1][2]["messages"][1]["content"]
        assert second.startswith(f"The previous action '{rec.steps[0].command}' was executed successfully.")
        assert len(server.requests) == len(rec.steps) and agent.usage["total_tokens"] == 13 * len(rec.steps)


def test_retries_with_backoff_after_server_errors(serve) -> None:  # type: ignore[no-untyped-def]
    def flaky(body: dict[str, Any], n: int) -> Reply:
        return (500, {"error": "overloaded"}, 0.0) if n <= 2 else (200, completion("Action: END"), 0.0)

    server = serve(flaky)
    agent = build_agent("llm", base_url=server.url, model="m", backoff=0.05, retries=3)
    t0 = time.perf_counter()
    assert agent.complete([{"role": "user", "content": "hi"}]) == "Action: END"
    assert agent.calls == 3 and len(server.requests) == 3
    assert time.perf_counter() - t0 >= 0.05 + 0.1  # backoff 0.05 s then 0.1 s


def test_gives_up_with_the_status_and_body(serve) -> None:  # type: ignore[no-untyped-def]
    server = serve(lambda body, n: (503, {"error": "still warming up"}, 0.0))
    agent = build_agent("llm", base_url=server.url, model="m", backoff=0.0, retries=2)
    with pytest.raises(BackendError, match=r"HTTP 503 .*still warming up.*gave up after 3 attempts"):
        agent.complete([{"role": "user", "content": "hi"}])
    bad = serve(lambda body, n: (400, {"error": "unknown model 'm'"}, 0.0))
    agent = build_agent("llm", base_url=bad.url, model="m", backoff=0.0, retries=5)
    with pytest.raises(BackendError, match=r"HTTP 400 .*unknown model"):
        agent.complete([{"role": "user", "content": "hi"}])
    assert agent.calls == 1  # client errors are not retried


def test_malformed_responses_are_backend_errors(serve) -> None:  # type: ignore[no-untyped-def]
    server = serve(lambda body, n: (200, b"<html>proxy error</html>", 0.0))
    agent = build_agent("llm", base_url=server.url, model="m")
    with pytest.raises(BackendError, match=r"chat-completions format.*proxy error"):
        agent.complete([{"role": "user", "content": "hi"}])
    server = serve(lambda body, n: (200, {"choices": [{"message": {"content": None}}]}, 0.0))
    with pytest.raises(BackendError, match="expected a string"):
        build_agent("llm", base_url=server.url, model="m").complete([{"role": "user", "content": "hi"}])


def test_timeouts_and_unreachable_endpoints_end_the_episode_as_agent_error(serve) -> None:  # type: ignore[no-untyped-def]
    server = serve(lambda body, n: (200, completion("Action: END"), 1.0))
    agent = build_agent("llm", base_url=server.url, model="m", timeout=0.2, retries=1, backoff=0.0)
    rec = run_episode(SAMPLE[1], agent)
    assert rec.end_reason is EndReason.AGENT_ERROR and rec.steps[0].status is StepStatus.ERROR
    assert "BackendError" in (rec.error or "") and "gave up after 2 attempts" in (rec.error or "")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    agent = build_agent("llm", base_url=f"http://127.0.0.1:{port}/v1", model="m", retries=0)
    with pytest.raises(BackendError, match="cannot reach"):
        agent.complete([{"role": "user", "content": "hi"}])


def test_api_key_from_the_named_environment_variable(serve, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.setenv("ROBOSR_TEST_KEY", "sk-test-123")
    server = serve(lambda body, n: (200, completion("END"), 0.0))
    agent = build_agent("llm", base_url=server.url + "/", model="m", api_key_env="ROBOSR_TEST_KEY", seed=5)
    agent.complete([{"role": "user", "content": "hi"}])
    _, headers, body = server.requests[0]
    assert headers["Authorization"] == "Bearer sk-test-123" and body["seed"] == 5


def test_robosr_prompt_in_feedback_mode_sees_refusals_and_history(serve) -> None:  # type: ignore[no-untyped-def]
    task = SAMPLE[61]  # the lid box is closed: moving a cube in first is refused
    server = serve(planner_backend(task, first="move red_cube1 in blue_lid_box"))
    agent = build_agent("llm", base_url=server.url, model="m", prompt="robosr")
    rec = run_episode(task, agent, mode="feedback")
    assert rec.steps[0].status is StepStatus.REFUSED and rec.official_success
    second = server.requests[1][2]["messages"]
    assert second[0]["content"] == ROBOSR_SYSTEM and "Last command refused: rule 8" in second[1]["content"]
    later = server.requests[3][2]["messages"][1]["content"]
    assert "Done: open blue_lid_box" in later


def test_reference_prompt_passes_refusals_as_an_extra_message(serve) -> None:  # type: ignore[no-untyped-def]
    task = SAMPLE[61]
    server = serve(planner_backend(task, first="move red_cube1 in blue_lid_box"))
    rec = run_episode(task, build_agent("llm", base_url=server.url, model="m"), mode="feedback")
    assert rec.official_success
    msgs = server.requests[1][2]["messages"]
    assert len(msgs) == 4 and msgs[3]["content"].startswith("The previous action 'move red_cube1 in blue_lid_box' "
                                                            "was refused: rule 8")


def test_think_blocks_are_stripped_before_the_command_is_read(serve) -> None:  # type: ignore[no-untyped-def]
    from robosr.agents.base import Observation

    task = SAMPLE[1]
    text = "<think>maybe\nAction: move red_cube1 in red_cube2\n</think>\nAction: move red_cube1 in blue_box"
    server = serve(lambda body, n: (200, completion(text), 0.0))
    obs = Observation(task.id, task.instruction, task.graph, 0, "reference")
    assert build_agent("llm", base_url=server.url, model="m").act(obs) == "\nAction: move red_cube1 in blue_box"
    raw = build_agent("llm", base_url=server.url, model="m", strip_think=False).act(obs)
    assert raw == text
    rec = run_episode(task, build_agent("llm", base_url=server.url, model="m"), max_steps=1)
    assert rec.steps[0].command == "move red_cube1 in blue_box" and rec.end_reason is EndReason.STEP_LIMIT


def test_config_validation() -> None:
    assert "llm" in AGENTS and not AGENTS.get("llm").privileged
    with pytest.raises(ConfigError, match="model"):
        build_agent("llm")
    with pytest.raises(ConfigError, match="prompt"):
        build_agent("llm", model="m", prompt="chatty")
    with pytest.raises(ConfigError, match="base_url"):
        build_agent("llm", model="m", base_url="localhost:8000")
    with pytest.raises(ConfigError, match="retries"):
        build_agent("llm", model="m", retries=-1)


def test_extra_body_reaches_the_server_and_is_validated(serve) -> None:  # type: ignore[no-untyped-def]
    server = serve(lambda body, n: (200, completion("END"), 0.0))
    extra = '{"chat_template_kwargs": {"enable_thinking": false}}'
    build_agent("llm", base_url=server.url, model="m", extra_body=extra).complete([{"role": "user", "content": "x"}])
    assert server.requests[0][2]["chat_template_kwargs"] == {"enable_thinking": False}
    with pytest.raises(ConfigError, match="JSON object"):
        build_agent("llm", model="m", extra_body="[1]")
    with pytest.raises(ConfigError, match="override"):
        build_agent("llm", model="m", extra_body='{"model": "other"}')
