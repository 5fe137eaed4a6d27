"""One closed-loop episode of the standard runner through a :class:`~robosr.ros.env.RosEnvironment`.

The runner's own loops (:mod:`robosr.bench.runner`: the reference protocol
under ``gsr``, feedback under either profile) drive the ROS environment, which
is a :class:`~robosr.bench.symbolic.SymbolicEnvironment` whose state is what
the simulator shows; scoring is the runner's :func:`~robosr.bench.runner.finish_episode`.
So the record is the in-process runner's record whenever the simulator agrees
with the world model.  What this adds is the machinery's failures: an
:class:`~robosr.errors.InfrastructureError` while waiting for the task or
during a command ends the episode as ``infrastructure`` (unfinished, not the
agent's, re-run on resume), with an ``error`` step for the turn that failed.
In ground-truth mode (a perceiving simulator) the agent's view is
:class:`~robosr.ros.observed.RosObservation`, the runner's ``observe=`` seam, so
the records are those of the in-process ``--observe perception`` runner; the
world's displacements are put on the steps whose observation followed them.
"""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING

from robosr.bench import runner as R
from robosr.bench.records import EndReason, EpisodeRecord, Mode, StepRecord, StepStatus
from robosr.bench.symbolic import SymbolicEnvironment
from robosr.errors import ConfigError, InfrastructureError

if TYPE_CHECKING:
    from robosr.agents.base import Agent
    from robosr.ros.env import RosEnvironment
    from robosr.tasks.task import Task

def final_text(rec: EpisodeRecord) -> str:
    """The agent's final text for ``/agent_over`` (its END reply, or why the episode stopped)."""
    last = rec.steps[-1] if rec.steps else None
    if last is not None and last.status is StepStatus.END:
        return last.reply.strip() or "END"
    return f"Episode ended: {rec.end_reason.value}" + (f" ({rec.error})" if rec.error else "")


def _infra(exc: InfrastructureError) -> str:
    return f"{type(exc).__name__}: {exc}"


def run_env_episode(task: Task, agent: Agent, env: RosEnvironment, *, mode: Mode | str = Mode.REFERENCE,
                    seed: int = 0, max_steps: int | None = None, instruction: str | None = None) -> EpisodeRecord:
    """Run one episode of ``task`` through ``env`` (``env.reset`` is called here), under ``env.profile``."""
    mode = Mode(mode)
    if mode is Mode.PERTURB:
        raise ConfigError("perturb mode needs the in-process world model; over ROS the world itself "
                          "perturbs (use reference or feedback)")
    if R.resolve_profile(mode, env.profile) is not env.profile:  # pragma: no cover - resolve_profile raises
        raise ConfigError(f"mode {mode.value} cannot run under profile {env.profile.value}")
    budget = R.DEFAULT_MAX_STEPS[mode] if max_steps is None else max_steps
    if budget < 1:
        raise ConfigError(f"max_steps must be >= 1, got {budget}")
    t_start = time.perf_counter()
    shown = task.instruction if instruction is None else instruction
    error: str | None = None
    try:
        env.reset(task)
    except InfrastructureError as exc:
        error = _infra(exc)
        SymbolicEnvironment.reset(env, task)  # the task's own initial state, for an unscored record
    observe = None
    if error is None and env.ground_truth:
        from robosr.ros.observed import RosObservation

        observe = RosObservation(env)
    try:
        run = R.EpisodeRun(task, agent, env, mode, shown, budget, seed, 0.0, observe)
    except InfrastructureError as exc:  # the first perceived graph never came
        error = _infra(exc)
        run = R.EpisodeRun(task, agent, env, mode, shown, budget, seed, 0.0)
    if error is not None:
        run.error, run.end = error, EndReason.INFRASTRUCTURE
    else:
        R.reset_agent(run, task.graph if run.session is None else run.session.first)
    if run.end is None:
        loop = R.reference_loop if mode is Mode.REFERENCE else R.robosr_loop
        try:
            loop(run)
        except InfrastructureError as exc:  # raised by env.step: the turn in progress has no record yet
            run.error, run.end = _infra(exc), EndReason.INFRASTRUCTURE
            _, nodes, edges = env.view()
            run.steps.append(StepRecord(len(run.steps), nodes, edges, "", env.last_command, StepStatus.ERROR,
                                        message=run.error))
    perturbations = getattr(run.session, "perturbations", None)
    if perturbations:
        run.steps = [dataclasses.replace(s, perturbation=perturbations[s.index]) if s.index in perturbations else s
                     for s in run.steps]
    return R.finish_episode(run, t_start, time.perf_counter())


__all__ = ["final_text", "run_env_episode"]
