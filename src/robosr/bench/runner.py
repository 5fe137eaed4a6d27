"""Closed-loop episodes: observation -> agent reply -> command -> world rules -> next observation.

Modes (:class:`~robosr.bench.records.Mode`):

* ``reference`` — GSR-bench's protocol (FORMAT.md §4): the agent sees the
  current graph and the previous executed action only (no history, no
  feedback); the first unparseable reply or refused command ends the episode;
  the budget counts executed commands (14 by default).
* ``feedback`` — a refused or unreadable command is refused with the reason
  message in ``obs.feedback`` and the agent continues; the budget counts
  attempts (20 by default).
* ``perturb`` — feedback semantics, plus a seeded displacement by the
  environment before each turn but the first (:mod:`robosr.bench.perturb`);
  the budget counts attempts (28 by default, room to repair perturbations).

Reading a reply.  The reply ends the episode (``END``) when the first line that
carries an ``Action:`` payload says ``END`` or, with no ``Action:`` line, the
first non-empty line is ``END``; otherwise the command is
:func:`~robosr.world.commands.extract_command` (first parseable ``Action:``
line, else first parseable line).  Names must match the scene exactly.

Repetition (A-B-A).  A valid command whose canonical form equals the executed
command two steps back, while the previous executed command differs, is
refused.  In ``reference`` mode that is the whole rule (GSR-bench's) and ends
the episode.  In ``feedback``/``perturb`` mode it is refused only when, in
addition, the state equals the state in which that command was issued two
steps back and no perturbation happened since (the agent's own B undid A, so A
again is a loop); re-doing an action after the environment undid it is
legitimate.  Invalid commands are reported as invalid, not as repetitions.

Per task the runner compiles the World, a :class:`~robosr.bench.render.StateRenderer`
and the goal's roles once (memoised per process, keyed by the task's identity;
:func:`clear_cache` empties the memo); per step it only renders the observed
state (graph + wire form, a few dictionary look-ups) and applies the rules.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robosr.agents.base import Agent, Observation
from robosr.bench.perturb import DEFAULT_PROBABILITY, perturb
from robosr.bench.records import EndReason, EpisodeRecord, Mode, Perturbation, StepRecord, StepStatus
from robosr.bench.render import StateRenderer
from robosr.errors import ConfigError
from robosr.schema.graph import SceneGraph
from robosr.schema.wire import to_wire
from robosr.tasks.gsr.judge import JudgeKind, official_score
from robosr.tasks.scoring import score_state
from robosr.world.commands import extract_command, parse_command
from robosr.world.goals import AnyOf, Assignment, Goal, GroundGoal, Located, ground
from robosr.world.model import Action, Outcome, State, World

if TYPE_CHECKING:
    from robosr.tasks.task import Task

_MEMO_LIMIT = 4096
_MEMO: dict[str, tuple[SceneGraph, Goal, _Compiled]] = {}


@dataclass(frozen=True, slots=True)
class _Compiled:
    world: World
    renderer: StateRenderer
    nodes0: tuple[str, ...]
    edges0: tuple[str, ...]
    subjects: tuple[str, ...]
    targets: tuple[str, ...]
    goal: GroundGoal


def _compiled(task: Task) -> _Compiled:
    hit = _MEMO.get(task.id)
    if hit is not None and hit[0] is task.graph and hit[1] is task.goal:
        return hit[2]
    world = World(task.graph)
    nodes, edges = to_wire(task.graph)
    subjects, targets = goal_roles(task.goal, task.graph)
    c = _Compiled(world, StateRenderer(world), tuple(nodes), tuple(edges), subjects, targets,
                  ground(task.goal, world))
    if len(_MEMO) >= _MEMO_LIMIT:
        _MEMO.clear()
    _MEMO[task.id] = (task.graph, task.goal, c)
    return c


def clear_cache() -> None:
    """Forget compiled tasks (benchmarks call it to measure cold episodes)."""
    _MEMO.clear()


DEFAULT_MAX_STEPS = {Mode.REFERENCE: 14, Mode.FEEDBACK: 20, Mode.PERTURB: 28}
UNREADABLE = "no command could be read from the reply; expected 'Action: <command>' or 'Action: END'"

_ACTION_PAYLOAD = re.compile(r"(?:^|\b)action\s*:\s*(.*)$", re.IGNORECASE)
_END = re.compile(r"^[\s*`'\"]*end[\s*`'\".!]*$", re.IGNORECASE)


def reply_is_end(reply: str) -> bool:
    """Whether a reply ends the episode (see the module docstring for the rule)."""
    lines = [ln.strip() for ln in reply.splitlines() if ln.strip()]
    for ln in lines:
        m = _ACTION_PAYLOAD.search(ln)
        if m:
            return bool(_END.match(m.group(1)))
    return bool(lines) and bool(_END.match(lines[0]))


def goal_roles(goal: Goal, initial: SceneGraph) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """``(subjects, targets)`` of the goal's placement conditions, in scene order."""
    subjects: set[str] = set()
    targets: set[str] = set()

    def walk(g: Goal) -> None:
        for c in g.conditions:
            if isinstance(c, Located):
                subjects.update((c.subject,) if isinstance(c.subject, str) else c.subject.resolve(initial))
                targets.update((c.target,) if isinstance(c.target, str) else c.target)
            elif isinstance(c, Assignment):
                for grp in c.groups:
                    subjects.update((grp,) if isinstance(grp, str) else grp.resolve(initial))
                targets.update(c.targets)
            elif isinstance(c, AnyOf):
                for alt in c.alternatives:
                    walk(alt)

    walk(goal)
    ids = initial.ids
    return tuple(n for n in ids if n in subjects), tuple(n for n in ids if n in targets)


def run_episode(
    task: Task,
    agent: Agent,
    *,
    mode: Mode | str = Mode.REFERENCE,
    seed: int = 0,
    max_steps: int | None = None,
    instruction: str | None = None,
    perturb_probability: float = DEFAULT_PROBABILITY,
) -> EpisodeRecord:
    """Run one episode; ``max_steps`` defaults to :data:`DEFAULT_MAX_STEPS` of the mode."""
    try:
        mode = Mode(mode)
    except ValueError:
        raise ConfigError(f"unknown mode {mode!r}; expected one of {[m.value for m in Mode]}") from None
    budget = DEFAULT_MAX_STEPS[mode] if max_steps is None else max_steps
    if budget < 1:
        raise ConfigError(f"max_steps must be >= 1, got {budget}")
    if not 0.0 <= perturb_probability <= 1.0:
        raise ConfigError(f"perturb probability must be in [0, 1], got {perturb_probability}")
    t_start = time.perf_counter()
    comp = _compiled(task)
    world = comp.world
    render = comp.renderer.render
    shown = task.instruction if instruction is None else instruction
    reference = mode is Mode.REFERENCE
    state = world.initial
    graph, nodes, edges = task.graph, comp.nodes0, comp.edges0
    graph_state = state
    visited: list[State] = [state]
    steps: list[StepRecord] = []
    executed: list[str] = []  # as written by the agent
    canon: list[Action] = []  # resolved actions (= canonical commands), for the repetition rule
    before: list[State] = []  # state in which each executed command was issued
    issued_at: list[int] = []  # perturbations so far when each executed command was issued
    perturbations = 0
    prev_action: str | None = None
    prev_ok: bool | None = None
    feedback: str | None = None
    agent_seconds = 0.0
    error: str | None = None
    end: EndReason | None = None
    attempts = 0
    try:
        t = time.perf_counter()
        agent.reset(shown, task.graph, task if agent.privileged else None)
        agent_seconds += time.perf_counter() - t
    except Exception as exc:
        error, end = f"{type(exc).__name__}: {exc}", EndReason.AGENT_ERROR
    while end is None:
        if (len(executed) if reference else attempts) >= budget:
            end = EndReason.STEP_LIMIT
            break
        pert: Perturbation | None = None
        if mode is Mode.PERTURB and attempts > 0:
            hit = perturb(world, state, seed=seed, task_id=task.id, turn=attempts, probability=perturb_probability)
            if hit is not None:
                state, pert = hit
                visited.append(state)
                perturbations += 1
        if state is not graph_state:
            graph, nodes, edges = render(state)
            graph_state = state
        obs = Observation(task.id, shown, graph, len(executed), mode.value, prev_action, prev_ok,
                          None if reference else feedback, () if reference else tuple(executed))
        t = time.perf_counter()
        try:
            reply = agent.act(obs)
        except Exception as exc:
            agent_seconds += time.perf_counter() - t
            error = f"{type(exc).__name__}: {exc}"
            steps.append(StepRecord(attempts, nodes, edges, "", None, StepStatus.ERROR,
                                    message=error, perturbation=pert))
            end = EndReason.AGENT_ERROR
            break
        agent_seconds += time.perf_counter() - t
        if not isinstance(reply, str):
            error = f"agent {agent.name!r} replied {type(reply).__name__}, expected str"
            steps.append(StepRecord(attempts, nodes, edges, repr(reply), None, StepStatus.ERROR,
                                    message=error, perturbation=pert))
            end = EndReason.AGENT_ERROR
            break
        attempts += 1
        if reply_is_end(reply):
            steps.append(StepRecord(attempts - 1, nodes, edges, reply, None, StepStatus.END,
                                    perturbation=pert))
            end = EndReason.AGENT_END
            break
        text = extract_command(reply)
        if text is None:
            steps.append(StepRecord(attempts - 1, nodes, edges, reply, None, StepStatus.UNPARSEABLE,
                                    message=UNREADABLE, perturbation=pert))
            if reference:
                end = EndReason.UNPARSEABLE
                break
            prev_action, prev_ok, feedback = None, False, UNREADABLE
            continue
        act = world.resolve(parse_command(text))
        out = act if isinstance(act, Outcome) else world.apply(state, act)
        if not out.ok:
            steps.append(StepRecord(attempts - 1, nodes, edges, reply, text, StepStatus.REFUSED,
                                    out.reason, out.message, pert))
            if reference:
                end = EndReason.INVALID_COMMAND
                break
            prev_action, prev_ok, feedback = text, False, out.message
            continue
        assert not isinstance(act, Outcome)
        c = act
        if len(canon) >= 2 and c == canon[-2] and canon[-1] != c and (
            reference or (state == before[-2] and issued_at[-2] == perturbations)
        ):
            msg = (f"A-B-A repetition: {world.text(c)!r} repeats the command two steps back after "
                   f"{world.text(canon[-1])!r}")
            steps.append(StepRecord(attempts - 1, nodes, edges, reply, text, StepStatus.REPETITION,
                                    None, msg, pert))
            if reference:
                end = EndReason.REPETITION
                break
            prev_action, prev_ok, feedback = text, False, msg
            continue
        steps.append(StepRecord(attempts - 1, nodes, edges, reply, text, StepStatus.EXECUTED,
                                None, out.message, pert))
        before.append(state)
        issued_at.append(perturbations)
        state = out.state
        visited.append(state)
        executed.append(text)
        canon.append(c)
        prev_action, prev_ok, feedback = text, True, None
    t_score = time.perf_counter()
    return _finish(task, agent, comp, mode, seed, budget, shown, steps, end, state, visited, error,
                   t_start, t_score, agent_seconds)


def _finish(task: Task, agent: Agent, comp: _Compiled, mode: Mode, seed: int, budget: int, shown: str,
            steps: list[StepRecord], end: EndReason, state: State, visited: list[State], error: str | None,
            t_start: float, t_score: float, agent_seconds: float) -> EpisodeRecord:
    world = comp.world
    if state == world.initial:
        final, nodes, edges = task.graph, comp.nodes0, comp.edges0
    else:
        final, nodes, edges = comp.renderer.render(state)
    scores = score_state(task, comp.goal, state, final)
    empty_selection = task.judge is not None and task.judge.kind is JudgeKind.MOVE_ALL and not task.judge.objects
    strict_any = scores.strict.success
    if not strict_any and not empty_selection:
        strict_any = any(comp.goal.satisfied(s) for s in visited)
    if task.judge is None:
        official_any = strict_any
    elif scores.official.success:
        official_any = True
    else:
        judge = task.judge
        official_any = any(
            official_score(judge, task.graph if s == world.initial else comp.renderer.render(s)[0]).success
            for s in dict.fromkeys(visited)
        )
    moved = tuple(
        (world.names[i], e.relation, e.object)
        for i in range(world.n)
        if state.loc[i] != world.initial.loc[i] and (e := world.location_edge(state, i)) is not None
    )
    t_end = time.perf_counter()
    return EpisodeRecord(
        task_id=task.id, number=task.number, suite=task.suite, level=task.level, family=task.family,
        agent=agent.name, privileged=bool(agent.privileged), mode=mode, seed=seed, max_steps=budget,
        instruction=shown, steps=tuple(steps), end_reason=end, final_nodes=nodes, final_edges=edges,
        official_progress=float(scores.official.progress), official_success=bool(scores.official.success),
        strict_progress=float(scores.strict.progress), strict_success=bool(scores.strict.success),
        official_met_any_step=bool(official_any), strict_met_any_step=bool(strict_any),
        goal_subjects=comp.subjects, goal_targets=comp.targets, moved=moved, error=error,
        seconds=t_end - t_start, agent_seconds=agent_seconds, scoring_seconds=t_end - t_score,
    )


def run_benchmark(
    tasks: Sequence[Task],
    agent_name: str,
    agent_options: Mapping[str, Any] | None = None,
    *,
    mode: Mode | str = Mode.REFERENCE,
    seed: int = 0,
    workers: int = 1,
    out_dir: str | Path,
    instructions: Mapping[int, str] | None = None,
    max_steps: int | None = None,
    perturb_probability: float = DEFAULT_PROBABILITY,
    on_episode: Callable[[EpisodeRecord], None] | None = None,
    plots: bool = False,
) -> dict[str, Any]:
    """Run (or resume) a benchmark into ``out_dir`` and return the summary (also ``summary.json``)."""
    from robosr.bench.parallel import execute

    return execute(tasks, agent_name, dict(agent_options or {}), mode=mode, seed=seed, workers=workers,
                   out_dir=out_dir, instructions=instructions, max_steps=max_steps,
                   perturb_probability=perturb_probability, on_episode=on_episode, plots=plots)


def with_instructions(tasks: Iterable[Task], instructions: Mapping[int, str] | None) -> list[tuple[Task, str | None]]:
    """Pair each task with the instruction shown to its agent (``None``: the task's own)."""
    out = []
    for t in tasks:
        shown = None
        if instructions and t.number is not None and t.number in instructions:
            shown = instructions[t.number]
        out.append((t, shown))
    return out


__all__ = ["DEFAULT_MAX_STEPS", "clear_cache", "goal_roles", "reply_is_end", "run_benchmark", "run_episode",
           "with_instructions"]
