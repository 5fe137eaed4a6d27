"""A fake OpenAI-compatible server on 127.0.0.1 that misbehaves on demand (the endpoint fault suite).

``FakeServer(respond)`` calls ``respond(body, n)`` for the n-th POST and plays the :class:`Reply`
it returns: a status, headers and body, optionally after a hang, trickled byte by byte, as a huge
stream, or cut by a TCP reset.  Every wait is bounded and ends when the server closes, so no test
can hang on it; handler threads are daemons.
"""

from __future__ import annotations

import contextlib
import json
import socket
import struct
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import TYPE_CHECKING, Any

from robosr.planning.search import plan_graph
from robosr.schema.wire import from_wire

if TYPE_CHECKING:
    from robosr.tasks.task import Task


@dataclass
class Reply:
    status: int = 200
    body: Any = None  # dict/list -> JSON; str/bytes as given
    headers: dict[str, str] = field(default_factory=dict)
    content_type: str = "application/json"
    hang: float = 0.0  # seconds of silence before anything is sent
    trickle: float = 0.0  # seconds between single body bytes (headers are sent at once)
    huge: int = 0  # send this many bytes of body in 64 KiB chunks (no Content-Length)
    reset: bool = False  # read the request, then close the connection with a TCP RST


Respond = Callable[[dict[str, Any], int], "Reply"]


def completion(content: Any, usage: tuple[int, int] | None = (10, 3)) -> dict[str, Any]:
    doc: dict[str, Any] = {"id": "x", "object": "chat.completion", "model": "test", "choices": [
        {"index": 0, "message": {"role": "assistant", "content": content}, "finish_reason": "stop"}]}
    if usage is not None:
        doc["usage"] = {"prompt_tokens": usage[0], "completion_tokens": usage[1],
                        "total_tokens": usage[0] + usage[1]}
    return doc


def sse(content: str, usage: tuple[int, int] | None = (10, 3), *, ascii_only: bool = True) -> Reply:
    """``content`` as server-sent events, a few characters per chunk, usage in the last event."""
    events = [{"choices": [{"index": 0, "delta": {"role": "assistant", "content": ""}}]}]
    events += [{"choices": [{"index": 0, "delta": {"content": content[i:i + 4]}}]} for i in range(0, len(content), 4)]
    events.append({"choices": [{"index": 0, "delta": {}, "finish_reason": "stop"}]})
    if usage is not None:
        events.append({"choices": [], "usage": {"prompt_tokens": usage[0], "completion_tokens": usage[1]}})
    raw = b": keep-alive\n\n" + b"".join(b"data: " + json.dumps(e, ensure_ascii=ascii_only).encode() + b"\n\n" for e in events)
    return Reply(body=raw + b"data: [DONE]\n\n", content_type="text/event-stream")


class FakeServer:
    def __init__(self, respond: Callable[[dict[str, Any], int], Reply]) -> None:
        self.respond = respond
        self.requests: list[tuple[str, dict[str, str], dict[str, Any]]] = []
        self.times: list[float] = []
        self.stop = threading.Event()
        self.sent = 0  # body bytes written (huge replies)
        server = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def do_POST(self) -> None:
                body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
                server.requests.append((self.path, dict(self.headers), body))
                server.times.append(time.monotonic())
                with contextlib.suppress(OSError):  # the client hung up (BrokenPipe, ConnectionReset)
                    server.play(self, server.respond(body, len(server.requests)))

            def log_message(self, *args: object) -> None:
                pass

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"
        self.thread = threading.Thread(target=self.httpd.serve_forever, kwargs={"poll_interval": 0.02}, daemon=True)
        self.thread.start()

    def play(self, h: BaseHTTPRequestHandler, r: Reply) -> None:
        if r.hang and self.stop.wait(r.hang):
            return
        if r.reset:
            h.connection.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
            h.connection.close()
            h.close_connection = True
            return
        raw = r.body if isinstance(r.body, bytes) else (
            r.body.encode() if isinstance(r.body, str) else json.dumps(r.body).encode())
        h.send_response(r.status)
        h.send_header("Content-Type", r.content_type)
        for k, v in r.headers.items():
            h.send_header(k, v)
        if r.huge:
            h.send_header("Connection", "close")
            h.end_headers()
            block = (b'{"choices": [{"message": {"content": "' + b"x" * 65536)[:65536]
            while self.sent < r.huge and not self.stop.is_set():
                h.wfile.write(block)
                self.sent += len(block)
            h.close_connection = True
            return
        h.send_header("Content-Length", str(len(raw)))
        h.end_headers()
        if r.trickle:
            for i in range(len(raw)):
                if self.stop.wait(r.trickle):
                    return
                h.wfile.write(raw[i:i + 1])
                h.wfile.flush()
        else:
            h.wfile.write(raw)

    def close(self) -> None:
        self.stop.set()
        self.httpd.shutdown()
        self.httpd.server_close()


def planner_backend(task: Task, *, first: str | None = None, stream: bool = True) -> Respond:
    """Reads the scene graph out of the prompt and answers the planner's next command (or END)."""

    def respond(body: dict[str, Any], n: int) -> Reply:
        if first is not None and n == 1:
            return sse(f"Action: {first}")
        text = "\n".join(m["content"] for m in body["messages"] if m["role"] == "user")
        if "Current scene graph: " in text:
            doc, _ = json.JSONDecoder().raw_decode(text.rsplit("Current scene graph: ", 1)[1])
            graph = from_wire(doc["nodes"], doc["edges"])
        else:  # robosr prompt: replay the executed history
            from robosr.world.model import apply_command

            graph = task.graph
            for line in text.splitlines():
                if line.startswith("Done: "):
                    for cmd in line[6:].split("; "):
                        graph = apply_command(graph, cmd).graph
        result = plan_graph(graph, task.goal, initial=task.graph)
        answer = "Action: END" if not result.texts else f"Reasoning: next step of the plan\nAction: {result.texts[0]}"
        return sse(answer) if stream else Reply(body=completion(answer))

    return respond


def domain_planner_backend(domain: Any, tasks: Any, *, wrong_first: dict[str, str] | None = None,
                           stream: bool = True) -> Respond:
    """A scripted model for declarative-domain episodes: finds the task by the prompt's ``Task:`` line,
    replays its ``Done:`` commands under the domain's rules and answers the A* plan's next command (or
    END); ``wrong_first`` maps an instruction to a command it tries first (to see a refusal round-trip)."""
    from robosr.domains.search import plan

    by_instruction = {t.instruction: t for t in tasks}
    tried: set[str] = set()

    def respond(body: dict[str, Any], n: int) -> Reply:
        text = "\n".join(m["content"] for m in body["messages"] if m["role"] == "user")
        instruction = next(ln[6:] for ln in text.splitlines() if ln.startswith("Task: "))
        task = by_instruction[instruction]
        world = task.world(domain)
        state = world.initial
        for line in text.splitlines():
            if line.startswith("Done: "):
                for cmd in line[6:].split("; "):
                    state = world.apply(state, world.resolve(cmd, state)).state
        wrong = (wrong_first or {}).get(instruction)
        if wrong is not None and instruction not in tried:
            tried.add(instruction)
            answer = f"Action: {wrong}"
        else:
            result = plan(world, task.goal(world), state)
            answer = "Action: END" if not result.actions else \
                f"Reasoning: next step of the plan\nAction: {world.text(result.actions[0])}"
        return sse(answer) if stream else Reply(body=completion(answer))

    return respond
