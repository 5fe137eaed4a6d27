"""One closed-loop episode through any :class:`~robosr.bench.env.Environment` (here: over ROS).

The loop is :func:`robosr.bench.runner.run_episode`'s protocol (reference and
feedback modes: same reply reading, same A-B-A rule, same budget, same
observations), with the world's answers coming from ``env.step`` instead of
an in-process world model, and scoring done by the runner's own
:func:`~robosr.bench.runner._finish` on the state the environment shows, so
the record is the in-process runner's record whenever the environment agrees
with the world model.  Accepted commands the environment never confirmed
(``timeout``/``no_effect``) count as turns and the episode goes on.  An
:class:`~robosr.errors.InfrastructureError` ends the episode as unfinished:
``error`` says ``infrastructure: ...`` and the episode is not the agent's.
"""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING

from robosr.agents.base import Observation
from robosr.bench.env import Environment, Outcome
from robosr.bench.records import EndReason, EpisodeRecord, Mode, StepRecord, StepStatus
from robosr.bench.runner import DEFAULT_MAX_STEPS, UNREADABLE, _compiled, _finish, reply_is_end
from robosr.errors import ConfigError, InfrastructureError, ProtocolError, SceneGraphError
from robosr.schema.graph import SceneGraph
from robosr.schema.wire import to_wire
from robosr.world.commands import extract_command, parse_command
from robosr.world.model import Action, State

if TYPE_CHECKING:
    from robosr.agents.base import Agent
    from robosr.tasks.task import Task

INFRA_PREFIX = "infrastructure: "


def _end_for_infrastructure() -> EndReason:
    return getattr(EndReason, "INFRASTRUCTURE", EndReason.AGENT_ERROR)


def _status_for(out: Outcome) -> StepStatus:
    try:
        return StepStatus(out.value)
    except ValueError:  # v1 records have no timeout/no_effect status: accepted commands are 'executed'
        return StepStatus.EXECUTED


def final_text(rec: EpisodeRecord) -> str:
    """The agent's final text for ``/agent_over`` (its END reply, or why the episode stopped)."""
    last = rec.steps[-1] if rec.steps else None
    if last is not None and last.status is StepStatus.END:
        return last.reply.strip() or "END"
    return f"Episode ended: {rec.end_reason.value}" + (f" ({rec.error})" if rec.error else "")


def run_env_episode(task: Task, agent: Agent, env: Environment, *, mode: Mode | str = Mode.REFERENCE,
                    seed: int = 0, max_steps: int | None = None, instruction: str | None = None) -> EpisodeRecord:
    """Run one episode of ``task`` through ``env`` (already connected; ``env.reset`` is called here)."""
    mode = Mode(mode)
    if mode is Mode.PERTURB:
        raise ConfigError("perturb mode needs the in-process world model; over an environment the world itself "
                          "perturbs (use reference or feedback)")
    budget = DEFAULT_MAX_STEPS[mode] if max_steps is None else max_steps
    if budget < 1:
        raise ConfigError(f"max_steps must be >= 1, got {budget}")
    t_start = time.perf_counter()
    comp = _compiled(task)
    world = comp.world
    shown = task.instruction if instruction is None else instruction
    reference = mode is Mode.REFERENCE
    steps: list[StepRecord] = []
    state = world.initial
    visited: list[State] = [state]
    executed: list[str] = []
    canon: list[Action] = []
    before: list[State] = []
    prev_action: str | None = None
    prev_ok: bool | None = None
    feedback: str | None = None
    agent_seconds = 0.0
    error: str | None = None
    end: EndReason | None = None
    attempts = 0
    wire: tuple[tuple[str, ...], tuple[str, ...]] = (comp.nodes0, comp.edges0)

    def observe(graph: SceneGraph) -> tuple[SceneGraph, State]:
        nonlocal wire
        try:
            st = world.state_of(graph)
        except SceneGraphError as exc:
            raise ProtocolError(f"the simulator's graph does not match task {task.id}: {exc}") from None
        n, e = to_wire(graph)
        wire = (tuple(n), tuple(e))
        return graph, st

    try:
        graph, state = observe(env.reset(task))
        visited = [state]
    except InfrastructureError as exc:
        error, end = f"{INFRA_PREFIX}{type(exc).__name__}: {exc}", _end_for_infrastructure()
        graph = task.graph
    if end is None:
        try:
            t = time.perf_counter()
            agent.reset(shown, graph, task if agent.privileged else None)
            agent_seconds += time.perf_counter() - t
        except Exception as exc:
            error, end = f"{type(exc).__name__}: {exc}", EndReason.AGENT_ERROR
    while end is None:
        if (len(executed) if reference else attempts) >= budget:
            end = EndReason.STEP_LIMIT
            break
        nodes, edges = wire
        obs = Observation(task.id, shown, graph, len(executed), mode.value, prev_action, prev_ok,
                          None if reference else feedback, () if reference else tuple(executed))
        t = time.perf_counter()
        try:
            reply = agent.act(obs)
        except Exception as exc:
            agent_seconds += time.perf_counter() - t
            error = f"{type(exc).__name__}: {exc}"
            steps.append(StepRecord(attempts, nodes, edges, "", None, StepStatus.ERROR, message=error))
            end = EndReason.AGENT_ERROR
            break
        agent_seconds += time.perf_counter() - t
        if not isinstance(reply, str):
            error = f"agent {agent.name!r} replied {type(reply).__name__}, expected str"
            steps.append(StepRecord(attempts, nodes, edges, repr(reply), None, StepStatus.ERROR, message=error))
            end = EndReason.AGENT_ERROR
            break
        attempts += 1
        if reply_is_end(reply):
            steps.append(StepRecord(attempts - 1, nodes, edges, reply, None, StepStatus.END))
            end = EndReason.AGENT_END
            break
        text = extract_command(reply)
        if text is None:
            steps.append(StepRecord(attempts - 1, nodes, edges, reply, None, StepStatus.UNPARSEABLE, message=UNREADABLE))
            if reference:
                end = EndReason.UNPARSEABLE
                break
            prev_action, prev_ok, feedback = None, False, UNREADABLE
            continue
        act = world.resolve(parse_command(text))
        valid = isinstance(act, Action) and world.apply(state, act).ok
        if valid and isinstance(act, Action) and len(canon) >= 2 and act == canon[-2] and canon[-1] != act and (
                reference or state == before[-2]):
            msg = (f"A-B-A repetition: {world.text(act)!r} repeats the command two steps back after "
                   f"{world.text(canon[-1])!r}")
            steps.append(StepRecord(attempts - 1, nodes, edges, reply, text, StepStatus.REPETITION, None, msg))
            if reference:
                end = EndReason.REPETITION
                break
            prev_action, prev_ok, feedback = text, False, msg
            continue
        new_graph, new_state = graph, state
        try:
            out = env.step(text)
            if out.status.accepted:
                new_graph, new_state = observe(out.graph)
        except InfrastructureError as exc:
            error = f"{INFRA_PREFIX}{type(exc).__name__}: {exc}"
            steps.append(StepRecord(attempts - 1, nodes, edges, reply, text, StepStatus.ERROR, message=error))
            end = _end_for_infrastructure()
            break
        if not out.status.accepted:
            status = StepStatus.UNPARSEABLE if out.status is Outcome.UNPARSEABLE else StepStatus.REFUSED
            steps.append(StepRecord(attempts - 1, nodes, edges, reply, text, status, out.reason, out.message))
            if reference:
                end = EndReason.INVALID_COMMAND if status is StepStatus.REFUSED else EndReason.UNPARSEABLE
                break
            prev_action, prev_ok, feedback = text, False, out.message
            continue
        steps.append(StepRecord(attempts - 1, nodes, edges, reply, text, _status_for(out.status), None,
                                out.message))
        if isinstance(act, Action):
            before.append(state)
            canon.append(act)
        graph, state = new_graph, new_state
        visited.append(state)
        executed.append(text)
        ok = out.status is Outcome.EXECUTED
        prev_action, prev_ok, feedback = text, ok, None if ok else out.message
    t_score = time.perf_counter()
    rec = _finish(task, agent, comp, mode, seed, budget, shown, steps, end, state, visited, error,
                  t_start, t_score, agent_seconds)
    shown_nodes, shown_edges = wire
    if (set(shown_nodes), set(shown_edges)) != (set(rec.final_nodes), set(rec.final_edges)):
        rec = dataclasses.replace(rec, final_nodes=shown_nodes, final_edges=shown_edges)  # what the simulator showed
    return rec


__all__ = ["INFRA_PREFIX", "final_text", "run_env_episode"]
