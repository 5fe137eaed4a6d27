"""Agents of declarative domains (:mod:`robosr.domains`): ``domain-planner``, ``domain-goal-planner``,
``domain-random``.

They run in the standard runner against a :class:`~robosr.domains.env.DomainEnvironment` and find
their world model from the semantics profile they are told (``domain:<name>``, see
:func:`robosr.domains.load.load_domain`).  ``robosr bench domain --agent planner|goal-planner|random``
names them by their short names.

* ``domain-planner`` (privileged): A* to the evaluator's goal from the *observed* scene, replanning
  whenever the observation is not the one its plan predicted.
* ``domain-goal-planner``: the same, with the goal read from the instruction alone
  (:func:`robosr.domains.interpret.interpret`); ``parsed_dgoal`` is what the record's goal accuracy
  compares with the evaluator's goal.  An instruction it cannot read ends the episode with its reason.
* ``domain-random``: a uniformly drawn grounded action of the domain (the floor), END with
  ``end_probability``; seeded per episode.
"""

from __future__ import annotations

import random
from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from robosr.agents.base import AGENTS, AgentConfig, Observation
from robosr.errors import ConfigError, InstructionError
from robosr.prompts import END, robosr_action_answer
from robosr.schema.graph import SceneGraph

if TYPE_CHECKING:
    from robosr.domains.goals import DGoal
    from robosr.domains.world import DAction, DomainWorld, DState


def _world(profile: str, graph: SceneGraph) -> DomainWorld:
    from robosr.domains.load import PREFIX, load_domain
    from robosr.domains.world import DomainWorld

    if not profile.startswith(PREFIX):
        raise ConfigError(f"domain agents run under a domain profile ('domain:<name>'), got {profile!r}; "
                          "use 'robosr bench domain'")
    return DomainWorld(load_domain(profile), graph)


class _DomainAgent:
    name = "domain"
    privileged = False

    def __init__(self, max_expansions: int = 200_000) -> None:
        self.max_expansions = max_expansions
        self._world: DomainWorld | None = None
        self._goal: DGoal | None = None
        self._plan: deque[DAction] = deque()
        self._expected: DState | None = None
        self._instruction = ""
        self._task: Any = None
        self.replans = 0

    def reset(self, instruction: str, graph: SceneGraph, task: Any = None, *, profile: str = "") -> None:
        self._instruction, self._task = instruction, task
        self._world = self._goal = self._expected = None
        self._plan.clear()
        self.replans = 0
        if profile:
            self._start(profile, task.graph if task is not None else graph)

    def _start(self, profile: str, graph: SceneGraph) -> None:
        self._world = _world(profile, graph)
        self._goal = self._read_goal(self._world)

    def _read_goal(self, world: DomainWorld) -> DGoal | None:
        raise NotImplementedError  # pragma: no cover

    def _live(self, obs: Observation) -> DomainWorld:
        if self._world is None:  # reset without a profile (a replayed episode): the observation says it
            self._start(obs.profile, self._task.graph if self._task is not None else obs.graph)
        assert self._world is not None
        return self._world

    def act(self, obs: Observation) -> str:
        from robosr.domains.search import plan

        world = self._live(obs)
        goal = self._goal
        if goal is None:
            return robosr_action_answer(END, self._cannot())
        state = world.state_of(obs.graph)
        if goal.satisfied(world, state):
            return robosr_action_answer(END, "the goal holds in the observed scene")
        if state != self._expected or not self._plan:
            result = plan(world, goal, state, max_expansions=self.max_expansions)
            self.replans += 1
            if not result.solved:
                self._plan.clear()
                self._expected = None
                return robosr_action_answer(END, f"no plan reaches the goal from the observed scene "
                                                 f"({result.status.value})")
            self._plan = deque(result.actions)
        action = self._plan.popleft()
        out = world.apply(state, action)
        self._expected = out.state if out.ok else None
        return robosr_action_answer(world.text(action))

    def _cannot(self) -> str:
        return "no goal"


class DomainPlannerAgent(_DomainAgent):
    name = "domain-planner"
    privileged = True

    def _read_goal(self, world: DomainWorld) -> DGoal:
        if self._task is None:
            raise ConfigError("the domain-planner agent is privileged: reset() needs the task (its evaluator goal)")
        goal: DGoal = self._task.goal(world)
        return goal


class DomainGoalPlannerAgent(_DomainAgent):
    name = "domain-goal-planner"
    privileged = False

    def __init__(self, max_expansions: int = 200_000) -> None:
        super().__init__(max_expansions)
        self.parsed_dgoal: DGoal | None = None
        self.parsed_goal: str | None = None

    def reset(self, instruction: str, graph: SceneGraph, task: Any = None, *, profile: str = "") -> None:
        self.parsed_dgoal = self.parsed_goal = None
        super().reset(instruction, graph, None, profile=profile)  # not privileged: the task is never read

    def _read_goal(self, world: DomainWorld) -> DGoal | None:
        from robosr.domains.goals import goal_text
        from robosr.domains.interpret import interpret

        try:
            goal = interpret(self._instruction, world)
        except InstructionError as exc:
            self.parsed_goal = f"refused: {exc}"
            return None
        self.parsed_dgoal = goal
        try:
            self.parsed_goal = goal_text(goal)
        except Exception:  # alternatives have no text form
            self.parsed_goal = goal.describe()
        return goal

    def _cannot(self) -> str:
        return f"I cannot turn the instruction into a goal ({self.parsed_goal})"


class DomainRandomAgent(_DomainAgent):
    name = "domain-random"

    def __init__(self, seed: int = 0, end_probability: float = 0.05) -> None:
        super().__init__()
        self.seed, self.end_probability = seed, end_probability
        self._rng = random.Random(seed)
        self._actions: tuple[DAction, ...] = ()

    def _read_goal(self, world: DomainWorld) -> None:
        self._actions = world.ground_actions()
        self._rng = random.Random(f"robosr.domain-random:{self.seed}:{self._instruction}:{','.join(world.names)}")
        return None

    def act(self, obs: Observation) -> str:
        world = self._live(obs)
        if not self._actions or self._rng.random() < self.end_probability:
            return robosr_action_answer(END)
        return robosr_action_answer(world.text(self._actions[self._rng.randrange(len(self._actions))]))


@AGENTS.register("domain-planner")
@dataclass(frozen=True, slots=True)
class DomainPlannerConfig(AgentConfig):
    name: ClassVar[str] = "domain-planner"
    privileged: ClassVar[bool] = True
    max_expansions: int = 200_000

    def build(self) -> DomainPlannerAgent:
        if self.max_expansions < 1:
            raise ConfigError(f"domain-planner option max_expansions must be >= 1, got {self.max_expansions}")
        return DomainPlannerAgent(self.max_expansions)


@AGENTS.register("domain-goal-planner")
@dataclass(frozen=True, slots=True)
class DomainGoalPlannerConfig(AgentConfig):
    name: ClassVar[str] = "domain-goal-planner"
    privileged: ClassVar[bool] = False
    max_expansions: int = 200_000

    def build(self) -> DomainGoalPlannerAgent:
        if self.max_expansions < 1:
            raise ConfigError(f"domain-goal-planner option max_expansions must be >= 1, got {self.max_expansions}")
        return DomainGoalPlannerAgent(self.max_expansions)


@AGENTS.register("domain-random")
@dataclass(frozen=True, slots=True)
class DomainRandomConfig(AgentConfig):
    name: ClassVar[str] = "domain-random"
    privileged: ClassVar[bool] = False
    seed: int = 0
    end_probability: float = 0.05

    def build(self) -> DomainRandomAgent:
        if not 0.0 <= self.end_probability <= 1.0:
            raise ConfigError(f"domain-random option end_probability must be in [0, 1], got {self.end_probability}")
        return DomainRandomAgent(self.seed, self.end_probability)


SHORT_NAMES = {"planner": "domain-planner", "goal-planner": "domain-goal-planner", "random": "domain-random"}

__all__ = ["SHORT_NAMES", "DomainGoalPlannerAgent", "DomainGoalPlannerConfig", "DomainPlannerAgent",
           "DomainPlannerConfig", "DomainRandomAgent", "DomainRandomConfig"]
