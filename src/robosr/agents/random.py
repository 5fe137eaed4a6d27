"""``random``: a uniformly random valid-*looking* command, the floor of every table.

Each turn it draws uniformly from every syntactically well-formed command over
the observed graph's names (``move X in|on Y``, ``move X to table``,
``open Z``, ``close Z``), so it never hallucinates names but ignores every
rule; with ``end_probability`` it replies END instead.  The stream is seeded
by ``seed`` and the episode (instruction + scene names), so results do not
depend on episode order or worker count.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

from robosr.agents.base import AGENTS, AgentConfig, Observation
from robosr.errors import ConfigError
from robosr.prompts import END, robosr_action_answer
from robosr.schema.graph import SceneGraph
from robosr.schema.vocab import TABLE

if TYPE_CHECKING:
    from robosr.tasks.task import Task


@AGENTS.register("random")
@dataclass(frozen=True, slots=True)
class RandomConfig(AgentConfig):
    name: ClassVar[str] = "random"
    privileged: ClassVar[bool] = False

    seed: int = 0
    end_probability: float = 0.05

    def build(self) -> RandomAgent:
        if not 0.0 <= self.end_probability <= 1.0:
            raise ConfigError(f"random option end_probability must be in [0, 1], got {self.end_probability}")
        return RandomAgent(self)


def command_space(graph: SceneGraph) -> tuple[str, ...]:
    """Every well-formed command over the graph's names, in a deterministic order."""
    names = graph.ids
    out: list[str] = []
    for x in names:
        if x == TABLE:
            continue
        for y in names:
            if y == x:
                continue
            if y == TABLE:
                out.append(f"move {x} to table")
            else:
                out.append(f"move {x} in {y}")
                out.append(f"move {x} on {y}")
    for z in names:
        out.append(f"open {z}")
        out.append(f"close {z}")
    return tuple(out)


class RandomAgent:
    name = "random"
    privileged = False

    def __init__(self, config: RandomConfig) -> None:
        self.config = config
        self._rng = random.Random(config.seed)
        self._space: tuple[str, ...] = ()
        self._names: tuple[str, ...] = ()

    def reset(self, instruction: str, graph: SceneGraph, task: Task | None = None) -> None:
        self._names = graph.ids
        self._space = command_space(graph)
        self._rng = random.Random(f"robosr.random:{self.config.seed}:{instruction}:{','.join(self._names)}")

    def act(self, obs: Observation) -> str:
        if obs.graph.ids != self._names:  # a scene this agent was not reset on: follow what it sees
            self._names = obs.graph.ids
            self._space = command_space(obs.graph)
        if not self._space or self._rng.random() < self.config.end_probability:
            return robosr_action_answer(END)
        return robosr_action_answer(self._space[self._rng.randrange(len(self._space))])
