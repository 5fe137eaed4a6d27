"""The agent node: any registered robosr agent on the topic protocol, writing episode records.

For each ``/task_cmd`` the node resolves the task — the config of that number
from ``--configs`` (scoring and privileged agents get the evaluator's goal),
else one built from what the simulator shows (the first graph and the query,
read by the GSR judge's instruction reader) — runs the episode through a
:class:`~robosr.ros.env.RosEnvironment` with the in-process runner's protocol
(:func:`~robosr.ros.episode.run_env_episode`), publishes ``/agent_over`` and
appends the record to ``episodes.jsonl``.  It stops after ``episodes`` tasks,
or when no task comes for ``idle_timeout`` seconds, or when the simulator
goes away between episodes.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robosr.bench.records import EpisodeRecord, Mode, episode_to_json
from robosr.errors import ConfigError, InfrastructureError, InstructionError, ProtocolError, WireFormatError
from robosr.fsio import append_jsonl
from robosr.ros import protocol as P
from robosr.ros.env import AgentTiming, RosEnvironment
from robosr.ros.episode import final_text, run_env_episode
from robosr.schema.wire import from_wire
from robosr.tasks.task import Task

if TYPE_CHECKING:
    from robosr.agents.base import Agent
    from robosr.ros.transport import Transport


def task_from_wire(number: int | None, query: str, graph: P.WireGraph) -> Task:
    """A scored task from what the simulator shows (no config file): graph + query -> judge and goal."""
    from robosr.tasks.gsr.configs import cell_of
    from robosr.tasks.gsr.judge import evaluator_goal, read_instruction

    try:
        g = from_wire(graph.nodes, graph.edges)
    except WireFormatError as exc:
        raise ProtocolError(f"{P.SCENE_GRAPH}: {exc}") from None
    try:
        spec = read_instruction(query, g)
    except InstructionError as exc:
        raise ConfigError(f"config {number}: the task text cannot be scored without --configs: {exc}") from None
    suite, level = cell_of(number) if number is not None and 1 <= number <= 180 else ("", "")
    return Task(id=f"gsr-{number}" if number is not None else "task-" + hashlib.sha256(query.encode()).hexdigest()[:10], instruction=query,
                graph=g, goal=evaluator_goal(spec, g, query), suite=suite, level=level, number=number,
                source="ros", judge=spec, family=spec.kind.value)


@dataclass
class AgentNode:
    transport: Transport
    agent: Agent
    tasks: Sequence[Task] = ()
    mode: Mode = Mode.REFERENCE
    seed: int = 0
    max_steps: int | None = None
    timing: AgentTiming = field(default_factory=AgentTiming)
    out: Path | None = None
    on_episode: Callable[[EpisodeRecord], None] | None = None
    log: Callable[[str], None] | None = None
    in_order: bool = False  # the i-th /task_cmd is tasks[i] (a harness that knows the simulator's order)
    profile: str | None = None  # semantics the simulator implements (default: gsr in reference mode, else robosr)
    ground_truth: bool = False  # a perceiving simulator: check and score on /robosr/ground_truth, show /scene_graph

    def __post_init__(self) -> None:
        from robosr.bench.runner import resolve_profile

        prof = resolve_profile(self.mode, self.profile)
        self.env = RosEnvironment(self.transport, self.timing, profile=prof, owns_transport=False,
                                  ground_truth=self.ground_truth)
        self._by_number: Mapping[int, Task] = {t.number: t for t in self.tasks if t.number is not None}
        self._count = 0
        if not self.in_order and len(self._by_number) != sum(t.number is not None for t in self.tasks):
            raise ConfigError("the tasks repeat config numbers, so '配置_<N>' is ambiguous; give tasks with "
                              "unique numbers (or in_order=True)")

    def _say(self, text: str) -> None:
        if self.log is not None:
            self.log(text)

    def resolve(self, number: int | None, query: str, graph: P.WireGraph) -> tuple[Task, str | None]:
        """The task of a ``/task_cmd`` and the instruction to show (``None``: the task's own)."""
        if self.in_order:
            if self._count >= len(self.tasks):
                raise InfrastructureError(f"the simulator started config {number} after the last expected task")
            task = self.tasks[self._count]
            if task.number != number:
                raise InfrastructureError(f"the simulator started config {number} ({query!r}) but the next "
                                          f"expected task is {task.id} (config {task.number})")
            return task, None if P.collapse(task.instruction) == query else query
        if number is not None and number in self._by_number:
            task = self._by_number[number]
            return task, None if P.collapse(task.instruction) == query else query
        if self._by_number:
            self._say(f"config {number} is not in --configs: building the task from the simulator's graph")
        return task_from_wire(number, query, graph), None

    def run(self, episodes: int | None = None, idle_timeout: float | None = None) -> list[EpisodeRecord]:
        records: list[EpisodeRecord] = []
        while episodes is None or len(records) < episodes:
            try:
                number, query, graph = self.env.next_task(idle_timeout)
            except InfrastructureError as exc:
                if not records and episodes is not None:
                    raise
                self._say(f"stopping: {exc}")
                break
            task, shown = self.resolve(number, query, graph)
            self._count += 1
            self._say(f"{task.id}: {query}")
            rec = run_env_episode(task, self.agent, self.env, mode=self.mode, seed=self.seed,
                                  max_steps=self.max_steps, instruction=shown)
            self.env.end_episode(final_text(rec))
            self._say(f"  -> {rec.end_reason.value}, {rec.executed} executed, TP "
                      + ("undefined" if rec.official_progress is None else f"{rec.official_progress:.2f}")
                      + (f", error: {rec.error}" if rec.error else ""))
            if self.out is not None:
                append_jsonl(self.out, episode_to_json(rec))
            records.append(rec)
            if self.on_episode is not None:
                self.on_episode(rec)
        return records


def build_agent_node(transport: Transport, agent_name: str, options: Mapping[str, Any] | None = None,
                     **kwargs: Any) -> AgentNode:
    from robosr.agents.base import agent_config

    return AgentNode(transport, agent_config(agent_name, options).build(), **kwargs)


__all__ = ["AgentNode", "build_agent_node", "task_from_wire"]
