"""``planner``: the optimal A* planner given the evaluator's goal (privileged upper bound).

It reads the task's goal (privileged: reports mark it), plans once, and
before every step compares the *observed* graph with the state its plan
expected; on any difference (a perturbation, a refused command) it replans
from the observed state, so it also recovers in ``perturb`` mode.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

from robosr.agents.base import AGENTS, AgentConfig, Observation
from robosr.errors import ConfigError
from robosr.planning.search import plan
from robosr.prompts import END, robosr_action_answer
from robosr.schema.graph import SceneGraph
from robosr.world.goals import GroundGoal, ground
from robosr.world.model import Action, State, World

if TYPE_CHECKING:
    from robosr.tasks.task import Task


@AGENTS.register("planner")
@dataclass(frozen=True, slots=True)
class PlannerConfig(AgentConfig):
    name: ClassVar[str] = "planner"
    privileged: ClassVar[bool] = True

    max_expansions: int = 200_000  # A* budget per (re)plan

    def build(self) -> PlannerAgent:
        if self.max_expansions < 1:
            raise ConfigError(f"planner option max_expansions must be >= 1, got {self.max_expansions}")
        return PlannerAgent(self)


class PlannerAgent:
    name = "planner"
    privileged = True

    def __init__(self, config: PlannerConfig) -> None:
        self.config = config
        self._world: World | None = None
        self._goal: GroundGoal | None = None
        self._plan: deque[Action] = deque()
        self._expected: State | None = None
        self.replans = 0  # plans made in the current episode, for diagnostics

    def reset(self, instruction: str, graph: SceneGraph, task: Task | None = None, *,
              profile: str = "robosr") -> None:
        """Plan under the environment's semantics ``profile``, so predicted states match observed ones."""
        if task is None:
            raise ConfigError("the planner agent is privileged: reset() needs the task (its evaluator goal)")
        self._world = World(task.graph, profile)
        self._goal = ground(task.goal, self._world)
        self._plan.clear()
        self._expected = None
        self.replans = 0

    def act(self, obs: Observation) -> str:
        if self._world is None or self._goal is None:
            raise ConfigError("planner.act() called before reset()")
        world, goal = self._world, self._goal
        state = world.state_of(obs.graph)
        if goal.satisfied(state):
            return robosr_action_answer(END, "the goal holds in the observed scene")
        if state != self._expected or not self._plan:
            result = plan(world, goal, state, max_expansions=self.config.max_expansions)
            self.replans += 1
            if not result.solved:
                self._plan.clear()
                self._expected = None
                return robosr_action_answer(END, f"no plan reaches the goal from the observed scene "
                                                 f"({result.status.value} after {result.expanded} expansions)")
            self._plan = deque(result.actions)
        action = self._plan.popleft()
        out = world.apply(state, action)
        self._expected = out.state if out.ok else None
        return robosr_action_answer(world.text(action))
