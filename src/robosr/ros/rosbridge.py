"""rosbridge v2 JSON protocol over WebSocket, both roles, no ROS install needed.

* :class:`RosbridgeServer` — robosr *is* the bridge: a topic broker on
  ``ws://127.0.0.1:9090`` that roslibjs (GSR-bench's browser simulator),
  roslibpy or a :class:`RosbridgeClient` connect to.  It implements the ops
  clients use (``advertise``/``unadvertise``, ``publish``, ``subscribe``/
  ``unsubscribe``, ``call_service`` for ``/rosapi/subscribers`` and
  ``/rosapi/topics``), and the local node publishes/subscribes in-process.
  Every publish reaches every subscriber, the publisher's own included (as
  through ROS); a bad frame gets a ``status`` error back and is dropped.
* :class:`RosbridgeClient` — robosr is a client of an existing rosbridge
  server (``rosbridge_server`` in a ROS 2 install, or a robosr server).

Both use the ``websockets`` package's threaded API: one thread per connection,
callbacks on it.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import threading
import time
from collections import defaultdict
from typing import Any

from robosr.errors import ConfigError, TransportError
from robosr.ros.protocol import TOPICS, canonical_type
from robosr.ros.transport import Callback


def _websockets() -> Any:
    try:
        import websockets.sync.client
        import websockets.sync.server
    except ModuleNotFoundError as exc:  # pragma: no cover - depends on the install
        raise ConfigError("the rosbridge transport needs the 'websockets' package: pip install 'robosr[ros]'") from exc
    return websockets


def _host_port(url: str) -> tuple[str, int]:
    rest = url.split("://", 1)[-1].split("/", 1)[0]
    host, _, port = rest.rpartition(":")
    if not host or not port.isdigit():
        raise ConfigError(f"rosbridge url {url!r} must look like ws://HOST:PORT")
    return host.strip("[]"), int(port)


def _type_of(topic: str) -> str:
    spec = TOPICS.get(topic)
    return spec.type if spec else "std_msgs/String"


class _Peer:
    """One client connection of the server, with a send lock (sends come from several threads)."""

    __slots__ = ("conn", "lock", "name", "subs")

    def __init__(self, conn: Any, name: str) -> None:
        self.conn = conn
        self.name = name
        self.lock = threading.Lock()
        self.subs: dict[str, set[str]] = defaultdict(set)  # topic -> subscription ids

    def send(self, doc: dict[str, Any]) -> None:
        text = json.dumps(doc, ensure_ascii=False)
        with self.lock, contextlib.suppress(Exception):  # peer gone: its handler thread cleans up
            self.conn.send(text)


class RosbridgeServer:
    """A rosbridge v2 server that is also the local node's transport."""

    name = "rosbridge"

    def __init__(self, host: str = "127.0.0.1", port: int = 9090) -> None:
        ws = _websockets()
        self._lock = threading.Lock()
        self._peers: list[_Peer] = []
        self._local: dict[str, list[Callback]] = defaultdict(list)
        self._advertised: dict[str, str] = {}
        self._ids = itertools.count(1)
        self._closed = False
        try:
            self._server = ws.sync.server.serve(self._handle, host, port, max_size=16 * 2**20,
                                                ping_interval=None)
        except OSError as exc:
            raise TransportError(f"cannot serve rosbridge on {host}:{port}: {exc.strerror or exc}") from exc
        self.host = host
        self.port = int(self._server.socket.getsockname()[1])
        self._thread = threading.Thread(target=self._server.serve_forever, name="rosbridge-server", daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    @property
    def failure(self) -> str | None:
        return "rosbridge server closed" if self._closed else None

    @property
    def peers(self) -> int:
        with self._lock:
            return len(self._peers)

    # -- local node side -------------------------------------------------------------------
    def advertise(self, topic: str) -> None:
        self._advertised.setdefault(topic, _type_of(topic))

    def publish(self, topic: str, data: Any) -> None:
        self._advertised.setdefault(topic, _type_of(topic))
        self._deliver(topic, {"data": data})

    def subscribe(self, topic: str, callback: Callback) -> None:
        with self._lock:
            self._local[topic].append(callback)

    def subscribers(self, topic: str) -> int:
        with self._lock:
            return len(self._local.get(topic, ())) + sum(1 for p in self._peers if p.subs.get(topic))

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        with self._lock:
            peers = list(self._peers)
        for p in peers:
            with contextlib.suppress(Exception):
                p.conn.close()
        self._server.shutdown()
        self._thread.join(timeout=5)

    # -- broker ----------------------------------------------------------------------------
    def _deliver(self, topic: str, msg: Any) -> None:
        with self._lock:
            local = list(self._local.get(topic, ()))
            targets = [p for p in self._peers if p.subs.get(topic)]
        for cb in local:
            cb(msg.get("data") if isinstance(msg, dict) else None)
        for p in targets:
            p.send({"op": "publish", "topic": topic, "msg": msg})

    def _handle(self, conn: Any) -> None:
        peer = _Peer(conn, f"/rosbridge_client_{next(self._ids)}")
        with self._lock:
            self._peers.append(peer)
        try:
            for frame in conn:
                self._frame(peer, frame)
        except Exception:  # connection dropped
            pass
        finally:
            with self._lock:
                if peer in self._peers:
                    self._peers.remove(peer)

    def _status(self, peer: _Peer, level: str, text: str, op_id: Any = None) -> None:
        doc: dict[str, Any] = {"op": "status", "level": level, "msg": text}
        if op_id is not None:
            doc["id"] = op_id
        peer.send(doc)

    def _frame(self, peer: _Peer, frame: Any) -> None:
        if isinstance(frame, bytes):
            self._status(peer, "error", "binary frames are not supported (use JSON text frames)")
            return
        try:
            doc = json.loads(frame)
        except json.JSONDecodeError as exc:
            self._status(peer, "error", f"frame is not valid JSON: {exc.msg}")
            return
        if not isinstance(doc, dict) or not isinstance(doc.get("op"), str):
            self._status(peer, "error", "frame must be a JSON object with an 'op' string")
            return
        op, op_id = doc["op"], doc.get("id")
        raw_topic = doc.get("topic")
        topic = raw_topic if isinstance(raw_topic, str) else ""
        if op in ("advertise", "subscribe", "publish", "unsubscribe", "unadvertise") and not topic:
            self._status(peer, "error", f"{op}: 'topic' must be a string", op_id)
            return
        if op == "advertise":
            if not self._type_ok(peer, doc.get("type"), topic, op_id):
                return
            self._advertised.setdefault(topic, doc["type"])
        elif op == "subscribe":
            if doc.get("type") is not None and not self._type_ok(peer, doc.get("type"), topic, op_id):
                return
            with self._lock:
                peer.subs[topic].add(str(op_id))
        elif op == "unsubscribe":
            with self._lock:
                ids = peer.subs.get(topic, set())
                if op_id is None:
                    ids.clear()
                else:
                    ids.discard(str(op_id))
                if not ids:
                    peer.subs.pop(topic, None)
        elif op == "publish":
            msg = doc.get("msg")
            if not isinstance(msg, dict):
                self._status(peer, "error", f"publish on {topic}: 'msg' must be an object", op_id)
                return
            self._deliver(topic, msg)
        elif op == "unadvertise":
            pass
        elif op == "call_service":
            self._service(peer, doc)
        else:
            self._status(peer, "warning", f"op {op!r} is not supported by robosr's rosbridge server", op_id)

    def _type_ok(self, peer: _Peer, typ: Any, topic: str, op_id: Any) -> bool:
        """Protocol topics must carry their std_msgs type; other topics are brokered whatever they carry."""
        if topic not in TOPICS:
            if isinstance(typ, str) and typ:
                return True
            self._status(peer, "error", f"topic {topic}: 'type' must be a message type name, got {typ!r}", op_id)
            return False
        try:
            got = canonical_type(typ) if isinstance(typ, str) else None
        except Exception:
            got = None
        want = TOPICS[topic].type
        if got != want:
            self._status(peer, "error", f"topic {topic} has type {want}, got {typ!r}", op_id)
            return False
        return True

    def _service(self, peer: _Peer, doc: dict[str, Any]) -> None:
        service, args = doc.get("service"), doc.get("args") or {}
        topic = str(args.get("topic")) if isinstance(args, dict) else ""
        reply: dict[str, Any] = {"op": "service_response", "service": service, "result": True}
        if doc.get("id") is not None:
            reply["id"] = doc["id"]
        if service == "/rosapi/subscribers" and isinstance(args, dict):
            with self._lock:
                names = [p.name for p in self._peers if p.subs.get(topic)]
                names += ["/robosr_local"] * (1 if self._local.get(topic) else 0)
            reply["values"] = {"subscribers": names}
        elif service == "/rosapi/topics":
            topics = sorted(set(self._advertised) | set(self._local))
            reply["values"] = {"topics": topics, "types": [self._advertised.get(t, _type_of(t)) for t in topics]}
        else:
            reply.update(result=False, values=f"service {service!r} is not provided by robosr's rosbridge server")
        peer.send(reply)


class RosbridgeClient:
    """A client of a rosbridge v2 server (topics only, plus ``/rosapi/subscribers``)."""

    name = "rosbridge"

    def __init__(self, url: str, *, connect_timeout: float = 5.0) -> None:
        ws = _websockets()
        self.url = url
        self._stack = contextlib.ExitStack()  # connect() as a context manager (websockets >= 15 wants it)
        try:
            self._conn = self._stack.enter_context(ws.sync.client.connect(
                url, open_timeout=connect_timeout, max_size=16 * 2**20, ping_interval=None))
        except (OSError, TimeoutError) as exc:
            raise TransportError(f"cannot connect to rosbridge at {url}: {exc}") from exc
        except Exception as exc:  # handshake failures
            raise TransportError(f"rosbridge handshake with {url} failed: {type(exc).__name__}: {exc}") from exc
        self._lock = threading.Lock()
        self._send_lock = threading.Lock()
        self._subs: dict[str, list[Callback]] = defaultdict(list)
        self._advertised: set[str] = set()
        self._calls: dict[str, tuple[threading.Event, list[Any]]] = {}
        self._ids = itertools.count(1)
        self._failure: str | None = None
        self._closing = False
        self._no_rosapi = False
        self.statuses: list[dict[str, Any]] = []  # status frames from the server (errors, warnings)
        self._thread = threading.Thread(target=self._receive, name="rosbridge-client", daemon=True)
        self._thread.start()

    @property
    def failure(self) -> str | None:
        return self._failure

    def _send(self, doc: dict[str, Any]) -> None:
        if self._failure is not None:
            raise TransportError(f"rosbridge connection to {self.url} is down: {self._failure}")
        try:
            with self._send_lock:
                self._conn.send(json.dumps(doc, ensure_ascii=False))
        except Exception as exc:
            self._failure = self._failure or f"send failed: {type(exc).__name__}: {exc}"
            raise TransportError(f"rosbridge connection to {self.url} is down: {self._failure}") from exc

    def advertise(self, topic: str) -> None:
        if topic not in self._advertised:
            self._send({"op": "advertise", "id": f"advertise:{topic}", "topic": topic, "type": _type_of(topic)})
            self._advertised.add(topic)

    def publish(self, topic: str, data: Any) -> None:
        self.advertise(topic)
        self._send({"op": "publish", "topic": topic, "msg": {"data": data}})

    def subscribe(self, topic: str, callback: Callback) -> None:
        with self._lock:
            first = not self._subs.get(topic)
            self._subs[topic].append(callback)
        if first:
            self._send({"op": "subscribe", "id": f"subscribe:{topic}", "topic": topic, "type": _type_of(topic),
                        "queue_length": TOPICS[topic].depth if topic in TOPICS else 10})

    def subscribers(self, topic: str, timeout: float = 2.0) -> int | None:
        if self._no_rosapi:
            return None
        call_id = f"call:{next(self._ids)}"
        ev: threading.Event = threading.Event()
        box: list[Any] = []
        self._calls[call_id] = (ev, box)
        self._send({"op": "call_service", "id": call_id, "service": "/rosapi/subscribers", "args": {"topic": topic}})
        ok = ev.wait(timeout)
        self._calls.pop(call_id, None)
        if not ok or not box or not box[0].get("result"):
            self._no_rosapi = True  # a bridge without rosapi: do not ask (and wait) again
            return None
        values = box[0].get("values")
        subs = values.get("subscribers") if isinstance(values, dict) else None
        return len(subs) if isinstance(subs, list) else None

    def _receive(self) -> None:
        try:
            for frame in self._conn:
                try:
                    doc = json.loads(frame)
                except (json.JSONDecodeError, TypeError):
                    self.statuses.append({"op": "status", "level": "error", "msg": f"bad frame {frame!r:.80}"})
                    continue
                if not isinstance(doc, dict):
                    continue
                op = doc.get("op")
                if op == "publish":
                    msg = doc.get("msg")
                    with self._lock:
                        cbs = list(self._subs.get(doc.get("topic"), ()))  # type: ignore[arg-type]
                    for cb in cbs:
                        cb(msg.get("data") if isinstance(msg, dict) else None)
                elif op == "service_response":
                    hit = self._calls.get(str(doc.get("id")))
                    if hit is not None:
                        hit[1].append(doc)
                        hit[0].set()
                elif op == "status":
                    self.statuses.append(doc)
        except Exception as exc:
            if not self._closing:
                self._failure = f"connection lost: {type(exc).__name__}: {exc}"
            return
        if not self._closing:
            self._failure = "connection closed by the rosbridge server"

    def close(self) -> None:
        self._closing = True
        if self._failure is None:
            self._failure = "closed"
        with contextlib.suppress(Exception):
            self._stack.close()
        self._thread.join(timeout=5)


def open_rosbridge(url: str, mode: str = "auto", *, connect_timeout: float = 5.0) -> RosbridgeServer | RosbridgeClient:
    """``serve`` at ``url``'s host:port, ``connect`` to it, or ``auto``: connect if a server answers, else serve."""
    if mode == "connect":
        return RosbridgeClient(url, connect_timeout=connect_timeout)
    host, port = _host_port(url)
    if mode == "serve":
        return RosbridgeServer(host, port)
    if mode != "auto":
        raise ConfigError(f"unknown rosbridge mode {mode!r}; expected auto, serve or connect")
    deadline = time.monotonic() + connect_timeout
    while True:
        try:
            return RosbridgeClient(url, connect_timeout=min(1.0, connect_timeout))
        except TransportError:
            pass
        try:
            return RosbridgeServer(host, port)
        except TransportError:  # somebody else bound it meanwhile: connect to them
            if time.monotonic() > deadline:
                raise
            time.sleep(0.05)


__all__ = ["RosbridgeClient", "RosbridgeServer", "open_rosbridge"]
