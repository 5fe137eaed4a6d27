"""GSR-bench's topic protocol (FORMAT.md §6), as pure functions: topics, types, payloads.

Everything here is transport-free, so the rosbridge and rclpy transports, the
simulator node and the agent node share one reading of every message, and a
malformed message is a :class:`~robosr.errors.ProtocolError` that names the
topic and what was expected.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from typing import Any

from robosr.errors import ProtocolError

STRING = "std_msgs/String"
BOOL = "std_msgs/Bool"

SCENE_GRAPH = "/scene_graph"
TASK_CMD = "/task_cmd"
INSTRUCTION = "/instruction"
AGENT_TRIGGER = "/agent_trigger"
AGENT_OVER = "/agent_over"
SCENE_GRAPH_INIT = "/scene_graph_init"
SKILL_REQUEST = "/robosr/skill_request"
SKILL_RESULT = "/robosr/skill_result"
GROUND_TRUTH = "/robosr/ground_truth"  # a perceiving simulator's true state, for the evaluator (not the agent)
FRAME_REQUEST = "/robosr/frame_request"  # the evaluator asks a perceiving simulator for the next turn's frame


@dataclass(frozen=True, slots=True)
class TopicSpec:
    """A topic's message type and QoS (all GSR topics: reliable, volatile, keep-last ``depth``)."""

    name: str
    type: str
    depth: int = 10


TOPICS: dict[str, TopicSpec] = {t.name: t for t in (
    TopicSpec(SCENE_GRAPH, STRING), TopicSpec(TASK_CMD, STRING), TopicSpec(INSTRUCTION, STRING),
    TopicSpec(AGENT_TRIGGER, BOOL), TopicSpec(AGENT_OVER, STRING), TopicSpec(SCENE_GRAPH_INIT, STRING, 1),
    TopicSpec(SKILL_REQUEST, STRING), TopicSpec(SKILL_RESULT, STRING), TopicSpec(GROUND_TRUTH, STRING),
    TopicSpec(FRAME_REQUEST, STRING),
)}

_TYPE_ALIASES = {"std_msgs/String": STRING, "std_msgs/msg/String": STRING,
                 "std_msgs/Bool": BOOL, "std_msgs/msg/Bool": BOOL}


def canonical_type(name: str) -> str:
    """``std_msgs/msg/String`` (ROS 2 form) and ``std_msgs/String`` (ROS 1 / roslibjs form) -> one name."""
    try:
        return _TYPE_ALIASES[name]
    except KeyError:
        raise ProtocolError(f"message type {name!r} is not supported; expected one of {sorted(_TYPE_ALIASES)}") from None


def spec(topic: str) -> TopicSpec:
    try:
        return TOPICS[topic]
    except KeyError:
        raise ProtocolError(f"topic {topic!r} is not part of the protocol; known: {sorted(TOPICS)}") from None


def check_data(topic: str, data: Any) -> str | bool:
    """The ``data`` field of a message on ``topic``, type-checked (String -> str, Bool -> bool)."""
    want = spec(topic).type
    if want == BOOL:
        if not isinstance(data, bool):
            raise ProtocolError(f"{topic}: expected std_msgs/Bool data true/false, got {data!r}")
        return data
    if not isinstance(data, str):
        raise ProtocolError(f"{topic}: expected std_msgs/String data, got {type(data).__name__} {data!r:.80}")
    return data


# -- /task_cmd ---------------------------------------------------------------------------------
_TASK_CMD = re.compile(r"^配置_(?P<n>\d+)\s*[:：]\s*(?P<q>.*)$", re.DOTALL)
_TASK_PLAIN = re.compile(r"^task\s*:\s*(?P<q>.*)$", re.DOTALL)


def collapse(text: str) -> str:
    return " ".join(text.split())


def task_cmd_text(number: int | None, query: str) -> str:
    """``配置_<N>: <query>`` (query trimmed, whitespace collapsed); without a number ``task: <query>``."""
    q = collapse(query)
    return f"task: {q}" if number is None else f"配置_{number}: {q}"


def parse_task_cmd(text: str) -> tuple[int | None, str]:
    """``(config number or None, query)`` of a ``/task_cmd`` payload."""
    m = _TASK_CMD.match(text.strip())
    if m:
        return int(m["n"]), collapse(m["q"])
    m = _TASK_PLAIN.match(text.strip())
    if m:
        return None, collapse(m["q"])
    raise ProtocolError(f"{TASK_CMD}: expected '配置_<N>: <query>' or 'task: <query>', got {text!r:.120}")


# -- /scene_graph ------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class WireGraph:
    """One ``/scene_graph`` message: sender timestamp (ms) and the GSR node/edge strings."""

    timestamp: int
    nodes: tuple[str, ...]
    edges: tuple[str, ...]

    def doc(self) -> dict[str, Any]:
        return {"timestamp": self.timestamp, "nodes": list(self.nodes), "edges": list(self.edges)}


def graph_payload(nodes: tuple[str, ...] | list[str], edges: tuple[str, ...] | list[str], timestamp: int) -> str:
    """Compact JSON ``{"timestamp","nodes","edges"}`` (the simulator's exact key order)."""
    return json.dumps({"timestamp": timestamp, "nodes": list(nodes), "edges": list(edges)},
                      ensure_ascii=False, separators=(",", ":"))


def parse_graph_payload(text: str, topic: str = SCENE_GRAPH) -> WireGraph:
    """Strict reading of a graph message; anything else is a :class:`ProtocolError` naming the fault."""
    doc = _json_object(text, topic)
    unknown = set(doc) - {"timestamp", "nodes", "edges"}
    if unknown:
        raise ProtocolError(f"{topic}: unknown keys {sorted(unknown)}; expected timestamp, nodes, edges")
    ts = doc.get("timestamp")
    if isinstance(ts, bool) or not isinstance(ts, int | float):
        raise ProtocolError(f"{topic}: 'timestamp' must be a number of milliseconds, got {ts!r}")
    out: list[tuple[str, ...]] = []
    for key in ("nodes", "edges"):
        v = doc.get(key)
        if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
            raise ProtocolError(f"{topic}: {key!r} must be a list of strings, got {v!r:.80}")
        out.append(tuple(v))
    return WireGraph(int(ts), out[0], out[1])


# -- /robosr/ground_truth and /robosr/frame_request ----------------------------------------------
TRUTH_FORMAT = "robosr.ground_truth"
TRUTH_VERSION = 1
_TRUTH_KEYS = {"format", "version", "timestamp", "nodes", "edges", "turn", "grounding", "perturbation"}


@dataclass(frozen=True, slots=True)
class TruthGraph:
    """One ``/robosr/ground_truth`` message: the true graph behind the ``/scene_graph`` message of the same
    timestamp, the simulator's perception turn, how it grounds perceived names (perceived -> true) and the
    displacement the world made as this turn began (``(kind, command)``), if any."""

    graph: WireGraph
    turn: int
    grounding: tuple[tuple[str, str], ...] = ()
    perturbation: tuple[str, str] | None = None


def truth_payload(truth: TruthGraph) -> str:
    doc = {"format": TRUTH_FORMAT, "version": TRUTH_VERSION, **truth.graph.doc(), "turn": truth.turn,
           "grounding": dict(truth.grounding),
           "perturbation": None if truth.perturbation is None else
           {"kind": truth.perturbation[0], "command": truth.perturbation[1]}}
    return json.dumps(doc, ensure_ascii=False, separators=(",", ":"))


def _json_object(text: str, topic: str) -> dict[str, Any]:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ProtocolError(f"{topic}: not valid JSON ({exc.msg} at char {exc.pos}): {text!r:.120}") from None
    if not isinstance(doc, dict):
        raise ProtocolError(f"{topic}: expected a JSON object, got {type(doc).__name__}")
    return doc


def _turn(doc: dict[str, Any], topic: str) -> int:
    turn = doc.get("turn")
    if isinstance(turn, bool) or not isinstance(turn, int) or turn < 0:
        raise ProtocolError(f"{topic}: 'turn' must be an integer >= 0, got {turn!r}")
    return turn


def parse_truth_payload(text: str) -> TruthGraph:
    """Strict reading of a ``/robosr/ground_truth`` message (unknown keys and other versions rejected)."""
    doc = _json_object(text, GROUND_TRUTH)
    unknown = set(doc) - _TRUTH_KEYS
    if unknown:
        raise ProtocolError(f"{GROUND_TRUTH}: unknown keys {sorted(unknown)}; expected {sorted(_TRUTH_KEYS)}")
    if doc.get("format") != TRUTH_FORMAT or doc.get("version") != TRUTH_VERSION:
        raise ProtocolError(f"{GROUND_TRUTH}: expected format {TRUTH_FORMAT!r} version {TRUTH_VERSION}, got "
                            f"{doc.get('format')!r} version {doc.get('version')!r}")
    graph = parse_graph_payload(json.dumps({k: doc.get(k) for k in ("timestamp", "nodes", "edges")}), GROUND_TRUTH)
    grounding = doc.get("grounding")
    if not isinstance(grounding, dict) or not all(isinstance(k, str) and isinstance(v, str)
                                                  for k, v in grounding.items()):
        raise ProtocolError(f"{GROUND_TRUTH}: 'grounding' must map perceived names to true names, got {grounding!r:.80}")
    pert = doc.get("perturbation")
    if pert is not None and not (isinstance(pert, dict) and set(pert) == {"kind", "command"}
                                 and all(isinstance(v, str) for v in pert.values())):
        raise ProtocolError(f"{GROUND_TRUTH}: 'perturbation' must be null or {{kind, command}}, got {pert!r:.80}")
    return TruthGraph(graph, _turn(doc, GROUND_TRUTH), tuple(sorted(grounding.items())),
                      None if pert is None else (pert["kind"], pert["command"]))


def frame_request_payload(turn: int) -> str:
    return json.dumps({"turn": turn})


def parse_frame_request(text: str) -> int:
    """The turn a ``/robosr/frame_request`` asks a frame for."""
    doc = _json_object(text, FRAME_REQUEST)
    if set(doc) != {"turn"}:
        raise ProtocolError(f"{FRAME_REQUEST}: expected {{\"turn\": N}}, got keys {sorted(doc)}")
    return _turn(doc, FRAME_REQUEST)


# -- /agent_over -------------------------------------------------------------------------------
OVER_MARK = "Current Scene Graph: Current scene graph: "


def agent_over_text(final_text: str, graph: WireGraph) -> str:
    """``<final text>`` + blank line + ``Current Scene Graph: Current scene graph: {…}`` (benchmark form)."""
    return f"{final_text}\n\n{OVER_MARK}{json.dumps(graph.doc(), ensure_ascii=False)}"


def parse_agent_over(text: str) -> tuple[str, WireGraph | None]:
    """``(final text, final graph or None)``; a graph part that is present but malformed is an error."""
    head, sep, tail = text.partition(OVER_MARK)
    if not sep:
        return text.strip(), None
    return head.rstrip("\n"), parse_graph_payload(tail, AGENT_OVER)


__all__ = [
    "AGENT_OVER", "AGENT_TRIGGER", "BOOL", "FRAME_REQUEST", "GROUND_TRUTH", "INSTRUCTION", "SCENE_GRAPH", "SCENE_GRAPH_INIT", "SKILL_REQUEST",
    "SKILL_RESULT", "STRING", "TASK_CMD", "TOPICS", "TopicSpec", "WireGraph", "agent_over_text", "canonical_type",
    "TruthGraph", "check_data", "collapse", "frame_request_payload", "graph_payload", "parse_agent_over",
    "parse_frame_request", "parse_graph_payload", "parse_task_cmd", "parse_truth_payload", "spec", "task_cmd_text",
    "truth_payload",
]
