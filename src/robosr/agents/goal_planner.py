"""The ``goal-planner`` agent: parse the instruction once (option ``parser=``), then plan optimally.

The goal comes from a registered goal parser (:mod:`robosr.agents.goalparse`; default the ``cascade``
rules -> model); acting is the interpreter's loop -- A* from the *observed* graph after every step,
state-consistency corrections -- and every ``Reasoning:`` line carries the parsed goal text.
``goal_parse`` (a :class:`~robosr.agents.goalparse.GoalParse`, ``to_json()``) is what an episode
record stores.  The ``interpreter`` agent is this loop with the rules reader (non-strict).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import PurePath
from typing import TYPE_CHECKING, Any, ClassVar

from robosr.agents.base import AGENTS, AgentConfig
from robosr.agents.goalparse import GoalParse, GoalParser, build_parser
from robosr.agents.goalparse.model import model_options
from robosr.agents.interpreter.agent import InterpreterAgent
from robosr.agents.interpreter.interpret import Interpretation
from robosr.errors import ConfigError
from robosr.prompts import END, robosr_action_answer
from robosr.schema.graph import SceneGraph

if TYPE_CHECKING:
    from robosr.tasks.task import Task


class GoalPlannerAgent(InterpreterAgent):
    name = "goal-planner"
    privileged = False

    def __init__(self, parser: GoalParser, *, replan_every_step: bool = True, max_expansions: int = 200_000) -> None:
        super().__init__(replan_every_step=replan_every_step, max_expansions=max_expansions)
        self.parser = parser
        self.goal_parse: GoalParse | None = None

    def reset(self, instruction: str, graph: SceneGraph, task: Task | None = None, *,
              profile: str = "robosr") -> None:
        """``task`` is ignored: this agent is not privileged.  Plans under the environment's ``profile``."""
        gp = self.parser.parse(instruction, graph)
        self.goal_parse = gp
        last = getattr(self.parser, "last", None)  # the rules reader keeps its full reading (kind, evidence)
        if isinstance(last, Interpretation) and last.instruction == instruction and gp.parser == "rules":
            it = last
        else:
            it = Interpretation(instruction, gp.goal, None, None, gp.text or gp.detail)
        self._start(it, gp.goal, graph, profile)

    def _cannot(self, it: Interpretation) -> str:
        if it.failure is not None:  # the rules reader's own typed reason, worded as the interpreter always did
            return super()._cannot(it)
        gp = self.goal_parse
        if gp is not None and gp.goal is None:
            why = f"{gp.reason.value if gp.reason else 'refused'}: {gp.detail}"
        else:
            why = self._error or "the goal could not be compiled"
        return f"I cannot turn the instruction into a goal ({why}).\n{robosr_action_answer(END)}"

    def _summary(self) -> str:
        gp = self.goal_parse
        text = (gp.text if gp is not None else "").replace("\n", "; ")
        return f"goal ({gp.parser if gp else '?'}): {text}"


@AGENTS.register("goal-planner")
@dataclass(frozen=True)
class GoalPlannerConfig(AgentConfig):
    """``parser``: a registered goal parser (rules, model, llm, cascade); ``llm_model`` appends the LLM to a
    cascade (or configures ``parser=llm``); ``adapter`` overrides the shipped model adapter and ``quantize``
    (``int8``) quantizes the model parser, alone or in a cascade."""

    name: ClassVar[str] = "goal-planner"
    privileged: ClassVar[bool] = False
    parser: str = "cascade"
    adapter: str = ""
    quantize: str = ""
    llm_base_url: str = "http://127.0.0.1:8000/v1"
    llm_model: str = ""
    replan_every_step: bool = True
    max_expansions: int = 200_000

    def label(self) -> str:
        """The parser, as run tables name the row: ``cascade``, ``cascade+llm:<model>``, ``model+int8``, ...
        (``goal-planner:cascade`` and ``goal-planner:model`` runs are different rows of ``bench compare``)."""
        out = self.parser
        if self.parser in ("cascade", "llm") and self.llm_model:
            out += f"+llm:{self.llm_model}" if self.parser == "cascade" else f":{self.llm_model}"
        if self.parser in ("cascade", "model"):
            if self.adapter:
                out += f"+adapter:{PurePath(self.adapter).name}"
            if self.quantize:
                out += f"+{self.quantize}"
        return out

    def build(self) -> GoalPlannerAgent:
        opts: dict[str, Any] = {}
        if self.parser == "cascade":
            opts = {"llm_base_url": self.llm_base_url, "llm_model": self.llm_model,
                    "model_adapter": self.adapter, "model_quantize": self.quantize}
        elif self.parser == "llm":
            if not self.llm_model:
                raise ConfigError("goal-planner parser=llm needs llm_model (the model the endpoint serves)")
            opts = {"base_url": self.llm_base_url, "model": self.llm_model}
        elif self.parser == "model":
            opts = model_options(self.adapter, self.quantize)
        return GoalPlannerAgent(build_parser(self.parser, **opts), replan_every_step=self.replan_every_step,
                                max_expansions=self.max_expansions)
