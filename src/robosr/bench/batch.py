"""Closed-loop benchmark through a hosted batch API, in rounds: export requests, import replies, repeat.

In a closed loop turn t+1 depends on the reply to turn t, so a batch API cannot
answer a whole episode at once.  The protocol is round-based instead:

1. :func:`start_batch` pins the run (tasks, agent, options, mode, seed) in a
   folder and writes round 1's requests: the exact chat messages each episode's
   agent sends for its first turn, one JSONL line per open episode in the
   OpenAI Batch API input format (``custom_id``, ``method``, ``url``, ``body``).
2. The user batch-generates the replies (any provider, any tool).
3. :func:`import_replies` records them and advances every open episode; the
   episodes that end are written to ``episodes.jsonl``, the others' next
   requests are written as the next round's file.
4. Repeat (about 14 rounds in the reference protocol) until every episode has
   ended; then ``summary.json`` and ``table.md`` are written exactly as
   ``robosr bench gsr`` writes them.

How an episode advances without the runner knowing: each round re-runs each
open episode from its start with the unmodified
:func:`~robosr.bench.runner.run_episode` and the real agent (``llm`` or any
agent whose model calls go through a ``complete(messages) -> str`` method).
Its ``complete`` is replaced by a replay of the replies recorded for that
episode; at the first call with no recorded reply the replay keeps the
messages as the episode's pending request and raises :class:`PendingReply`,
which unwinds the episode.  Episodes are deterministic given the replies
(perturbations are seeded per task and turn), so the re-run retraces the same
turns, and the final records — hence the table — equal a live run's with the
same replies.  Every state lives in the folder (``batch.json``,
``tasks.jsonl``, ``replies.jsonl``), so the protocol resumes anywhere.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robosr.agents.base import Agent, agent_config
from robosr.agents.endpoint import TokenUsage
from robosr.bench.parallel import EPISODES, _check_run_file, load_episodes, run_config
from robosr.bench.perturb import DEFAULT_PROBABILITY
from robosr.bench.records import EpisodeRecord, Mode, episode_to_json
from robosr.bench.runner import DEFAULT_MAX_STEPS, resolve_profile, run_episode, with_instructions
from robosr.errors import ConfigError, InfrastructureError, SchemaError
from robosr.fsio import append_jsonl, atomic_write_json, atomic_write_text

if TYPE_CHECKING:
    from robosr.tasks.task import Task

BATCH_FORMAT = "robosr.bench.batch"
BATCH_VERSION = 1
STATE_FILE = "batch.json"
TASKS_FILE = "tasks.jsonl"
REPLIES_FILE = "replies.jsonl"
ENDPOINT = "/v1/chat/completions"
_SEP = "::"


class PendingReply(BaseException):
    """Raised by the replay at the first model call that has no reply yet.

    A ``BaseException`` on purpose: the runner (and agents) treat an ``Exception``
    from an agent as the agent's failure and end the episode, while this only
    means "not answered yet" and must unwind the episode untouched.
    """

    def __init__(self, call: int, messages: list[dict[str, Any]]) -> None:
        self.call = call
        self.messages = messages
        super().__init__(f"model call {call} has no reply yet")


@dataclass(frozen=True, slots=True)
class Request:
    """One pending model call: the ``call``-th completion of episode ``task_id`` and its request body."""

    task_id: str
    call: int
    body: dict[str, Any]

    @property
    def custom_id(self) -> str:
        return f"{self.task_id}{_SEP}{self.call}"

    def to_json(self) -> dict[str, Any]:
        """An OpenAI Batch API input line."""
        return {"custom_id": self.custom_id, "method": "POST", "url": ENDPOINT, "body": self.body}


@dataclass(frozen=True, slots=True)
class RoundReport:
    """Where a batch run stands after a round: ``requests_path`` is ``None`` once every episode ended."""

    round: int
    total: int
    finished: int
    requests: tuple[Request, ...]
    requests_path: Path | None
    new_replies: int = 0
    summary: dict[str, Any] | None = None

    @property
    def done(self) -> bool:
        return not self.requests


@dataclass(frozen=True, slots=True)
class Reply:
    """A recorded reply and the tokens the batch service reported for it (``None``: not reported)."""

    text: str
    usage: TokenUsage | None = None

    def to_json(self, custom_id: str) -> dict[str, Any]:
        doc: dict[str, Any] = {"custom_id": custom_id, "reply": self.text}
        if self.usage is not None:
            doc["usage"] = self.usage.to_json()
        return doc


class _Replay:
    """Stands in for an agent's ``complete``: recorded replies in order (their token usage set as the
    agent's ``last_usage``, as a live call would), then :class:`PendingReply`."""

    def __init__(self, agent: Agent, replies: Sequence[Reply]) -> None:
        self.agent = agent
        self.replies = replies
        self.calls = 0

    def __call__(self, messages: list[dict[str, Any]]) -> str:
        k = self.calls
        self.calls += 1
        if k < len(self.replies):
            if hasattr(self.agent, "last_usage") or self.replies[k].usage is not None:
                self.agent.last_usage = self.replies[k].usage  # type: ignore[attr-defined]
            return self.replies[k].text
        raise PendingReply(k, [dict(m) for m in messages])


def request_body(agent: Agent, messages: list[dict[str, Any]]) -> dict[str, Any]:
    """The chat-completions body the agent would send: ``request_body(messages)`` of the agent or of its
    ``config`` when there is one (the llm agent's: model, sampling preset, extra_body), else the model and
    sampling fields of its ``config``."""
    cfg = getattr(agent, "config", None)
    own = getattr(agent, "request_body", None)
    if not callable(own):
        own = getattr(cfg, "request_body", None)
    if callable(own):
        body = own(messages)
        if not isinstance(body, dict):
            raise ConfigError(f"agent {agent.name!r}: request_body() returned {type(body).__name__}, expected dict")
        return body
    body = {"model": getattr(cfg, "model", "") or agent.name, "messages": messages}
    for key in ("temperature", "top_p", "max_tokens", "seed"):
        value = getattr(cfg, key, None)
        if value is not None:
            body[key] = value
    extra = getattr(cfg, "extra_body", "")
    if extra:
        body.update(json.loads(extra))
    return body


def replay_episode(task: Task, agent: Agent, replies: Sequence[Reply | str], *, mode: Mode, seed: int, max_steps: int,
                   instruction: str | None, perturb_probability: float,
                   profile: str | None = None) -> EpisodeRecord | Request:
    """Run ``task`` from the start with ``replies`` as the agent's model; the record, or the next request."""
    if not callable(getattr(agent, "complete", None)):
        raise ConfigError(f"agent {agent.name!r} has no complete(messages) method; the batch protocol drives "
                          "agents whose model calls go through it (llm, or a plug-in that defines it)")
    replay = _Replay(agent, [r if isinstance(r, Reply) else Reply(r) for r in replies])
    try:
        agent.complete = replay  # type: ignore[attr-defined]  # the instance attribute shadows the method
    except AttributeError:
        raise ConfigError(f"agent {agent.name!r}: cannot replace its complete() (a __slots__ class?)") from None
    try:
        return run_episode(task, agent, mode=mode, seed=seed, max_steps=max_steps, instruction=instruction,
                           perturb_probability=perturb_probability, profile=profile)
    except PendingReply as pending:
        return Request(task.id, pending.call, request_body(agent, pending.messages))
    finally:
        del agent.complete  # type: ignore[attr-defined]


# -- the run folder --------------------------------------------------------------------------
def _state(out: Path) -> dict[str, Any]:
    p = out / STATE_FILE
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{out} is not a batch run (no {STATE_FILE}); start one with 'robosr bench export'") \
            from None
    except json.JSONDecodeError as exc:
        raise SchemaError(f"{p} is not valid JSON: {exc}") from None
    if not isinstance(doc, dict) or doc.get("format") != BATCH_FORMAT:
        raise SchemaError(f"{p} is not a robosr batch state (format {BATCH_FORMAT!r})")
    if doc.get("version") != BATCH_VERSION:
        raise SchemaError(f"{p}: unsupported batch state version {doc.get('version')!r}")
    return doc


def _replies(out: Path) -> dict[str, Reply]:
    p = out / REPLIES_FILE
    if not p.exists():
        return {}
    got: dict[str, Reply] = {}
    lines = p.read_text(encoding="utf-8").splitlines()
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            doc = json.loads(line)
        except json.JSONDecodeError as exc:
            if i == len(lines) - 1:  # torn by a crash mid-append: drop it, importing the file again restores it
                atomic_write_text(p, "".join(ln + "\n" for ln in lines[:i]))
                break
            raise SchemaError(f"not valid JSON: {exc}", path=f"{p}:{i + 1}") from None
        u = doc.get("usage")
        got[doc["custom_id"]] = Reply(doc["reply"], TokenUsage(**u) if u else None)
    return got


def _by_episode(replies: Mapping[str, Reply]) -> dict[str, list[Reply]]:
    """``custom_id -> reply`` into per-episode lists (calls 0, 1, ... up to the first gap)."""
    calls: dict[str, dict[int, Reply]] = {}
    for cid, reply in replies.items():
        task_id, _, k = cid.rpartition(_SEP)
        calls.setdefault(task_id, {})[int(k)] = reply
    out: dict[str, list[Reply]] = {}
    for task_id, by_call in calls.items():
        seq: list[Reply] = []
        while len(seq) in by_call:
            seq.append(by_call[len(seq)])
        out[task_id] = seq
    return out


def start_batch(tasks: Sequence[Task], agent: str, options: Mapping[str, Any] | None = None, *,
                out_dir: str | Path, mode: Mode | str = Mode.REFERENCE, seed: int = 0, max_steps: int | None = None,
                instructions: Mapping[int, str] | None = None, perturb_probability: float = DEFAULT_PROBABILITY,
                plots: bool = False, profile: str | None = None) -> RoundReport:
    """Pin a batch run in ``out_dir`` and write its pending requests (a folder that holds this run resumes)."""
    from robosr.tasks.task import save_tasks

    try:
        mode = Mode(mode)
    except ValueError:
        raise ConfigError(f"unknown mode {mode!r}; expected one of {[m.value for m in Mode]}") from None
    prof = resolve_profile(mode, profile)
    budget = DEFAULT_MAX_STEPS[mode] if max_steps is None else max_steps
    cfg = agent_config(agent, options)
    if not callable(getattr(cfg.build(), "complete", None)):
        raise ConfigError(f"agent {agent!r} has no complete(messages) method; the batch protocol drives agents "
                          "whose model calls go through it (llm, or a plug-in that defines it)")
    ids = [t.id for t in tasks]
    if len(set(ids)) != len(ids):
        raise ConfigError("task ids must be unique in a batch run")
    if any(_SEP in i for i in ids):
        raise ConfigError(f"task ids may not contain {_SEP!r} (it separates the call number in custom_id)")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    config = run_config(agent, dataclasses.asdict(cfg), mode, seed, budget, perturb_probability, instructions, prof)
    shown = {str(k): v for k, v in sorted(instructions.items())} if instructions else None
    if (out / STATE_FILE).exists():
        state = _state(out)
        if state["run"] != config or state["instructions"] != shown:
            raise ConfigError(f"{out} holds a batch run with a different configuration; use another --out")
        from robosr.tasks.task import load_tasks

        if [t.id for t in load_tasks(out / TASKS_FILE)] != ids:
            raise ConfigError(f"{out} holds a batch run over other tasks; use another --out")
    else:
        _check_run_file(out, config)
        save_tasks(tasks, out / TASKS_FILE)
        atomic_write_json(out / STATE_FILE, {"format": BATCH_FORMAT, "version": BATCH_VERSION, "run": config,
                                             "instructions": shown, "round": 1})
    return advance(out, plots=plots)


def advance(out_dir: str | Path, *, plots: bool = False, new_replies: int = 0) -> RoundReport:
    """Re-run every open episode with the replies so far; write the ended ones, and the next requests or,
    when none is left, the summary and table."""
    from robosr.bench.report import build_summary, write_reports
    from robosr.tasks.task import load_tasks

    out = Path(out_dir)
    state = _state(out)
    run = state["run"]
    tasks = load_tasks(out / TASKS_FILE)
    instructions = {int(k): v for k, v in state["instructions"].items()} if state["instructions"] else None
    replies = _by_episode(_replies(out))
    episodes_path = out / EPISODES
    done = {r.task_id: r for r in load_episodes(episodes_path) if r.seed == run["seed"] and r.finished}
    cfg = agent_config(run["agent"], run["options"])
    mode = Mode(run["mode"])
    pending: list[Request] = []
    for task, shown in with_instructions(tasks, instructions):
        if task.id in done:
            continue
        res = replay_episode(task, cfg.build(), replies.get(task.id, []), mode=mode, seed=run["seed"],
                             max_steps=run["max_steps"], instruction=shown,
                             perturb_probability=run["perturb_probability"], profile=run["profile"])
        if isinstance(res, Request):
            pending.append(res)
        elif not res.finished:  # the machinery failed (not the replies): say so rather than loop
            raise InfrastructureError(f"episode {task.id} could not be replayed: {res.error}")
        else:
            append_jsonl(episodes_path, episode_to_json(res))
            done[task.id] = res
    rnd = int(state["round"])
    if not pending:
        summary = build_summary([done[t.id] for t in tasks], run, wall_seconds=0.0, workers=1)
        write_reports(out, summary, plots=plots)
        return RoundReport(rnd, len(tasks), len(done), (), None, new_replies, summary)
    path = out / f"requests-{rnd:02d}.jsonl"
    atomic_write_text(path, "".join(json.dumps(r.to_json(), ensure_ascii=False) + "\n" for r in pending))
    return RoundReport(rnd, len(tasks), len(done), tuple(pending), path, new_replies)


def read_reply_lines(path: Path) -> Iterable[tuple[str, Reply]]:
    """``(custom_id, reply)`` from ``{"custom_id", "reply", "usage"?}`` lines or OpenAI Batch API output lines
    (whose ``usage`` is kept)."""
    for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip():
            continue
        where = f"{path}:{i}"
        try:
            doc = json.loads(line)
        except json.JSONDecodeError as exc:
            raise SchemaError(f"not valid JSON: {exc}", path=where) from None
        if not isinstance(doc, dict) or not isinstance(doc.get("custom_id"), str):
            raise SchemaError("expected an object with a string 'custom_id'", path=where)
        cid = doc["custom_id"]
        usage: Any = None
        if "reply" in doc:
            extra = set(doc) - {"custom_id", "reply", "usage"}
            if extra:
                raise SchemaError(f"unknown key(s) {sorted(extra)} (a reply line is {{custom_id, reply, usage?}})",
                                  path=where)
            text = doc["reply"]
            usage = doc.get("usage")
        elif "response" in doc:  # OpenAI Batch API output: {id, custom_id, response: {status_code, body}, error}
            if doc.get("error") or not isinstance(doc["response"], dict):
                raise SchemaError(f"request {cid!r} failed: {doc.get('error')!r}; regenerate it", path=where)
            resp = doc["response"]
            if resp.get("status_code", 200) != 200:
                raise SchemaError(f"request {cid!r} got HTTP {resp.get('status_code')}; regenerate it", path=where)
            try:
                text = resp["body"]["choices"][0]["message"]["content"]
            except (KeyError, IndexError, TypeError):
                raise SchemaError(f"request {cid!r}: no choices[0].message.content in the response body",
                                  path=where) from None
            usage = resp["body"].get("usage")
        else:
            raise SchemaError("expected 'reply' (robosr) or 'response' (OpenAI Batch API output)", path=where)
        if not isinstance(text, str):
            raise SchemaError(f"reply of {cid!r} is {type(text).__name__}, expected a string", path=where)
        yield cid, Reply(text, _usage(usage, where))


def _usage(doc: Any, where: str) -> TokenUsage | None:
    if doc is None:
        return None
    if not isinstance(doc, dict):
        raise SchemaError(f"usage must be an object, got {type(doc).__name__}", path=where)
    try:
        return TokenUsage(int(doc.get("prompt_tokens") or 0), int(doc.get("completion_tokens") or 0))
    except (TypeError, ValueError):
        raise SchemaError(f"usage {doc!r}: token counts must be integers", path=where) from None


def import_replies(out_dir: str | Path, paths: Sequence[str | Path], *, plots: bool = False) -> RoundReport:
    """Record replies to the pending requests and advance every open episode.

    A reply to a request that is not pending is refused unless it repeats one already recorded (importing
    the same file twice is harmless); pending requests left unanswered stay pending.
    """
    out = Path(out_dir)
    state = _state(out)
    current = advance(out, plots=plots)
    if current.done:
        return current
    wanted = {r.custom_id for r in current.requests}
    known = _replies(out)
    fresh: dict[str, Reply] = {}
    for p in paths:
        for cid, reply in read_reply_lines(Path(p)):
            if cid in known:
                if known[cid].text != reply.text:
                    raise ConfigError(f"{p}: {cid!r} was already answered with another reply")
                continue
            if cid not in wanted:
                raise ConfigError(f"{p}: {cid!r} is not a pending request of {out} (round {state['round']})")
            if cid in fresh and fresh[cid].text != reply.text:
                raise ConfigError(f"{p}: two different replies to {cid!r}")
            fresh[cid] = reply
    for cid, reply in fresh.items():
        append_jsonl(out / REPLIES_FILE, reply.to_json(cid))
    if fresh:
        atomic_write_json(out / STATE_FILE, {**state, "round": int(state["round"]) + 1})
    return advance(out, plots=plots, new_replies=len(fresh))


__all__ = ["BATCH_FORMAT", "PendingReply", "Reply", "Request", "RoundReport", "advance", "import_replies",
           "read_reply_lines", "replay_episode", "request_body", "start_batch"]
