"""Shared pieces of the ROS tests: a fault-injecting transport, node pairs, record comparison."""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from typing import Any

from robosr.bench.env import Outcome, StepOutcome
from robosr.bench.records import EpisodeRecord
from robosr.bench.symbolic import SymbolicEnvironment
from robosr.ros import protocol as P
from robosr.ros.env import AgentTiming
from robosr.ros.sim import SimTiming
from robosr.ros.transport import Callback, Transport

QUICK_SIM = SimTiming(rate_hz=20.0, start_delay=0.0, next_delay=0.0, episode_timeout=20.0, subscriber_timeout=5.0)
QUICK_AGENT = AgentTiming(trigger_timeout=2.0, graph_timeout=2.0, task_timeout=10.0)


def key(rec: EpisodeRecord) -> tuple[Any, ...]:
    """What must be equal between the in-process runner and a run over ROS (timings are not)."""
    return (rec.task_id, rec.end_reason, rec.error,
            tuple((s.index, s.command, s.status, s.reason, s.message, s.nodes, s.edges, s.reply) for s in rec.steps),
            rec.final_nodes, rec.final_edges, rec.official_progress, rec.official_success, rec.strict_progress,
            rec.strict_success, rec.official_met_any_step, rec.strict_met_any_step, rec.moved)


class Faulty:
    """Wraps a transport: duplicates or reorders what it publishes, or corrupts the n-th graph."""

    def __init__(self, inner: Transport, *, duplicate: bool = False, reorder: bool = False,
                 corrupt_graph_at: int | None = None, corrupt: str = '{"timestamp": 1, "nodes": [',
                 silence_after_instructions: int | None = None) -> None:
        self.inner = inner
        self.name = inner.name
        self.duplicate = duplicate
        self.reorder = reorder
        self.corrupt_graph_at = corrupt_graph_at
        self.corrupt = corrupt
        self._held: Any = None
        self._graphs = 0
        self._lock = threading.Lock()
        self.silence_after_instructions = silence_after_instructions
        self.instructions = 0

    @property
    def failure(self) -> str | None:
        return self.inner.failure

    def advertise(self, topic: str) -> None:
        self.inner.advertise(topic)

    def publish(self, topic: str, data: Any) -> None:
        with self._lock:
            n = self.silence_after_instructions
            if n is not None and self.instructions >= n and topic in (P.SCENE_GRAPH, P.AGENT_TRIGGER):
                return  # the simulator froze: connected, but publishes nothing
            if topic == P.SCENE_GRAPH:
                self._graphs += 1
                if self.corrupt_graph_at is not None and self._graphs >= self.corrupt_graph_at:
                    data = self.corrupt
                elif self.reorder:
                    # send each graph after the one published next (older timestamps arrive late)
                    held, self._held = self._held, data
                    if held is None:
                        return
                    self.inner.publish(topic, data)
                    data = held
            self.inner.publish(topic, data)
            if self.duplicate:
                self.inner.publish(topic, data)

    def subscribe(self, topic: str, callback: Callback) -> None:
        if topic == P.INSTRUCTION:
            def counted(data: Any) -> None:
                with self._lock:
                    self.instructions += 1
                callback(data)

            self.inner.subscribe(topic, counted)
            return
        self.inner.subscribe(topic, callback)

    def subscribers(self, topic: str) -> int | None:
        return self.inner.subscribers(topic)

    def close(self) -> None:
        self.inner.close()


class UnconfirmedEnv(SymbolicEnvironment):
    """A simulator that accepts the commands ``unconfirmed`` selects but never confirms them (``no_effect``:
    nothing moves, no trigger) where robosr's own gsr world model would execute them."""

    def __init__(self, unconfirmed: Callable[[str], bool]) -> None:
        super().__init__("gsr")
        self.unconfirmed = unconfirmed

    def step(self, command: str) -> StepOutcome:
        if self.unconfirmed(command):
            return StepOutcome(Outcome.NO_EFFECT, command, self.observe(), None, "accepted, no completion")
        return super().step(command)


def commands(recs: Sequence[EpisodeRecord]) -> list[list[str | None]]:
    return [[s.command for s in r.steps] for r in recs]
