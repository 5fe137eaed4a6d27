"""Typed, versioned episode records: everything metrics and reports need, and nothing else.

Records are frozen, slotted dataclasses so they are cheap to build in the hot
loop and safe to share between processes; :func:`episode_to_json` /
:func:`episode_from_json` are the only way they cross a file or process
boundary (strict: unknown keys, wrong types and unknown versions are errors).
Metrics (:mod:`robosr.bench.metrics`) are pure functions of these records.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from robosr.bench.env import DomainReason
from robosr.errors import SchemaError, VersionError
from robosr.schema.jsonio import _check_keys
from robosr.world.model import Reason

EPISODE_FORMAT = "robosr.episode"
# v3: under a ``domain:<name>`` profile a step's reason is that domain's declared code (DomainReason);
# v2 and v1 (no profile, robosr semantics) are still read, for resume
EPISODE_VERSION = 3
READABLE_EPISODE_VERSIONS = (1, 2, 3)
DOMAIN_PROFILE_PREFIX = "domain:"  # robosr.domains.load.PREFIX (records sit below domains)


class Mode(StrEnum):
    """Observation protocol of an episode (see :mod:`robosr.bench.runner`)."""

    REFERENCE = "reference"
    FEEDBACK = "feedback"
    PERTURB = "perturb"


class EndReason(StrEnum):
    AGENT_END = "agent_end"  # the agent replied END
    INVALID_COMMAND = "invalid_command"  # reference mode: the first refused command ends the episode
    UNPARSEABLE = "unparseable"  # reference mode: no command could be read from the reply
    REPETITION = "repetition"  # reference mode: A-B-A repetition refused
    STEP_LIMIT = "step_limit"  # the step budget is spent
    AGENT_ERROR = "agent_error"  # the agent raised (a bug in it); the error text is recorded
    INFRASTRUCTURE = "infrastructure"  # the machinery failed (endpoint, transport): unfinished, not scored


class StepStatus(StrEnum):
    """One agent turn's outcome: the environment taxonomy (:class:`robosr.bench.env.Outcome`) plus
    the runner's own ``end`` (the agent stopped) and ``error`` (the agent or the machinery failed)."""

    EXECUTED = "executed"
    REFUSED = "refused"  # a precondition refused the command (``reason`` says which)
    REPEATED = "repeated"  # the repetition guard refused it (v1 called this "repetition")
    UNPARSEABLE = "unparseable"
    NO_EFFECT = "no_effect"  # accepted, nothing moved, no completion signal
    TIMEOUT = "timeout"  # accepted, the state may have changed, no completion signal
    END = "end"
    ERROR = "error"

    @property
    def accepted(self) -> bool:
        return self in (StepStatus.EXECUTED, StepStatus.NO_EFFECT, StepStatus.TIMEOUT)


_V1_STATUS = {"repetition": "repeated"}


class PerturbKind(StrEnum):
    DROP_TO_TABLE = "drop_to_table"  # an object falls back onto the table
    MOVE_TO_CONTAINER = "move_to_container"  # an object is moved into another open container
    CLOSE = "close"  # an open drawer or lid box is closed


@dataclass(frozen=True, slots=True)
class Perturbation:
    """A displacement by the environment, written as the equivalent (valid) command."""

    kind: PerturbKind
    command: str


@dataclass(frozen=True, slots=True)
class Usage:
    """Tokens an endpoint reported for one agent turn."""

    prompt_tokens: int = 0
    completion_tokens: int = 0


@dataclass(frozen=True, slots=True)
class Corruption:
    """A corrupted observation (``--observe corrupted``): what was damaged, and the true graph
    (the step's ``nodes``/``edges`` are what the agent saw)."""

    ops: tuple[str, ...]
    true_nodes: tuple[str, ...]
    true_edges: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class StepRecord:
    """One agent turn: what it saw (GSR wire form), what it said, what happened."""

    index: int
    nodes: tuple[str, ...]
    edges: tuple[str, ...]
    reply: str
    command: str | None
    status: StepStatus
    reason: Reason | DomainReason | None = None  # DomainReason under a domain:<name> profile
    message: str = ""
    perturbation: Perturbation | None = None  # applied just before this observation
    usage: Usage | None = None  # tokens of this turn, when the agent's endpoint reported them
    corruption: Corruption | None = None  # the observation was corrupted (bench.corrupt)


@dataclass(frozen=True, slots=True)
class EpisodeRecord:
    task_id: str
    number: int | None
    suite: str
    level: str
    family: str
    agent: str
    privileged: bool
    mode: Mode
    seed: int
    max_steps: int
    instruction: str  # as shown to the agent (may be a paraphrase)
    steps: tuple[StepRecord, ...]
    end_reason: EndReason
    final_nodes: tuple[str, ...]
    final_edges: tuple[str, ...]
    official_progress: float | None  # None: the official judge's progress is undefined (0 of 0)
    official_success: bool
    strict_progress: float
    strict_success: bool
    official_met_any_step: bool  # the official judge held in some state of the episode
    strict_met_any_step: bool
    goal_subjects: tuple[str, ...]  # objects the evaluator goal places
    goal_targets: tuple[str, ...]  # where the goal places them
    moved: tuple[tuple[str, str, str], ...]  # (object, relation, parent) of objects whose location changed
    error: str | None = None
    profile: str = "gsr"  # semantics profile of the environment (robosr.world.profiles)
    parsed_goal: str | None = None  # the goal a goal-parsing agent read from the instruction
    # goal accuracy of that parse against the evaluator's goal (robosr.bench.goal_accuracy.GoalMatch)
    goal_match: str | None = None
    seconds: float = 0.0  # whole episode, agent included
    agent_seconds: float = 0.0  # inside agent.reset/act
    scoring_seconds: float = 0.0  # final official + strict scoring and record assembly

    @property
    def cell(self) -> str:
        return f"{self.suite or '-'}/{self.level or '-'}"

    @property
    def executed(self) -> int:
        return sum(1 for s in self.steps if s.status is StepStatus.EXECUTED)

    @property
    def finished(self) -> bool:
        """False when the machinery failed: the episode is not the agent's and is re-run on resume."""
        return self.end_reason is not EndReason.INFRASTRUCTURE

    @property
    def perturbations(self) -> tuple[Perturbation, ...]:
        return tuple(s.perturbation for s in self.steps if s.perturbation is not None)


# -- JSON ------------------------------------------------------------------------------------
def _perturbation_to_json(p: Perturbation | None) -> dict[str, str] | None:
    return None if p is None else {"kind": p.kind.value, "command": p.command}


def step_to_json(s: StepRecord) -> dict[str, Any]:
    doc = {"index": s.index, "nodes": list(s.nodes), "edges": list(s.edges), "reply": s.reply,
           "command": s.command, "status": s.status.value, "reason": s.reason.value if s.reason else None,
           "message": s.message, "perturbation": _perturbation_to_json(s.perturbation)}
    if s.usage is not None:
        doc["usage"] = {"prompt_tokens": s.usage.prompt_tokens, "completion_tokens": s.usage.completion_tokens}
    if s.corruption is not None:
        c = s.corruption
        doc["corruption"] = {"ops": list(c.ops), "true_nodes": list(c.true_nodes), "true_edges": list(c.true_edges)}
    return doc


def episode_to_json(r: EpisodeRecord) -> dict[str, Any]:
    return {
        "format": EPISODE_FORMAT, "version": EPISODE_VERSION,
        "task_id": r.task_id, "number": r.number, "suite": r.suite, "level": r.level, "family": r.family,
        "agent": r.agent, "privileged": r.privileged, "mode": r.mode.value, "seed": r.seed,
        "max_steps": r.max_steps, "instruction": r.instruction, "steps": [step_to_json(s) for s in r.steps],
        "end_reason": r.end_reason.value, "final_nodes": list(r.final_nodes), "final_edges": list(r.final_edges),
        "official_progress": r.official_progress, "official_success": r.official_success,
        "strict_progress": r.strict_progress, "strict_success": r.strict_success,
        "official_met_any_step": r.official_met_any_step, "strict_met_any_step": r.strict_met_any_step,
        "goal_subjects": list(r.goal_subjects), "goal_targets": list(r.goal_targets),
        "moved": [list(m) for m in r.moved], "error": r.error, "profile": r.profile,
        "parsed_goal": r.parsed_goal, "goal_match": r.goal_match, "seconds": r.seconds,
        "agent_seconds": r.agent_seconds, "scoring_seconds": r.scoring_seconds,
    }


def _typed(d: Any, key: str, types: type | tuple[type, ...], path: str, *, nullable: bool = False) -> Any:
    """``d[key]`` if it has one of ``types`` (bools are not ints here), else a SchemaError naming the field."""
    v = d[key]
    if v is None and nullable:
        return None
    want = types if isinstance(types, tuple) else (types,)
    if not isinstance(v, want) or (isinstance(v, bool) and bool not in want):
        names = "/".join(t.__name__ for t in want)
        raise SchemaError(f"expected {names}{' or null' if nullable else ''}, got {v!r}", path=f"{path}.{key}")
    return v


def _strings(d: Any, key: str, path: str) -> tuple[str, ...]:
    v = d[key]
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        raise SchemaError("expected a list of strings", path=f"{path}.{key}")
    return tuple(v)


def _enum(enum: type[StrEnum], value: Any, path: str) -> Any:
    try:
        return enum(value)
    except ValueError:
        raise SchemaError(f"unknown value {value!r}; expected one of {[e.value for e in enum]}", path=path) from None


def _float_or_none(v: Any) -> float | None:
    return None if v is None else float(v)


_STEP_KEYS = {"index", "nodes", "edges", "reply", "command", "status", "reason", "message", "perturbation"}


def _reason(value: Any, profile: str, path: str) -> Reason | DomainReason | None:
    if value is None:
        return None
    if not profile.startswith(DOMAIN_PROFILE_PREFIX):
        r: Reason = _enum(Reason, value, path)
        return r
    if not isinstance(value, str):
        raise SchemaError(f"expected a reason code string, got {value!r}", path=path)
    try:
        return DomainReason(value)
    except SchemaError as exc:
        raise SchemaError(str(exc), path=path) from None


def step_from_json(doc: Any, path: str, profile: str = "gsr") -> StepRecord:
    """One step; ``profile`` (the episode's) says how ``reason`` reads: a built-in :class:`Reason`, or
    under ``domain:<name>`` the domain's own code (:class:`DomainReason`)."""
    d = _check_keys(doc, path, _STEP_KEYS, {"usage", "corruption"})
    pert = d["perturbation"]
    usage = None
    if d.get("usage") is not None:
        u = _check_keys(d["usage"], f"{path}.usage", {"prompt_tokens", "completion_tokens"})
        usage = Usage(_typed(u, "prompt_tokens", int, f"{path}.usage"),
                      _typed(u, "completion_tokens", int, f"{path}.usage"))
    corruption = None
    if d.get("corruption") is not None:
        c = _check_keys(d["corruption"], f"{path}.corruption", {"ops", "true_nodes", "true_edges"})
        corruption = Corruption(_strings(c, "ops", f"{path}.corruption"), _strings(c, "true_nodes", f"{path}.corruption"),
                                _strings(c, "true_edges", f"{path}.corruption"))
    perturbation = None
    if pert is not None:
        p = _check_keys(pert, f"{path}.perturbation", {"kind", "command"})
        perturbation = Perturbation(_enum(PerturbKind, p["kind"], f"{path}.perturbation.kind"),
                                    _typed(p, "command", str, f"{path}.perturbation"))
    reason = d["reason"]
    return StepRecord(
        index=_typed(d, "index", int, path), nodes=_strings(d, "nodes", path), edges=_strings(d, "edges", path),
        reply=_typed(d, "reply", str, path), command=_typed(d, "command", str, path, nullable=True),
        status=_enum(StepStatus, _V1_STATUS.get(d["status"], d["status"]) if isinstance(d["status"], str)
                     else d["status"], f"{path}.status"),
        reason=_reason(reason, profile, f"{path}.reason"),
        message=_typed(d, "message", str, path), perturbation=perturbation, usage=usage, corruption=corruption,
    )


_EPISODE_KEYS = {
    "format", "version", "task_id", "number", "suite", "level", "family", "agent", "privileged", "mode", "seed",
    "max_steps", "instruction", "steps", "end_reason", "final_nodes", "final_edges", "official_progress",
    "official_success", "strict_progress", "strict_success", "official_met_any_step", "strict_met_any_step",
    "goal_subjects", "goal_targets", "moved", "error", "seconds", "agent_seconds", "scoring_seconds",
}
_EPISODE_KEYS_V2 = _EPISODE_KEYS | {"profile", "parsed_goal"}
_EPISODE_OPTIONAL_V2 = frozenset({"goal_match"})


def episode_from_json(doc: Any, path: str = "$") -> EpisodeRecord:
    version = doc.get("version") if isinstance(doc, dict) else None
    if (version not in READABLE_EPISODE_VERSIONS or isinstance(version, bool)) and isinstance(doc, dict) \
            and "version" in doc:
        raise VersionError(f"unsupported episode version {version!r}; this robosr reads "
                           f"{list(READABLE_EPISODE_VERSIONS)}", path=f"{path}.version")
    d = _check_keys(doc, path, _EPISODE_KEYS_V2 if version in (2, 3) else _EPISODE_KEYS,
                    _EPISODE_OPTIONAL_V2 if version in (2, 3) else frozenset())
    if d["format"] != EPISODE_FORMAT:
        raise SchemaError(f"expected format {EPISODE_FORMAT!r}, got {d['format']!r}", path=f"{path}.format")
    steps = d["steps"]
    if not isinstance(steps, list):
        raise SchemaError("expected a list", path=f"{path}.steps")
    moved = d["moved"]
    if not isinstance(moved, list) or not all(
        isinstance(m, list) and len(m) == 3 and all(isinstance(x, str) for x in m) for m in moved
    ):
        raise SchemaError("expected a list of [object, relation, parent]", path=f"{path}.moved")
    num = (int, float)
    profile = _typed(d, "profile", str, path) if version in (2, 3) else "robosr"
    return EpisodeRecord(
        task_id=_typed(d, "task_id", str, path), number=_typed(d, "number", int, path, nullable=True),
        suite=_typed(d, "suite", str, path), level=_typed(d, "level", str, path),
        family=_typed(d, "family", str, path), agent=_typed(d, "agent", str, path),
        privileged=_typed(d, "privileged", bool, path), mode=_enum(Mode, d["mode"], f"{path}.mode"),
        seed=_typed(d, "seed", int, path), max_steps=_typed(d, "max_steps", int, path),
        instruction=_typed(d, "instruction", str, path),
        steps=tuple(step_from_json(s, f"{path}.steps[{i}]", profile) for i, s in enumerate(steps)),
        end_reason=_enum(EndReason, d["end_reason"], f"{path}.end_reason"),
        final_nodes=_strings(d, "final_nodes", path), final_edges=_strings(d, "final_edges", path),
        official_progress=_float_or_none(_typed(d, "official_progress", num, path, nullable=version != 1)),
        official_success=_typed(d, "official_success", bool, path),
        strict_progress=float(_typed(d, "strict_progress", num, path)),
        strict_success=_typed(d, "strict_success", bool, path),
        official_met_any_step=_typed(d, "official_met_any_step", bool, path),
        strict_met_any_step=_typed(d, "strict_met_any_step", bool, path),
        goal_subjects=_strings(d, "goal_subjects", path), goal_targets=_strings(d, "goal_targets", path),
        moved=tuple((m[0], m[1], m[2]) for m in moved), error=_typed(d, "error", str, path, nullable=True),
        profile=profile,
        parsed_goal=_typed(d, "parsed_goal", str, path, nullable=True) if version != 1 else None,
        goal_match=_typed(d, "goal_match", str, path, nullable=True) if "goal_match" in d else None,
        seconds=float(_typed(d, "seconds", num, path)), agent_seconds=float(_typed(d, "agent_seconds", num, path)),
        scoring_seconds=float(_typed(d, "scoring_seconds", num, path)),
    )
