"""A domain's closed loop: :class:`DomainEnvironment` (the runner's Environment seam) and a small episode loop.

The environment owns the true :class:`DState`, parses and applies commands under
the domain's rules and answers with the shared outcome taxonomy
(:class:`robosr.bench.env.Outcome`): a refusal's ``reason`` is a
:class:`~robosr.bench.env.DomainReason`, one of the codes the domain declares, and an
accepted command's effect note maps to an outcome as the domain's ``notes`` say (the
``gsr`` domain: ``no_effect`` and ``no_completion`` = timeout); without a mapping, a
command that changes nothing is ``no_effect``.  Agents: ``planner`` (A* to the evaluator's goal
from what it observes, replanning after any surprise), ``goal-planner`` (the same, with the goal
read from the instruction alone) and ``random`` (a uniformly drawn grounded action: the floor).
"""

from __future__ import annotations

import random
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from robosr.bench.env import DomainReason, Outcome, StepOutcome
from robosr.domains.goals import DGoal
from robosr.domains.search import plan
from robosr.domains.spec import Domain
from robosr.domains.tasks import DomainTask
from robosr.domains.world import DAction, DomainWorld, DState
from robosr.errors import CommandParseError, ConfigError, DomainError, InstructionError
from robosr.schema.graph import SceneGraph


class DomainEnvironment:
    """Symbolic environment of one domain; ``profile`` is ``domain:<name>``."""

    def __init__(self, domain: Domain) -> None:
        self.domain = domain
        self.profile = domain.profile
        self.world: DomainWorld | None = None
        self.state: DState | None = None
        self.last_reason: str | None = None
        self._codes = domain.reason_codes

    def reset(self, task: DomainTask) -> SceneGraph:
        self.world = task.world(self.domain)
        self.state = self.world.initial
        return self.world.to_graph(self.state)

    def _live(self) -> tuple[DomainWorld, DState]:
        if self.world is None or self.state is None:
            raise ConfigError("DomainEnvironment.step/observe before reset")
        return self.world, self.state

    def observe(self) -> SceneGraph:
        w, s = self._live()
        return w.to_graph(s)

    def step(self, command: str) -> StepOutcome:
        w, s = self._live()
        self.last_reason = None
        try:
            act = w.resolve(command, s)
        except CommandParseError as exc:
            self.last_reason = "unparseable"
            return StepOutcome(Outcome.UNPARSEABLE, None, w.to_graph(s), None, exc.reason)
        out = act if not isinstance(act, DAction) else w.apply(s, act)
        if not out.ok:
            self.last_reason = out.reason
            return StepOutcome(Outcome.REFUSED, command, w.to_graph(s), self.reason(out.reason), out.message)
        notes = self.domain.notes
        if out.note is not None and out.note in notes:
            status = Outcome(notes[out.note])
        else:
            status = Outcome.NO_EFFECT if out.state == s and not notes else Outcome.EXECUTED
        self.state = out.state
        return StepOutcome(status, command, w.to_graph(out.state), None, out.message)

    def reason(self, code: str | None) -> DomainReason:
        """The typed reason of a refusal; a code the domain does not declare is a bug in the domain."""
        if code is None or code not in self._codes:
            raise DomainError(f"{self.domain.source}: refusal reason {code!r} is not declared by domain "
                              f"{self.domain.name!r} (declared: {sorted(self._codes)})")
        return DomainReason(code)

    def close(self) -> None:
        self.world = self.state = None


# -- agents ------------------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Turn:
    """What an agent sees each turn; ``goal`` is the evaluator's (only the oracle ``planner`` reads it)."""

    world: DomainWorld
    instruction: str
    goal: DGoal
    observed: SceneGraph
    history: tuple[str, ...]


Agent = Callable[[Turn], str | None]  # None: done


def planner_agent(*, from_instruction: bool = False) -> Agent:
    """Plans optimally from the observed scene; replans whenever the observation is not the predicted one.
    With ``from_instruction`` (the ``goal-planner``) the goal is read from the instruction
    (:func:`robosr.domains.interpret.interpret`) instead of taken from the evaluator."""
    expected: dict[str, object] = {}

    def act(turn: Turn) -> str | None:
        world = turn.world
        s = world.state_of(turn.observed)
        if from_instruction:
            if "goal" not in expected:
                from robosr.domains.interpret import interpret

                expected["goal"] = interpret(turn.instruction, world, s)
            goal = expected["goal"]
            assert isinstance(goal, DGoal)
        else:
            goal = turn.goal
        if goal.satisfied(world, s):
            return None
        queue = expected.get("queue")
        if not isinstance(queue, list) or expected.get("state") != s or not queue:
            result = plan(world, goal, s)
            if not result.solved:
                return None
            queue = list(result.actions)
        a = queue.pop(0)
        expected["queue"], expected["state"] = queue, world.apply(s, a).state
        return world.text(a)

    return act


def random_agent(seed: int = 0) -> Agent:
    rng = random.Random(seed)

    def act(turn: Turn) -> str | None:
        world = turn.world
        if turn.goal.satisfied(world, world.state_of(turn.observed)):
            return None
        return world.text(rng.choice(world.ground_actions()))

    return act


AGENTS: dict[str, Callable[[int], Agent]] = {
    "planner": lambda seed: planner_agent(),
    "goal-planner": lambda seed: planner_agent(from_instruction=True),
    "random": random_agent,
}


@dataclass(frozen=True, slots=True)
class DomainStep:
    command: str | None
    status: str
    reason: DomainReason | None
    message: str


@dataclass(frozen=True, slots=True)
class DomainEpisode:
    task: str
    agent: str
    profile: str
    success: bool
    progress: float
    steps: tuple[DomainStep, ...]
    optimal: int | None
    seconds: float
    unmet: tuple[str, ...] = field(default_factory=tuple)
    agent_error: str | None = None  # the agent gave up (e.g. an instruction it cannot read)

    def to_json(self) -> dict[str, object]:
        return {"format": "robosr.domain_episode", "version": 1, "task": self.task, "agent": self.agent,
                "profile": self.profile, "success": self.success, "progress": round(self.progress, 6),
                "steps": [{"command": s.command, "status": s.status, "reason": s.reason.value if s.reason else None,
                           "message": s.message}
                          for s in self.steps],
                "executed": sum(s.status == Outcome.EXECUTED for s in self.steps), "optimal": self.optimal,
                "unmet": list(self.unmet), "agent_error": self.agent_error, "seconds": round(self.seconds, 6)}


def run_episode(env: DomainEnvironment, task: DomainTask, agent: Agent, agent_name: str,
                max_steps: int = 30) -> DomainEpisode:
    t0 = time.perf_counter()
    observed = env.reset(task)
    world = env.world
    assert world is not None
    goal = task.goal(world)
    history: list[str] = []
    steps: list[DomainStep] = []
    agent_error = None
    for _ in range(max_steps):
        try:
            command = agent(Turn(world, task.instruction, goal, observed, tuple(history)))
        except InstructionError as exc:
            agent_error = str(exc)
            break
        if command is None:
            break
        out = env.step(command)
        steps.append(DomainStep(command, out.status.value,
                                out.reason if isinstance(out.reason, DomainReason) else None, out.message))
        observed = out.graph
        if out.status is Outcome.EXECUTED:
            history.append(command)
    final = env.state
    assert final is not None
    ev = goal.evaluate(world, final)
    env.close()
    return DomainEpisode(task.id, agent_name, env.profile, all(c.met for c in ev),
                         sum(c.met for c in ev) / len(ev) if ev else 1.0, tuple(steps), task.optimal,
                         time.perf_counter() - t0, tuple(c.description for c in ev if not c.met), agent_error)


def run_suite(domain: Domain, tasks: list[DomainTask], agent: str, *, seed: int = 0,
              max_steps: int = 30) -> list[DomainEpisode]:
    if agent not in AGENTS:
        raise ConfigError(f"unknown domain agent {agent!r}; known: {sorted(AGENTS)}")
    env = DomainEnvironment(domain)
    return [run_episode(env, t, AGENTS[agent](seed + i), agent, max_steps) for i, t in enumerate(tasks)]


def summarize(episodes: list[DomainEpisode]) -> dict[str, object]:
    """Success rate, mean progress and plan efficiency (optimal / executed commands, over successes)."""
    n = len(episodes)
    ok = [e for e in episodes if e.success]
    eff = [e.optimal / max(1, sum(s.status == Outcome.EXECUTED for s in e.steps)) if e.optimal else 1.0
           for e in ok if e.optimal is not None]
    return {"episodes": n, "success_rate": round(len(ok) / n, 6) if n else None,
            "mean_progress": round(sum(e.progress for e in episodes) / n, 6) if n else None,
            "efficiency": round(sum(eff) / len(eff), 6) if eff else None,
            "refused": sum(s.status == Outcome.REFUSED for e in episodes for s in e.steps)}


__all__ = ["AGENTS", "DomainEnvironment", "DomainEpisode", "DomainStep", "Turn", "planner_agent", "random_agent",
           "run_episode", "run_suite", "summarize"]
