"""The ``model`` agent: reply normalisation, option checks, the OpenAI-compatible backend, no torch at import."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, HTTPServer
from typing import Any

import pytest

from robosr.agents.base import Observation, build_agent
from robosr.agents.model import normalise_reply
from robosr.errors import BackendError, ConfigError
from robosr.prompts import robosr_planning_messages
from robosr.schema.wire import from_wire

GRAPH = from_wire(["table", "blue_box", "red_cube1"], ["blue_box(on)table", "red_cube1(on)table"])


def test_import_does_not_load_torch() -> None:
    code = "import sys, robosr.agents.model; print('torch' in sys.modules, 'transformers' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


@pytest.mark.parametrize(("raw", "want"), [
    ("Action: move red_cube1 in blue_box", "Action: move red_cube1 in blue_box"),
    ("Reasoning: the cube goes in\nAction: move red_cube1 into blue_box\nAction: open x",
     "Reasoning: the cube goes in\nAction: move red_cube1 into blue_box"),
    ("move red_cube1 on table", "Action: move red_cube1 on table"),
    ("Action: END", "Action: END"),
    ("END.", "Action: END"),
    ("I cannot help", "I cannot help"),  # unreadable: passed through for the runner to record
])
def test_normalise_reply(raw: str, want: str) -> None:
    assert normalise_reply(raw) == want


@pytest.mark.parametrize(("options", "match"), [
    ({}, "model_path is required"),
    ({"model_path": "x", "backend": "tgi"}, "backend"),
    ({"backend": "openai"}, "served_model is required"),
    ({"model_path": "x", "max_new_tokens": 0}, "max_new_tokens"),
    ({"model_path": "x", "dtype": "int8"}, "dtype"),
    ({"model_path": "x", "beam": 4}, "no option"),
])
def test_bad_options(options: dict[str, Any], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        build_agent("model", **options)


def test_retries_option_checked() -> None:
    with pytest.raises(ConfigError, match="retries"):
        build_agent("model", backend="openai", served_model="m", retries=-1)


@pytest.fixture
def server() -> Iterator[tuple[str, list[dict[str, Any]]]]:
    """A loopback OpenAI-compatible endpoint that records requests and answers with a fixed reply."""
    seen: list[dict[str, Any]] = []

    class Handler(BaseHTTPRequestHandler):
        def do_POST(self) -> None:
            body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
            seen.append({"path": self.path, **body})
            reply = "<think>maybe Action: open blue_box</think>Reasoning: put it away\nAction: move red_cube1 in blue_box\nAction: END"
            if self.path.endswith("/broken/v1/chat/completions"):
                payload = b'{"error": "overloaded"}'
            else:
                payload = json.dumps({"choices": [{"message": {"role": "assistant", "content": reply}}]}).encode()
            self.send_response(200)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(payload)))
            self.end_headers()
            self.wfile.write(payload)

        def log_message(self, *args: object) -> None:
            pass

    httpd = HTTPServer(("127.0.0.1", 0), Handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{httpd.server_address[1]}", seen
    finally:
        httpd.shutdown()
        httpd.server_close()


def test_openai_backend_sends_the_sft_prompt_and_remembers_history(server: tuple[str, list[dict[str, Any]]]) -> None:
    url, seen = server
    agent = build_agent("model", backend="openai", served_model="robosr", base_url=url + "/v1", max_new_tokens=32)
    agent.reset("put the red cube in the box", GRAPH)
    obs = Observation("t", "put the red cube in the box", GRAPH, 0, "reference")
    assert agent.act(obs) == "Reasoning: put it away\nAction: move red_cube1 in blue_box"
    assert seen[0]["path"] == "/v1/chat/completions" and seen[0]["model"] == "robosr"
    assert seen[0]["messages"] == robosr_planning_messages(GRAPH, "put the red cube in the box")
    assert seen[0]["temperature"] == 0.0 and seen[0]["max_tokens"] == 32
    assert seen[0]["temperature"] == 0.0
    # reference mode shows no history: the agent keeps its own executed commands for the SFT prompt
    obs2 = Observation("t", "put the red cube in the box", GRAPH, 1, "reference", "move red_cube1 in blue_box", True)
    agent.act(obs2)
    assert "Done: move red_cube1 in blue_box" in seen[1]["messages"][1]["content"]
    agent.reset("again", GRAPH)
    agent.act(Observation("t", "again", GRAPH, 0, "reference"))
    assert "Done:" not in seen[2]["messages"][1]["content"]


def test_openai_backend_errors(server: tuple[str, list[dict[str, Any]]]) -> None:
    url, _ = server
    agent = build_agent("model", backend="openai", served_model="m", base_url=url + "/broken/v1")
    with pytest.raises(BackendError, match="chat-completions format"):
        agent.act(Observation("t", "x", GRAPH, 0, "reference"))
    dead = build_agent("model", backend="openai", served_model="m", base_url="http://127.0.0.1:9/v1", timeout_s=2,
                       retries=0)
    with pytest.raises(BackendError, match="cannot reach"):
        dead.act(Observation("t", "x", GRAPH, 0, "reference"))


@pytest.mark.parametrize(("style", "key"), [("structured_outputs", "structured_outputs"),
                                            ("guided_grammar", "guided_grammar")])
def test_openai_backend_sends_the_command_grammar(server: tuple[str, list[dict[str, Any]]], style: str,
                                                  key: str) -> None:
    url, seen = server
    agent = build_agent("model", backend="openai", served_model="m", base_url=url + "/v1", server_grammar=style)
    reply = agent.act(Observation("t", "put the red cube in the box", GRAPH, 0, "reference"))
    assert reply == "Reasoning: put it away\nAction: move red_cube1 in blue_box"
    grammar = seen[0][key]["grammar"] if key == "structured_outputs" else seen[0][key]
    assert '"Action: "' in grammar and '"red_cube1"' in grammar and '"blue_box"' in grammar
    assert style != "guided_grammar" or seen[0]["guided_decoding_backend"] == "guidance"
    assert agent.config.settings()["decoding"] == "constrained"  # type: ignore[attr-defined]


def test_openai_backend_without_server_grammar_is_free(server: tuple[str, list[dict[str, Any]]]) -> None:
    url, seen = server
    agent = build_agent("model", backend="openai", served_model="m", base_url=url + "/v1")
    agent.act(Observation("t", "x", GRAPH, 0, "reference"))
    assert "structured_outputs" not in seen[0] and "guided_grammar" not in seen[0]
    settings = agent.config.settings()  # type: ignore[attr-defined]
    assert settings["decoding"] == "free" and "server_grammar=off" in settings["note"]
    with pytest.raises(ConfigError, match="server_grammar"):
        build_agent("model", backend="openai", served_model="m", server_grammar="xgrammar")
    with pytest.raises(ConfigError, match="reasoning_tokens"):
        build_agent("model", backend="openai", served_model="m", reasoning_tokens=-1)


def test_domain_profile_replies_pass_through_without_the_gsr_grammar(server: tuple[str, list[dict[str, Any]]]) -> None:
    """Under a domain profile the GSR command grammar and reply tidying would cut the domain's commands."""
    url, seen = server
    agent = build_agent("model", backend="openai", served_model="m", base_url=url + "/v1",
                        server_grammar="structured_outputs")
    agent.reset("t", GRAPH)
    reply = agent.act(Observation("t", "t", GRAPH, 0, "feedback", profile="domain:household"))
    assert reply.startswith("Reasoning: put it away\nAction: move red_cube1 in blue_box\nAction: END")
    assert not any(k in seen[0] for k in ("structured_outputs", "guided_grammar"))
