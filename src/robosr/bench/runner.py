"""Closed-loop episodes: observation -> agent reply -> command -> environment -> next observation.

The runner drives an :class:`~robosr.bench.env.Environment` (by default the
:class:`~robosr.bench.symbolic.SymbolicEnvironment`) and records one
:class:`~robosr.bench.records.StepRecord` per agent turn with the one outcome
taxonomy (executed / refused / unparseable / repeated / no_effect / timeout).

Modes (:class:`~robosr.bench.records.Mode`):

* ``reference`` — GSR-bench's protocol exactly (FORMAT.md §4), always under the
  ``gsr`` profile: the agent sees the current graph and what happened to its
  previous command, no history; the reply goes through the benchmark's reply
  parser (:func:`robosr.world.gsr.reply_command`) — no matching piece ends the
  episode, and so does the first command the validator refuses; a command
  equal to the one before last (A-B-A) or a 6th identical one in a row is not
  executed and does **not** end the episode (the guard resets after firing);
  ``no_effect``/``timeout`` commands are reported as timed out and the episode
  goes on; the budget is 14 agent turns (repetitions and timeouts count).
* ``feedback`` — robosr's lenient reading of the reply; a refused or unreadable
  command is reported with the reason in ``obs.feedback`` and the agent
  continues; the budget counts attempts (20 by default).
* ``perturb`` — feedback semantics, plus a seeded displacement by the
  environment before each turn but the first (:mod:`robosr.bench.perturb`);
  the budget counts attempts (28 by default).

Feedback and perturb modes run under ``profile`` ``robosr`` (default) or
``gsr``; the profile is told to the agent at ``reset`` and recorded.

Repetition in feedback/perturb modes: a valid command whose canonical form
equals the executed command two steps back, while the previous one differs,
is refused only when the state also equals the state in which it was issued
two steps back and no perturbation happened since (the agent's own B undid
A); re-doing an action after the environment undid it is legitimate.

Other environments: ``env=`` runs the episode through any environment that offers the
symbolic environment's surface (``view``/``step_action``/``state``/``world``); a declarative
domain's :class:`~robosr.domains.env.DomainEnvironment` reads replies with the domain's own
command parser (``extract``/``read_command``), checks the mode (``check_mode``: feedback only)
and scores the episode under the domain's goal (``finish_episode``), so its records, metrics,
resumable outputs and tables are those of every other run.

Failures of the machinery (:class:`~robosr.errors.InfrastructureError` from the
agent's endpoint or the environment) end the episode as ``infrastructure``:
unfinished, never scored as the agent's, re-run on resume.
:class:`~robosr.errors.EndpointConfigError` stops the run.
"""

from __future__ import annotations

import dataclasses
import inspect
import re
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robosr.agents.base import Agent, Observation
from robosr.bench.env import Outcome as EnvOutcome
from robosr.bench.perturb import DEFAULT_PROBABILITY, perturb
from robosr.bench.records import (
    Corruption,
    EndReason,
    EpisodeRecord,
    Mode,
    Perturbation,
    StepRecord,
    StepStatus,
    Usage,
)
from robosr.bench.symbolic import SymbolicEnvironment
from robosr.bench.symbolic import clear_cache as _clear_compiled
from robosr.errors import ConfigError, EndpointConfigError, InfrastructureError, RobosrError
from robosr.schema.graph import SceneGraph
from robosr.schema.wire import to_wire
from robosr.tasks.gsr.judge import JudgeKind, official_score
from robosr.tasks.scoring import score_state
from robosr.world import gsr
from robosr.world.commands import extract_command, parse_command
from robosr.world.goals import AnyOf, Assignment, Goal, Located
from robosr.world.model import Outcome, State
from robosr.world.profiles import Profile, profile_of

if TYPE_CHECKING:
    from robosr.bench.corrupt import Corruptor
    from robosr.tasks.task import Task

def clear_cache() -> None:
    """Forget compiled tasks (benchmarks call it to measure cold episodes)."""
    _clear_compiled()


DEFAULT_MAX_STEPS = {Mode.REFERENCE: 14, Mode.FEEDBACK: 20, Mode.PERTURB: 28}
UNREADABLE = "no command could be read from the reply (expected one line 'Action: <command>', or END to stop)"
GSR_UNREADABLE = "no piece of the reply matches GSR-bench's command forms (reference reply parser)"
TIMED_OUT = "The action '{cmd}' timed out waiting for completion signal."

# An "Action:" right after a quote mark is quoted (a reply citing the refusal text "expected 'Action: END'"),
# not the agent's own action line.
_ACTION_PAYLOAD = re.compile(r"(?:^|\b)(?<!['\"\u2018\u201c])action\s*:\s*(.*)$", re.IGNORECASE)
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


def accepts_profile(agent: Agent) -> bool:
    try:
        params = inspect.signature(agent.reset).parameters
    except (TypeError, ValueError):
        return False
    return "profile" in params or any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())


def run_episode(
    task: Task,
    agent: Agent,
    *,
    mode: Mode | str = Mode.REFERENCE,
    seed: int = 0,
    max_steps: int | None = None,
    instruction: str | None = None,
    perturb_probability: float = DEFAULT_PROBABILITY,
    profile: Profile | str | None = None,
    observe: Any = None,
    env: Any = None,
) -> EpisodeRecord:
    """Run one episode; ``max_steps`` defaults to :data:`DEFAULT_MAX_STEPS` of the mode, ``profile`` to
    ``gsr`` in reference mode (the only profile it allows) and ``robosr`` otherwise.  ``observe`` is
    what the agent sees instead of the true graph: a :class:`~robosr.bench.corrupt.Corruptor`
    (``--observe corrupted``) or a :class:`robosr.sim.observer.Perception` (``--observe perception``:
    render -> perceive -> belief; the agent's names are grounded back to true objects by place).
    The world and the scores stay on the true state.  ``env``: another environment to drive (see the
    module docstring; ``profile`` is then the environment's own)."""
    try:
        mode = Mode(mode)
    except ValueError:
        raise ConfigError(f"unknown mode {mode!r}; expected one of {[m.value for m in Mode]}") from None
    if env is None:
        env = SymbolicEnvironment(resolve_profile(mode, profile))
    else:
        check = getattr(env, "check_mode", None)
        if check is not None:
            check(mode)
    budget = DEFAULT_MAX_STEPS[mode] if max_steps is None else max_steps
    if budget < 1:
        raise ConfigError(f"max_steps must be >= 1, got {budget}")
    if not 0.0 <= perturb_probability <= 1.0:
        raise ConfigError(f"perturb probability must be in [0, 1], got {perturb_probability}")
    t_start = time.perf_counter()
    env.reset(task)
    shown = task.instruction if instruction is None else instruction
    loop = reference_loop if mode is Mode.REFERENCE else robosr_loop
    run = EpisodeRun(task, agent, env, mode, shown, budget, seed, perturb_probability, observe)
    if run.session is not None:
        first = run.session.first
    elif observe is None:
        first = task.graph
    else:
        first = observe.observe(task.graph, seed=seed, task_id=task.id, turn=0)[0]
    reset_agent(run, first)
    if run.end is None:
        loop(run)
    t_score = time.perf_counter()
    return finish_episode(run, t_start, t_score)


def reset_agent(run: EpisodeRun, first: SceneGraph) -> None:
    """Start the agent's episode on its first observation, told the profile if it takes one; a failure
    ends the run (infrastructure or the agent's error; a configuration error propagates)."""
    agent, task = run.agent, run.task
    try:
        t = time.perf_counter()
        priv = task if agent.privileged else None
        if accepts_profile(agent):
            agent.reset(run.shown, first, priv, profile=str(run.env.profile))  # type: ignore[call-arg]
        else:
            agent.reset(run.shown, first, priv)
        run.agent_seconds += time.perf_counter() - t
    except EndpointConfigError:
        raise
    except InfrastructureError as exc:
        run.error, run.end = f"{type(exc).__name__}: {exc}", EndReason.INFRASTRUCTURE
    except Exception as exc:
        run.error, run.end = f"{type(exc).__name__}: {exc}", EndReason.AGENT_ERROR


def _goal_parse(agent: Agent, task: Task) -> tuple[str | None, str | None]:
    """A goal-parsing agent's parse (``goal_parse``, or a plain ``parsed_goal`` text) and its goal
    accuracy against the evaluator's goal (separates Goal Understanding Errors from planning ones)."""
    gp = getattr(agent, "goal_parse", None)
    if gp is None:
        parsed = getattr(agent, "parsed_goal", None)
        return (parsed if isinstance(parsed, str) else None), None
    from robosr.bench.goal_accuracy import goal_accuracy

    text = gp.text if gp.ok else f"refused ({gp.reason.value if gp.reason else 'no reason'}): {gp.detail}"
    try:
        match = goal_accuracy(gp.goal, task.goal, task.graph).match.value
    except RobosrError:
        match = None
    return text, match


def resolve_profile(mode: Mode, profile: Profile | str | None) -> Profile:
    """The profile an episode of ``mode`` runs under (reference mode is GSR-bench's: ``gsr`` only)."""
    if mode is Mode.REFERENCE:
        prof = profile_of(profile, Profile.GSR)
        if prof is not Profile.GSR:
            raise ConfigError("reference mode is GSR-bench's own protocol and runs under the 'gsr' profile; "
                              "use --mode feedback or perturb for the 'robosr' profile")
        return prof
    return profile_of(profile, Profile.ROBOSR)


class EpisodeRun:
    """Mutable state of one episode (the loops below fill it in)."""

    __slots__ = ("agent", "agent_seconds", "budget", "corruptions", "end", "env", "error", "mode", "observe", "p",
                 "pending_usage", "seed", "session", "shown", "steps", "task", "visited")

    def __init__(self, task: Task, agent: Agent, env: SymbolicEnvironment, mode: Mode, shown: str, budget: int,
                 seed: int, p: float, observe: Any = None) -> None:
        self.task, self.agent, self.env, self.mode, self.shown = task, agent, env, mode, shown
        self.budget, self.seed, self.p, self.observe = budget, seed, p, observe
        start = getattr(observe, "start", None)  # a stateful observation model opens a session per episode
        self.session: Any = start(task, str(env.profile), seed) if start is not None else None
        self.corruptions: dict[int, Corruption] = {}  # turn index -> what its observation damaged
        self.steps: list[StepRecord] = []
        assert env.state is not None
        self.visited: list[State] = [env.state]
        self.agent_seconds = 0.0
        self.error: str | None = None
        self.end: EndReason | None = None
        self.pending_usage: Usage | None = None  # tokens of the last turn, attached to its step record

    def attach_usage(self) -> None:
        """Put the last turn's token usage on its step record (each turn appends exactly one)."""
        if self.pending_usage is not None and self.steps:
            self.steps[-1] = dataclasses.replace(self.steps[-1], usage=self.pending_usage)
        self.pending_usage = None

    def view(self, turn: int) -> tuple[SceneGraph, tuple[str, ...], tuple[str, ...]]:
        """What the agent is shown at ``turn``: the true view, or its corruption (kept for the step record)."""
        graph, nodes, edges = self.env.view()
        if self.observe is None:
            return graph, nodes, edges
        if self.session is not None:
            shown = self.session.frame(graph, fresh=turn > 0)
            n, e = to_wire(shown)
            if (tuple(n), tuple(e)) != (nodes, edges):
                self.corruptions[turn] = Corruption(("perceived",), nodes, edges)
            return shown, tuple(n), tuple(e)
        shown, ops = self.observe.observe(graph, seed=self.seed, task_id=self.task.id, turn=turn)
        if not ops:
            return graph, nodes, edges
        self.corruptions[turn] = Corruption(ops, nodes, edges)
        n, e = to_wire(shown)
        return shown, tuple(n), tuple(e)

    def ground(self, text: str) -> str:
        """The agent's command in true names (perception grounds perceived names by place)."""
        return text if self.session is None else self.session.ground(text)

    def executed(self, text: str) -> None:
        if self.session is not None:
            self.session.executed(text)

    def ask(self, obs: Observation, index: int, nodes: tuple[str, ...], edges: tuple[str, ...],
            pert: Perturbation | None) -> str | None:
        """The agent's reply, or ``None`` after recording why there is none (the episode ends)."""
        self.attach_usage()
        t = time.perf_counter()
        try:
            reply = self.agent.act(obs)
        except EndpointConfigError:
            raise
        except Exception as exc:
            self.agent_seconds += time.perf_counter() - t
            self.error = f"{type(exc).__name__}: {exc}"
            self.steps.append(StepRecord(index, nodes, edges, "", None, StepStatus.ERROR, message=self.error,
                                         perturbation=pert))
            self.end = EndReason.INFRASTRUCTURE if isinstance(exc, InfrastructureError) else EndReason.AGENT_ERROR
            return None
        self.agent_seconds += time.perf_counter() - t
        u = getattr(self.agent, "last_usage", None)
        if u is not None:
            self.pending_usage = Usage(int(getattr(u, "prompt_tokens", 0) or 0),
                                       int(getattr(u, "completion_tokens", 0) or 0))
        if not isinstance(reply, str):
            self.error = f"agent {self.agent.name!r} replied {type(reply).__name__}, expected str"
            self.steps.append(StepRecord(index, nodes, edges, repr(reply), None, StepStatus.ERROR,
                                         message=self.error, perturbation=pert))
            self.end = EndReason.AGENT_ERROR
            return None
        return reply


_STATUS = {EnvOutcome.EXECUTED: StepStatus.EXECUTED, EnvOutcome.NO_EFFECT: StepStatus.NO_EFFECT,
           EnvOutcome.TIMEOUT: StepStatus.TIMEOUT, EnvOutcome.REFUSED: StepStatus.REFUSED,
           EnvOutcome.UNPARSEABLE: StepStatus.UNPARSEABLE, EnvOutcome.REPEATED: StepStatus.REPEATED}
REPEAT_RUN = 6  # the 6th identical command in a row is refused by GSR-bench's guard


def reference_loop(run: EpisodeRun) -> None:
    """GSR-bench's reference protocol (see the module docstring)."""
    env = run.env
    guard: list[str] = []  # parsed commands since the guard last fired
    prev: str | None = None
    prev_status: str | None = None
    executed: list[str] = []
    turn = 0
    while True:
        if turn >= run.budget:
            run.end = EndReason.STEP_LIMIT
            return
        graph, nodes, edges = run.view(turn)
        obs = Observation(run.task.id, run.shown, graph, len(executed), run.mode.value, prev,
                          None if prev_status is None else prev_status == StepStatus.EXECUTED, None, (),
                          prev_status, str(env.profile))
        reply = run.ask(obs, turn, nodes, edges, None)
        if reply is None:
            return
        turn += 1
        text = gsr.reply_command(reply)
        if text is None:
            status = StepStatus.END if reply_is_end(reply) else StepStatus.UNPARSEABLE
            run.steps.append(StepRecord(turn - 1, nodes, edges, reply, None, status,
                                        message="" if status is StepStatus.END else GSR_UNREADABLE))
            run.end = EndReason.AGENT_END if status is StepStatus.END else EndReason.UNPARSEABLE
            return
        if (len(guard) >= 2 and text == guard[-2] and text != guard[-1]) or (
            len(guard) >= REPEAT_RUN - 1 and all(g == text for g in guard[-(REPEAT_RUN - 1):])
        ):
            why = "is the same as the one before last" if text != guard[-1] else "was repeated"
            run.steps.append(StepRecord(turn - 1, nodes, edges, reply, text, StepStatus.REPEATED, None,
                                        f"The action \"{{'query': '{text}'}}\" {why}."))
            guard.clear()
            prev, prev_status = text, StepStatus.REPEATED.value
            continue
        guard.append(text)
        out = env.step(run.ground(text))
        status = _STATUS[out.status]
        run.steps.append(StepRecord(turn - 1, nodes, edges, reply, text, status, out.reason, out.message))
        if status is StepStatus.REFUSED or status is StepStatus.UNPARSEABLE:
            run.end = EndReason.INVALID_COMMAND
            return
        assert env.state is not None
        run.visited.append(env.state)
        if status is StepStatus.EXECUTED:
            executed.append(text)
            run.executed(text)
        prev, prev_status = text, status.value


def robosr_loop(run: EpisodeRun) -> None:
    """Feedback and perturb modes (see the module docstring)."""
    env, world, mode = run.env, run.env.world, run.mode
    # an environment with its own command language (a declarative domain) reads replies itself
    extract = getattr(env, "extract", None) or extract_command
    read = getattr(env, "read_command", None) or (lambda text: world.resolve(parse_command(text)))
    executed: list[str] = []
    canon: list[Any] = []  # resolved actions (= canonical commands), for the repetition rule
    before: list[State] = []  # state in which each executed command was issued
    issued_at: list[int] = []  # perturbations so far when each executed command was issued
    perturbations = 0
    prev_action: str | None = None
    prev_ok: bool | None = None
    prev_status: str | None = None
    feedback: str | None = None
    attempts = 0
    while True:
        if attempts >= run.budget:
            run.end = EndReason.STEP_LIMIT
            return
        state = env.state
        assert state is not None
        pert: Perturbation | None = None
        if mode is Mode.PERTURB and attempts > 0:
            hit = perturb(world, state, seed=run.seed, task_id=run.task.id, turn=attempts, probability=run.p)
            if hit is not None:
                state, pert = hit
                env.set_state(state)
                run.visited.append(state)
                perturbations += 1
        graph, nodes, edges = run.view(attempts)
        obs = Observation(run.task.id, run.shown, graph, len(executed), mode.value, prev_action, prev_ok,
                          feedback, tuple(executed), prev_status, str(env.profile))
        reply = run.ask(obs, attempts, nodes, edges, pert)
        if reply is None:
            return
        attempts += 1
        if reply_is_end(reply):
            run.steps.append(StepRecord(attempts - 1, nodes, edges, reply, None, StepStatus.END, perturbation=pert))
            run.end = EndReason.AGENT_END
            return
        text = extract(reply)
        if text is None:
            run.steps.append(StepRecord(attempts - 1, nodes, edges, reply, None, StepStatus.UNPARSEABLE,
                                        message=UNREADABLE, perturbation=pert))
            prev_action, prev_ok, prev_status, feedback = None, False, StepStatus.UNPARSEABLE.value, UNREADABLE
            continue
        act = read(run.ground(text))
        if isinstance(act, Outcome) or getattr(act, "ok", None) is False:  # names not in the scene
            out = env.step_action(act, text)
        else:
            c = act
            if len(canon) >= 2 and c == canon[-2] and canon[-1] != c and state == before[-2] \
                    and issued_at[-2] == perturbations:
                msg = (f"A-B-A repetition: {world.text(c)!r} repeats the command two steps back after "
                       f"{world.text(canon[-1])!r}")
                run.steps.append(StepRecord(attempts - 1, nodes, edges, reply, text, StepStatus.REPEATED,
                                            None, msg, pert))
                prev_action, prev_ok, prev_status, feedback = text, False, StepStatus.REPEATED.value, msg
                continue
            out = env.step_action(act, text)
        status = _STATUS[out.status]
        run.steps.append(StepRecord(attempts - 1, nodes, edges, reply, text, status, out.reason, out.message, pert))
        if not status.accepted:
            prev_action, prev_ok, prev_status, feedback = text, False, status.value, out.message
            continue
        assert env.state is not None
        before.append(state)
        issued_at.append(perturbations)
        run.visited.append(env.state)
        executed.append(text)
        canon.append(act)
        if status is StepStatus.EXECUTED:
            run.executed(text)
        prev_action, prev_ok, prev_status = text, status is StepStatus.EXECUTED, status.value
        feedback = None if status is StepStatus.EXECUTED else TIMED_OUT.format(cmd=text)


def _with_corruptions(run: EpisodeRun) -> tuple[StepRecord, ...]:
    c = run.corruptions
    return tuple(dataclasses.replace(s, corruption=c[s.index]) if s.index in c else s for s in run.steps)


def finish_episode(run: EpisodeRun, t_start: float, t_score: float) -> EpisodeRecord:
    run.attach_usage()
    own = getattr(run.env, "finish_episode", None)
    if own is not None:  # an environment with its own goals (a declarative domain) scores itself
        rec: EpisodeRecord = own(run, t_start, t_score)
        return rec
    task, agent, env = run.task, run.agent, run.env
    comp = env.comp
    world = comp.world
    state = env.state
    assert state is not None and run.end is not None
    final, nodes, edges = (task.graph, comp.nodes0, comp.edges0) if state == world.initial else env.view()
    scores = score_state(task, comp.goal, state, final)
    empty_selection = task.judge is not None and task.judge.kind is JudgeKind.MOVE_ALL and not task.judge.objects
    strict_any = scores.strict.success
    if not strict_any and not empty_selection:
        strict_any = any(comp.goal.satisfied(s) for s in run.visited)
    if task.judge is None:
        official_any = strict_any
    elif scores.official.success:
        official_any = True
    else:
        judge = task.judge
        official_any = any(
            official_score(judge, task.graph if s == world.initial else comp.renderer.render(s)[0]).success
            for s in dict.fromkeys(run.visited)
        )
    moved = tuple(
        (world.names[i], e.relation, e.object)
        for i in range(world.n)
        if state.loc[i] != world.initial.loc[i] and (e := world.location_edge(state, i)) is not None
    )
    subjects, targets = goal_roles(task.goal, task.graph)
    parsed, match = _goal_parse(agent, task)
    t_end = time.perf_counter()
    return EpisodeRecord(
        task_id=task.id, number=task.number, suite=task.suite, level=task.level, family=task.family,
        agent=agent.name, privileged=bool(agent.privileged), mode=run.mode, seed=run.seed, max_steps=run.budget,
        instruction=run.shown, steps=_with_corruptions(run), end_reason=run.end, final_nodes=nodes, final_edges=edges,
        official_progress=None if scores.official.progress is None else float(scores.official.progress),
        official_success=bool(scores.official.success),
        strict_progress=float(scores.strict.progress or 0.0), strict_success=bool(scores.strict.success),
        official_met_any_step=bool(official_any), strict_met_any_step=bool(strict_any),
        goal_subjects=subjects, goal_targets=targets, moved=moved, error=run.error, profile=str(env.profile),
        parsed_goal=parsed, goal_match=match,
        seconds=t_end - t_start, agent_seconds=run.agent_seconds, scoring_seconds=t_end - t_score,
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
    profile: Profile | str | None = None,
    observe: Corruptor | None = None,
    env: Callable[[], Any] | None = None,
) -> dict[str, Any]:
    """Run (or resume) a benchmark into ``out_dir`` and return the summary (also ``summary.json``);
    ``env`` makes each episode's environment (a declarative domain's, see :func:`run_episode`)."""
    from robosr.bench.parallel import execute

    return execute(tasks, agent_name, dict(agent_options or {}), mode=mode, seed=seed, workers=workers,
                   out_dir=out_dir, instructions=instructions, max_steps=max_steps,
                   perturb_probability=perturb_probability, on_episode=on_episode, plots=plots, profile=profile,
                   observe=observe, env=env)


def with_instructions(tasks: Iterable[Task], instructions: Mapping[int, str] | None) -> list[tuple[Task, str | None]]:
    """Pair each task with the instruction shown to its agent (``None``: the task's own)."""
    out = []
    for t in tasks:
        shown = None
        if instructions and t.number is not None and t.number in instructions:
            shown = instructions[t.number]
        out.append((t, shown))
    return out


__all__ = ["DEFAULT_MAX_STEPS", "EpisodeRun", "accepts_profile", "reset_agent", "clear_cache", "finish_episode", "goal_roles",
           "reference_loop", "reply_is_end", "resolve_profile", "robosr_loop", "run_benchmark",
           "run_episode", "with_instructions"]
