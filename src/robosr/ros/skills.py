"""The skill action interface: one robosr command as a request to a low-level controller.

Custom ``.msg``/``.action`` types need code generation the PyPI wheels do not
ship, so requests and results are JSON on two ``std_msgs/String`` topics
(``/robosr/skill_request``, ``/robosr/skill_result``), mirrored over rosbridge,
validated against the JSON Schema shipped in ``robosr/ros/data/skill.schema.json``.
A request names the primitive (``move``/``open``/``close``), the object, the
target and relation, the part or keypoint to act on and, when perception gave
them, the object's box and run-length mask; the result says ``success`` and
the step outcome of the one taxonomy (``executed``, ``refused``, ...).
"""

from __future__ import annotations

import json
import math
import threading
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robosr.errors import CommandParseError, ProtocolError, TransportError
from robosr.world.commands import Verb, format_command, parse_command

if TYPE_CHECKING:
    from robosr.bench.env import Environment
    from robosr.ros.transport import Transport

REQUEST_FORMAT = "robosr.skill_request"
RESULT_FORMAT = "robosr.skill_result"
SKILL_VERSION = 1
_REQ_KEYS = {"format", "version", "request_id", "primitive", "object", "target", "relation", "part", "keypoint",
             "box", "mask", "command"}


def schema_path() -> Path:
    """The published JSON Schema of requests and results."""
    return Path(str(resources.files("robosr.ros").joinpath("data/skill.schema.json")))


@dataclass(frozen=True, slots=True)
class SkillRequest:
    request_id: str
    primitive: str
    object: str
    target: str | None = None
    relation: str | None = None
    part: str | None = None
    keypoint: tuple[float, float, float] | None = None
    box: tuple[float, float, float, float] | None = None
    mask: Mapping[str, Any] | None = None
    command: str | None = None

    def text(self) -> str:
        """The robosr command this request executes."""
        if self.primitive == "move":
            return f"move {self.object} {self.relation or 'in'} {self.target}"
        return f"{self.primitive} {self.part or self.object}"

    def to_json(self) -> str:
        doc: dict[str, Any] = {"format": REQUEST_FORMAT, "version": SKILL_VERSION, "request_id": self.request_id,
                               "primitive": self.primitive, "object": self.object, "target": self.target,
                               "relation": self.relation, "part": self.part,
                               "keypoint": None if self.keypoint is None else list(self.keypoint),
                               "box": None if self.box is None else list(self.box),
                               "mask": None if self.mask is None else dict(self.mask), "command": self.command}
        return json.dumps(doc, ensure_ascii=False)


def request_for(command: str, request_id: str, *, boxes: Mapping[str, Sequence[float]] | None = None,
                masks: Mapping[str, Mapping[str, Any]] | None = None,
                keypoints: Mapping[str, Sequence[float]] | None = None) -> SkillRequest:
    """The skill request for one robosr command (perception's box/mask/keypoint of the object, if given)."""
    cmd = parse_command(command)
    obj = cmd.obj
    part = obj if "/" in obj else None
    box = tuple(boxes[obj]) if boxes and obj in boxes else None
    kp = tuple(keypoints[obj]) if keypoints and obj in keypoints else None
    return SkillRequest(
        request_id, cmd.verb.value, obj, cmd.target, None if cmd.prep is None else cmd.prep.value, part,
        kp if kp is None or len(kp) == 3 else None,
        box if box is None or len(box) == 4 else None,
        dict(masks[obj]) if masks and obj in masks else None, format_command(cmd),
    )


def _opt_str(d: Mapping[str, Any], key: str) -> str | None:
    v = d.get(key)
    if v is not None and not isinstance(v, str):
        raise ProtocolError(f"skill request: {key!r} must be a string or null, got {v!r}")
    return v


def _numbers(d: Mapping[str, Any], key: str, n: int) -> tuple[float, ...] | None:
    v = d.get(key)
    if v is None:
        return None
    if not (isinstance(v, list) and len(v) == n and all(isinstance(x, int | float) and not isinstance(x, bool)
                                                       and math.isfinite(x) for x in v)):
        raise ProtocolError(f"skill request: {key!r} must be {n} finite numbers or null, got {v!r:.80}")
    return tuple(float(x) for x in v)


def parse_request(text: Any) -> SkillRequest:
    """Strict reading (the schema's rules, in code): unknown keys, wrong types, bad primitives are errors."""
    if not isinstance(text, str):
        raise ProtocolError(f"skill request must be a JSON string, got {type(text).__name__}")
    try:
        d = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ProtocolError(f"skill request is not valid JSON: {exc.msg}") from None
    if not isinstance(d, dict):
        raise ProtocolError("skill request must be a JSON object")
    unknown = set(d) - _REQ_KEYS
    if unknown:
        raise ProtocolError(f"skill request has unknown keys {sorted(unknown)}")
    if d.get("format") != REQUEST_FORMAT or d.get("version") != SKILL_VERSION:
        raise ProtocolError(f"skill request must say format {REQUEST_FORMAT!r}, version {SKILL_VERSION}")
    rid, prim, obj = d.get("request_id"), d.get("primitive"), d.get("object")
    if not isinstance(rid, str) or not rid:
        raise ProtocolError("skill request: 'request_id' must be a non-empty string")
    if prim not in {v.value for v in Verb}:
        raise ProtocolError(f"skill request: primitive {prim!r} is not one of {[v.value for v in Verb]}")
    if not isinstance(obj, str) or not obj:
        raise ProtocolError("skill request: 'object' must be a non-empty string")
    target, relation = _opt_str(d, "target"), _opt_str(d, "relation")
    if prim == "move" and (target is None or relation not in ("in", "on")):
        raise ProtocolError("skill request: a move needs 'target' and 'relation' in|on")
    mask = d.get("mask")
    if mask is not None and not (isinstance(mask, dict) and set(mask) == {"size", "counts"}):
        raise ProtocolError("skill request: 'mask' must be {'size': [h, w], 'counts': [...]} or null")
    return SkillRequest(rid, prim, obj, target, relation, _opt_str(d, "part"),
                        _numbers(d, "keypoint", 3), _numbers(d, "box", 4), mask,  # type: ignore[arg-type]
                        _opt_str(d, "command"))


def result_json(request_id: str, status: str, message: str, reason: str | None = None) -> str:
    return json.dumps({"format": RESULT_FORMAT, "version": SKILL_VERSION, "request_id": request_id,
                       "success": status == "executed", "status": status, "reason": reason, "message": message},
                      ensure_ascii=False)


def parse_result(text: Any) -> dict[str, Any]:
    if not isinstance(text, str):
        raise ProtocolError(f"skill result must be a JSON string, got {type(text).__name__}")
    try:
        d = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ProtocolError(f"skill result is not valid JSON: {exc.msg}") from None
    if not isinstance(d, dict) or d.get("format") != RESULT_FORMAT or not isinstance(d.get("success"), bool):
        raise ProtocolError(f"skill result must be a {RESULT_FORMAT!r} object with a boolean 'success'")
    return d


class SkillClient:
    """The controller side's counterpart for tests and tools: send one request, wait for its result."""

    def __init__(self, transport: Transport) -> None:
        from robosr.ros.protocol import SKILL_REQUEST, SKILL_RESULT

        self.transport = transport
        self._cv = threading.Condition()
        self._results: dict[str, dict[str, Any]] = {}
        self.faults: list[str] = []
        transport.advertise(SKILL_REQUEST)
        transport.subscribe(SKILL_RESULT, self._on_result)

    def _on_result(self, data: Any) -> None:
        with self._cv:
            try:
                doc = parse_result(data)
            except ProtocolError as exc:
                self.faults.append(str(exc))
                return
            self._results[str(doc["request_id"])] = doc
            self._cv.notify_all()

    def request(self, req: SkillRequest, timeout: float = 10.0) -> dict[str, Any]:
        """Publish ``req`` and return its result (a :class:`TransportError` if none comes in ``timeout``)."""
        from robosr.ros.protocol import SKILL_REQUEST

        self.transport.publish(SKILL_REQUEST, req.to_json())
        with self._cv:
            if not self._cv.wait_for(lambda: req.request_id in self._results, timeout):
                raise TransportError(f"no {RESULT_FORMAT} for request {req.request_id!r} within {timeout} s")
            return self._results.pop(req.request_id)


def execute_skill(env: Environment, data: Any, on_executed: Callable[[], None] | None = None) -> str:
    """Run one request through ``env`` (the simulator node's implementation); returns the result JSON."""
    try:
        req = parse_request(data)
    except ProtocolError as exc:
        rid = ""
        try:
            doc = json.loads(data) if isinstance(data, str) else None
            rid = str(doc.get("request_id", "")) if isinstance(doc, dict) else ""
        except json.JSONDecodeError:
            pass
        return result_json(rid, "invalid_request", str(exc))
    try:
        parse_command(req.text())
    except CommandParseError as exc:
        return result_json(req.request_id, "invalid_request", str(exc))
    out = env.step(req.text())
    if out.status.value == "executed" and on_executed is not None:
        on_executed()
    return result_json(req.request_id, out.status.value, out.message, out.reason.value if out.reason else None)


__all__ = ["SkillClient", "SkillRequest", "execute_skill", "parse_request", "parse_result", "request_for", "result_json",
           "schema_path"]
