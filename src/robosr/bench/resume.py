"""Exact resumption of an episode that stopped on infrastructure (issue 10).

An unfinished episode's record holds every turn that completed before the failure: the observation
(wire nodes and edges) and the agent's reply.  The world rules are deterministic and perturbations
are keyed by seed, task and turn, so running the episode again while answering those turns with
the recorded replies reproduces the same states and observations exactly, and the agent is asked
again only for the turn that failed, from its recorded observation.  No endpoint call is repeated.

This needs the agent's cooperation: an agent opts in with ``replay(obs, reply)``, which updates any
state it keeps as if it had answered ``reply`` to ``obs`` (the ``llm`` agent remembers its last reply
for feedback).  Agents without it are re-run from the start.  Each replayed observation is checked
against the record, and the replayed turns of the new record against the old one; on any mismatch
(a record edited by hand, a changed task) the episode is re-run from the start instead.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from robosr.agents.base import Agent, Observation
from robosr.bench.records import EpisodeRecord, StepRecord, StepStatus
from robosr.errors import InfrastructureError
from robosr.schema.graph import SceneGraph
from robosr.schema.wire import to_wire

if TYPE_CHECKING:
    from robosr.tasks.task import Task


class ReplayMismatch(InfrastructureError):
    """A replayed observation differs from the recorded one."""


class ReplayAgent:
    """Answers the completed turns of ``record`` with their recorded replies, then defers to ``inner``."""

    def __init__(self, inner: Agent, record: EpisodeRecord) -> None:
        self.inner = inner
        self.name = inner.name
        self.privileged = inner.privileged
        self.turns: tuple[StepRecord, ...] = tuple(s for s in record.steps if s.status is not StepStatus.ERROR)
        self.turn = 0
        self.mismatch: str | None = None
        self.last_usage: object | None = None  # the replayed turn's recorded tokens, then the inner agent's

    def reset(self, instruction: str, graph: SceneGraph, task: Task | None = None) -> None:
        self.turn = 0
        self.inner.reset(instruction, graph, task)

    def act(self, obs: Observation) -> str:
        if self.turn >= len(self.turns):
            self.turn += 1
            reply = self.inner.act(obs)
            self.last_usage = getattr(self.inner, "last_usage", None)
            return reply
        step = self.turns[self.turn]
        self.turn += 1
        nodes, edges = to_wire(obs.graph)
        if tuple(nodes) != step.nodes or tuple(edges) != step.edges:
            self.mismatch = f"turn {step.index}: the observation differs from the recorded one"
            raise ReplayMismatch(self.mismatch)
        replay: Callable[[Observation, str], None] = getattr(self.inner, "replay")  # noqa: B009
        replay(obs, step.reply)
        self.last_usage = step.usage
        return step.reply


def can_replay(agent: Agent, record: EpisodeRecord | None) -> bool:
    return record is not None and callable(getattr(agent, "replay", None)) and any(
        s.status is not StepStatus.ERROR for s in record.steps)


def same_turns(new: EpisodeRecord, old: EpisodeRecord, n: int) -> bool:
    """Whether the first ``n`` turns of ``new`` are those of ``old`` (observation, reply, outcome)."""
    if len(new.steps) < n:
        return False
    return all((a.nodes, a.edges, a.reply, a.command, a.status, a.reason) ==
               (b.nodes, b.edges, b.reply, b.command, b.status, b.reason)
               for a, b in zip(new.steps[:n], old.steps[:n]))


def resume_episode(run: Callable[[Agent], EpisodeRecord], agent: Agent, prior: EpisodeRecord | None) -> EpisodeRecord:
    """``run(agent)`` resumed from ``prior`` (an unfinished record) where the agent can replay, else
    from the start."""
    if prior is None or not can_replay(agent, prior):
        return run(agent)
    wrapper = ReplayAgent(agent, prior)
    rec = run(wrapper)
    if wrapper.mismatch is not None or not same_turns(rec, prior, len(wrapper.turns)):
        return run(agent)
    return rec


__all__ = ["ReplayAgent", "ReplayMismatch", "can_replay", "resume_episode", "same_turns"]
