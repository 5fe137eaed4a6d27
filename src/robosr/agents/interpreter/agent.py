"""The acting loop: interpret once, then every step observe -> check consistency -> (re)plan -> act.

State-consistency correction: after each command the agent knows the state the
world model predicts (``expected``); the next observation is compared with it
via :meth:`World.state_of` and :func:`robosr.world.consistency.state_discrepancies`.  A mismatch (an object dropped back on the table,
moved elsewhere, a drawer closed, a refused command) is recorded as a
:class:`Correction` the runner can read from :attr:`InterpreterAgent.corrections`,
and the plan is recomputed from the *observed* state.  The selection of
objects is fixed at reset from the initial observation ("the items on the
table" stay the same items even after they have left the table).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING, ClassVar

from robosr.agents.base import AGENTS, AgentConfig, Observation
from robosr.agents.interpreter.interpret import Interpretation, interpret
from robosr.errors import GoalError, SceneGraphError
from robosr.planning.search import PlanStatus, plan
from robosr.prompts import END, robosr_action_answer
from robosr.schema.graph import SceneGraph
from robosr.world.consistency import state_discrepancies
from robosr.world.goals import Goal, GroundGoal, ground
from robosr.world.model import Action, State, World

if TYPE_CHECKING:
    from robosr.tasks.task import Task


class AgentStatus(StrEnum):
    ACTING = "acting"
    DONE = "done"  # the inferred goal holds in the observed graph
    NOT_UNDERSTOOD = "not_understood"  # interpretation failed: said so and ended
    UNSOLVABLE = "unsolvable"  # the inferred goal cannot be reached from the observed state
    PLAN_LIMIT = "plan_limit"  # the planner ran out of budget
    SCENE_CHANGED = "scene_changed"  # observed objects no longer match the goal's objects


class Mismatch(StrEnum):
    STATE = "state"  # observed state differs from the predicted one
    REFUSED = "refused"  # the environment refused the last command


@dataclass(frozen=True, slots=True)
class Correction:
    """One detected inconsistency between prediction and observation."""

    step: int
    kind: Mismatch
    after: str | None  # the command after which it was detected
    differences: tuple[str, ...]  # e.g. "red_cube1: expected in blue_box, observed on table"

    def to_json(self) -> dict[str, object]:
        return {"step": self.step, "kind": self.kind.value, "after": self.after,
                "differences": list(self.differences)}


def state_differences(world: World, expected: State, observed: State) -> tuple[str, ...]:
    """Readable differences (see :func:`robosr.world.consistency.state_discrepancies` for the typed ones)."""
    return tuple(str(d) for d in state_discrepancies(world, expected, observed))


class InterpreterAgent:
    """Non-privileged neuro-symbolic agent (see the module docstring)."""

    name = "interpreter"
    privileged = False

    def __init__(self, *, replan_every_step: bool = True, max_expansions: int = 200_000) -> None:
        self.replan_every_step = replan_every_step
        self.max_expansions = max_expansions
        self.interpretation: Interpretation | None = None
        self.status = AgentStatus.ACTING
        self.corrections: list[Correction] = []
        self.plans = 0
        self._world: World | None = None
        self._goal: GroundGoal | None = None
        self._expected: State | None = None
        self._last: str | None = None
        self._plan: list[Action] = []
        self._error: str | None = None

    def reset(self, instruction: str, graph: SceneGraph, task: Task | None = None, *,
              profile: str = "robosr") -> None:
        """``task`` is ignored: this agent is not privileged.  Plans under the environment's ``profile``."""
        it = interpret(instruction, graph)
        self._start(it, it.goal, graph, profile)

    def _start(self, it: Interpretation, goal: Goal | None, graph: SceneGraph, profile: str) -> None:
        """Begin an episode on reading ``it``: compile the world under ``profile`` and ground ``goal``."""
        self.interpretation = it
        self.status = AgentStatus.ACTING
        self.corrections = []
        self.plans = 0
        self._expected = None
        self._last = None
        self._plan = []
        self._world = World(graph, profile)
        self._goal = None
        self._error = None
        if goal is not None:
            try:
                self._goal = ground(goal, self._world, graph)
            except GoalError as exc:  # e.g. an assignment too large to enumerate
                self._error = str(exc)

    # -- acting ----------------------------------------------------------------------
    def act(self, obs: Observation) -> str:
        it = self.interpretation
        if it is None:
            raise GoalError("InterpreterAgent.act called before reset()")
        if it.goal is None or self._world is None or self._goal is None:
            self.status = AgentStatus.NOT_UNDERSTOOD
            return self._cannot(it)
        try:
            state = self._observe(obs.graph)
        except (SceneGraphError, GoalError) as exc:
            self.status = AgentStatus.SCENE_CHANGED
            return f"The observed scene no longer has the objects of the task: {exc}\n{robosr_action_answer(END)}"
        mismatch = False
        if obs.previous_ok is False and self._last is not None:
            self.corrections.append(Correction(obs.step, Mismatch.REFUSED, self._last,
                                               (obs.feedback or "command refused",)))
            mismatch = True
        elif self._expected is not None and state != self._expected:
            diffs = state_differences(self._world, self._expected, state)
            self.corrections.append(Correction(obs.step, Mismatch.STATE, self._last, diffs))
            mismatch = True
        if self._goal.satisfied(state):
            self.status = AgentStatus.DONE
            return robosr_action_answer(END, f"the goal holds ({self._summary()})")
        if mismatch or self.replan_every_step or not self._plan:
            result = plan(self._world, self._goal, state, max_expansions=self.max_expansions)
            self.plans += 1
            if result.status is not PlanStatus.SOLVED:
                self.status = (AgentStatus.UNSOLVABLE if result.status is PlanStatus.UNSOLVABLE
                               else AgentStatus.PLAN_LIMIT)
                why = "no sequence of valid commands reaches it" if result.status is PlanStatus.UNSOLVABLE \
                    else "the planner ran out of budget"
                return f"I understood the goal ({self._summary()}) but {why}.\n{robosr_action_answer(END)}"
            self._plan = list(result.actions)
        action = self._plan.pop(0)
        text = self._world.text(action)
        self._expected = self._world.apply(state, action).state
        self._last = text
        left = len(self._plan)
        note = " (re-planned after a mismatch)" if mismatch else ""
        return robosr_action_answer(text, f"{self._summary()}; {left} more command(s) after this{note}")

    def _cannot(self, it: Interpretation) -> str:
        reason = it.failure.value if it.failure else "goal_error"
        why = it.message if it.failure else (self._error or "the goal could not be compiled")
        return f"I cannot interpret the instruction ({reason}): {why}\n{robosr_action_answer(END)}"

    def _summary(self) -> str:
        it = self.interpretation
        assert it is not None
        kind = it.kind.value if it.kind else "goal"
        return f"{kind} goal: {len(it.objects)} object(s) to {', '.join(it.targets) or 'their places'}"

    def _observe(self, graph: SceneGraph) -> State:
        assert self._world is not None
        return self._world.state_of(graph)


@AGENTS.register("interpreter")
@dataclass(frozen=True)
class InterpreterConfig(AgentConfig):
    """Options of the ``interpreter`` agent."""

    name: ClassVar[str] = "interpreter"
    privileged: ClassVar[bool] = False
    replan_every_step: bool = True
    max_expansions: int = 200_000

    def build(self) -> InterpreterAgent:
        """An alias: the ``goal-planner`` agent with the (lenient) ``rules`` goal parser."""
        from robosr.agents.goal_planner import GoalPlannerAgent
        from robosr.agents.goalparse.rules import RulesParser

        agent = GoalPlannerAgent(RulesParser(strict=False), replan_every_step=self.replan_every_step,
                                 max_expansions=self.max_expansions)
        agent.name = "interpreter"
        return agent


__all__ = ["AgentStatus", "Correction", "InterpreterAgent", "InterpreterConfig", "Mismatch"]
