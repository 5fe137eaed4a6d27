"""The simulator node: robosr's world model plays GSR-bench's simulator on its topics.

The world is any :class:`~robosr.bench.env.Environment` (default: the
:class:`~robosr.bench.symbolic.SymbolicEnvironment` under the ``gsr`` profile,
the benchmark's own rules and simulator effects).

Auto-test loop (FORMAT.md §6): for each config in order — load it into the
environment, publish the graph at 10 Hz, wait ``start_delay``, publish
``/task_cmd``; execute each ``/instruction`` through the environment and, when
the step's outcome is ``executed``, publish the new graph and raise
``/agent_trigger`` (refused, unparseable, ``no_effect`` and ``timeout``
outcomes change nothing visible and raise nothing: the agent's wait times
out, as on the benchmark); after ``/agent_over`` wait ``next_delay`` and go on.
With ``perception`` and/or ``perturb_p`` (``robosr ros sim --perceive``) the node
publishes the perception front end's belief graph and displaces objects as
commands complete (:mod:`robosr.ros.sim_view`), with the truth on
``/robosr/ground_truth`` for the evaluator.
An agent that never sends ``/agent_over`` gets ``episode_timeout`` and the
episode is logged as ``agent_timeout``.  Skill requests
(:mod:`robosr.ros.skills`) on ``/robosr/skill_request`` are executed the same
way and answered on ``/robosr/skill_result``.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import TYPE_CHECKING, Any, cast

from robosr.bench.env import Environment, Outcome
from robosr.errors import ConfigError, ProtocolError
from robosr.ros import protocol as P
from robosr.ros.sim_view import SimView
from robosr.ros.skills import execute_skill

if TYPE_CHECKING:
    from robosr.ros.transport import Transport
    from robosr.tasks.task import Task


def now_ms() -> int:
    return int(time.time() * 1000)


class _Stamps:
    """Strictly increasing millisecond stamps, so a receiver can order graphs even within one ms."""

    def __init__(self) -> None:
        self.last = 0

    def __call__(self) -> int:
        self.last = max(self.last + 1, now_ms())
        return self.last


@dataclass(frozen=True, slots=True)
class SimTiming:
    """Delays of the simulator's loop (GSR-bench: 10 Hz, 2 s before the task, 1 s after it)."""

    rate_hz: float = 10.0
    start_delay: float = 2.0
    next_delay: float = 1.0
    settle: float = 0.0  # executed command -> trigger (the robot's motion time)
    episode_timeout: float = 600.0
    subscriber_timeout: float = 60.0  # wait for an agent on /task_cmd before each config

    def __post_init__(self) -> None:
        if self.rate_hz <= 0:
            raise ConfigError(f"rate_hz must be > 0, got {self.rate_hz}")
        for k in ("start_delay", "next_delay", "settle", "episode_timeout", "subscriber_timeout"):
            if getattr(self, k) < 0:
                raise ConfigError(f"{k} must be >= 0, got {getattr(self, k)}")


class SimStatus(StrEnum):
    OVER = "over"  # the agent sent /agent_over
    AGENT_TIMEOUT = "agent_timeout"  # no /agent_over within episode_timeout
    NO_AGENT = "no_agent"  # nobody subscribed /task_cmd within subscriber_timeout
    STOPPED = "stopped"  # the node was asked to stop mid-episode


@dataclass(frozen=True, slots=True)
class SimStep:
    command: str
    status: Outcome
    message: str = ""


@dataclass(frozen=True, slots=True)
class SimEpisode:
    """What the simulator saw of one config (its own log; the agent writes the scored records)."""

    task_id: str
    number: int | None
    status: SimStatus
    steps: tuple[SimStep, ...] = ()
    final_text: str = ""
    faults: tuple[str, ...] = ()  # malformed messages received (ignored)
    seconds: float = 0.0


@dataclass
class SimNode:
    transport: Transport
    tasks: Sequence[Task]
    env_factory: Callable[[], Environment] | None = None  # default: the world model under ``profile``
    profile: str = "gsr"
    timing: SimTiming = field(default_factory=SimTiming)
    on_episode: Callable[[SimEpisode], None] | None = None
    log: Callable[[str], None] | None = None
    perception: Any = None  # a robosr.sim.observer.Perception: publish the belief graph, not the truth
    perturb_p: float = 0.0  # probability that the world displaces something as a command completes
    seed: int = 0  # perception noise and displacements (the benchmark's episode seed)

    def __post_init__(self) -> None:
        self._events: queue.Queue[tuple[str, Any]] = queue.Queue()
        self._stop = threading.Event()
        self._stamp = _Stamps()
        if self.env_factory is None:
            from robosr.bench.symbolic import SymbolicEnvironment

            self.env: Environment = cast("Environment", SymbolicEnvironment(self.profile))
        else:
            self.env = self.env_factory()
        self.view = SimView(self.env, perception=self.perception, perturb_p=self.perturb_p, seed=self.seed)
        for topic in (P.SCENE_GRAPH, P.TASK_CMD, P.AGENT_TRIGGER, P.SKILL_RESULT):
            self.transport.advertise(topic)
        if self.view.active:
            self.transport.advertise(P.GROUND_TRUTH)
        for topic, kind in ((P.INSTRUCTION, "instruction"), (P.AGENT_OVER, "over"), (P.SKILL_REQUEST, "skill"),
                            (P.FRAME_REQUEST, "frame")):
            self.transport.subscribe(topic, self._enqueue(kind))

    def _enqueue(self, kind: str) -> Callable[[Any], None]:
        def put(data: Any) -> None:
            self._events.put((kind, data))

        return put

    def stop(self) -> None:
        self._stop.set()

    def _say(self, text: str) -> None:
        if self.log is not None:
            self.log(text)

    def _publish_graph(self, stale: bool = False) -> None:
        for topic, data in self.view.payloads(self._stamp(), stale=stale):
            self.transport.publish(topic, data)

    def _busy(self, work: Callable[[], Any]) -> Any:
        """Run ``work`` (a turn that renders and perceives: up to seconds) on a worker thread while the
        last graphs go on at the rate, so a peer never takes the pause for a simulator that died."""
        if self.view.perception is None:
            return work()
        done: list[Any] = []
        failed: list[BaseException] = []

        def run() -> None:
            try:
                done.append(work())
            except BaseException as exc:  # re-raised on the node's thread
                failed.append(exc)

        worker = threading.Thread(target=run, name="robosr-sim-perceive", daemon=True)
        worker.start()
        while worker.is_alive():
            worker.join(1.0 / self.timing.rate_hz)
            if worker.is_alive():
                self._publish_graph(stale=True)
        if failed:
            raise failed[0]
        return done[0]

    def _wait(self, seconds: float, handle: Callable[[str, Any], bool] | None = None,
              until: Callable[[], bool] | None = None) -> bool:
        """Publish graphs at the rate for ``seconds`` (or until ``until()``), feeding events to ``handle``;
        ``handle`` returning True ends the wait early.  Returns whether it ended early."""
        period = 1.0 / self.timing.rate_hz
        deadline = time.monotonic() + seconds
        next_tick = time.monotonic()
        while not self._stop.is_set():
            t = time.monotonic()
            if t >= next_tick:
                self._publish_graph()
                next_tick = t + period
            if until is not None and until():
                return True
            if t >= deadline:
                return False
            try:
                kind, data = self._events.get(timeout=max(0.0, min(next_tick, deadline) - t))
            except queue.Empty:
                continue
            if handle is not None and handle(kind, data):
                return True
        return True

    def run(self) -> list[SimEpisode]:
        """Play every task once, in order; returns the simulator's log of each."""
        logs: list[SimEpisode] = []
        try:
            for task in self.tasks:
                if self._stop.is_set():
                    break
                rec = self._episode(task)
                logs.append(rec)
                if self.on_episode is not None:
                    self.on_episode(rec)
                if rec.status is SimStatus.NO_AGENT:
                    break
        finally:
            self.env.close()
        return logs

    def _episode(self, task: Task) -> SimEpisode:
        t0 = time.monotonic()
        self.env.reset(task)
        self.view.start(task)
        while not self._events.empty():  # leftovers of the previous episode
            self._events.get_nowait()
        steps: list[SimStep] = []
        faults: list[str] = []
        over: list[str] = []

        def skill_or_fault(kind: str, data: Any) -> None:
            if kind == "skill":
                self.transport.publish(P.SKILL_RESULT, execute_skill(self.env, data, self._after_execute))
            else:
                faults.append(f"{kind} before /task_cmd ignored")

        def idle(kind: str, data: Any) -> bool:
            skill_or_fault(kind, data)
            return False

        sub = self.transport.subscribers(P.TASK_CMD)
        if sub is not None and sub == 0:
            self._say(f"waiting for an agent to subscribe {P.TASK_CMD} ...")
            if not self._wait(self.timing.subscriber_timeout, idle,
                              until=lambda: bool(self.transport.subscribers(P.TASK_CMD))):
                return SimEpisode(task.id, task.number, SimStatus.NO_AGENT, seconds=time.monotonic() - t0)
        self._wait(self.timing.start_delay, idle)
        self.transport.publish(P.TASK_CMD, P.task_cmd_text(task.number, task.instruction))
        self._say(f"{task.id}: {P.task_cmd_text(task.number, task.instruction)}")

        def handle(kind: str, data: Any) -> bool:
            if kind == "over":
                try:
                    text, _ = P.parse_agent_over(P.check_data(P.AGENT_OVER, data))  # type: ignore[arg-type]
                except ProtocolError as exc:
                    faults.append(str(exc))
                    text = str(data)
                over.append(text)
                return True
            if kind == "skill":
                skill_or_fault(kind, data)
                return False
            if kind == "frame":
                try:
                    turn = P.parse_frame_request(P.check_data(P.FRAME_REQUEST, data))  # type: ignore[arg-type]
                    if self._busy(lambda: self.view.request(turn)):
                        self._publish_graph()
                except (ProtocolError, ConfigError) as exc:
                    faults.append(str(exc))
                return False
            try:
                command = P.check_data(P.INSTRUCTION, data)
            except ProtocolError as exc:
                faults.append(str(exc))
                return False
            assert isinstance(command, str)
            out = self._busy(lambda: self.view.step(command.strip()))
            steps.append(SimStep(command.strip(), out.status, out.message))
            self._say(f"  {command.strip()!r} -> {out.status.value} {out.message}")
            if out.status is Outcome.EXECUTED:
                self._after_execute()
            return False

        ended = self._wait(self.timing.episode_timeout, handle)
        if over:
            status = SimStatus.OVER
            self._wait(self.timing.next_delay, idle)
        else:
            status = SimStatus.STOPPED if ended else SimStatus.AGENT_TIMEOUT
        return SimEpisode(task.id, task.number, status, tuple(steps), over[0] if over else "", tuple(faults),
                          time.monotonic() - t0)

    def _after_execute(self) -> None:
        """Show the new state, then (after the motion time) say the scene is stable."""
        self._publish_graph()
        end = time.monotonic() + self.timing.settle
        while time.monotonic() < end and not self._stop.is_set():  # events stay queued meanwhile
            time.sleep(min(1.0 / self.timing.rate_hz, max(0.0, end - time.monotonic())))
            self._publish_graph()
        self.transport.publish(P.AGENT_TRIGGER, True)


__all__ = ["SimEpisode", "SimNode", "SimStatus", "SimStep", "SimTiming", "now_ms"]
