"""The agent side of the topic protocol as an :class:`~robosr.bench.env.Environment`.

:class:`RosEnvironment` is what a closed-loop runner drives when the world is a
simulator or robot behind ``/scene_graph``, ``/task_cmd``, ``/instruction``,
``/agent_trigger`` and ``/agent_over``.  It is a
:class:`~robosr.bench.symbolic.SymbolicEnvironment` whose state is always the
one the simulator *shows* (read from the latest graph), so the standard
runner's loops drive it unchanged.  Like GSR-bench's reference agent it reads
and validates each command itself (the profile's reader and rules, on the
observed state) before publishing it: a refused command is never sent.  After a
command it waits for ``/agent_trigger`` and then for a *fresh, stable* graph:

* fresh — its sender timestamp is not before the command, on the simulator's
  clock (the offset between the clocks is estimated from the graphs received:
  ``min(timestamp - receipt time)``), and older messages arriving late are
  ignored (the newest timestamp wins: duplicated and reordered graphs are
  harmless);
* stable — nothing ``(in)hand`` and nothing ``(out)table``;
* changed — after a trigger the node waits ``unchanged_grace`` for a graph that
  differs from the one before the command, so a duplicated or late trigger
  cannot pair the command with the old state (an executed command that changes
  nothing visible costs that grace once).

With ``ground_truth=True`` (a perceiving simulator, :mod:`robosr.ros.sim_view`) the
state — every wait above, the checks and the scores — follows ``/robosr/ground_truth``,
and ``/scene_graph`` is only what the agent is shown: :mod:`robosr.ros.observed` pairs
each true graph with the perceived one of the same timestamp, grounds the agent's names
by the simulator's grounding and publishes the agent's own text on ``/instruction``.

No trigger within ``trigger_timeout`` is the agent's ``timeout`` outcome
(``no_effect`` when the fresh graph equals the one before the command) and the
episode goes on.  The machinery failing is not: a simulator that publishes no
graph for ``graph_timeout``, a lost connection or a malformed message raise
:class:`~robosr.errors.InfrastructureError` subclasses naming the fault.
"""

from __future__ import annotations

import collections
import contextlib
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from robosr.bench.env import Outcome, StepOutcome
from robosr.bench.symbolic import SymbolicEnvironment
from robosr.errors import (
    ConfigError,
    InfrastructureError,
    ProtocolError,
    SceneGraphError,
    TransportError,
    WireFormatError,
)
from robosr.ros import protocol as P
from robosr.schema.graph import SceneGraph
from robosr.schema.wire import from_wire
from robosr.world.model import Action, Note
from robosr.world.model import Outcome as WorldOutcome
from robosr.world.profiles import Profile

if TYPE_CHECKING:
    from robosr.ros.transport import Transport
    from robosr.tasks.task import Task


@dataclass(frozen=True, slots=True)
class AgentTiming:
    """The agent's waits (GSR-bench: 120 s for the trigger, then it reads the graph again after 1 s)."""

    trigger_timeout: float = 120.0
    graph_timeout: float = 5.0  # no /scene_graph at all for this long: the simulator is gone
    task_timeout: float = 600.0  # wait for the next /task_cmd
    post_trigger: float = 0.0
    unchanged_grace: float = 0.25  # after a trigger, how long to wait for a graph that shows a change

    def __post_init__(self) -> None:
        for k in ("trigger_timeout", "graph_timeout", "task_timeout"):
            if getattr(self, k) <= 0:
                raise ConfigError(f"{k} must be > 0, got {getattr(self, k)}")
        if self.post_trigger < 0 or self.unchanged_grace < 0:
            raise ConfigError(f"post_trigger and unchanged_grace must be >= 0, got {self.post_trigger}, "
                              f"{self.unchanged_grace}")


_KEEP = 256  # graphs kept per stream in ground-truth mode (to pair the true and the perceived one by timestamp)
DUPLICATE_WINDOW = 0.5  # s after /agent_over in which the same /task_cmd again is a duplicate


_NOTE_STATUS = {Note.NO_EFFECT: Outcome.NO_EFFECT, Note.NO_COMPLETION: Outcome.TIMEOUT}


def _stable(g: P.WireGraph) -> bool:
    return not any(e.endswith("(in)hand") or "(out)" in e for e in g.edges)


class RosEnvironment(SymbolicEnvironment):
    """Drives a remote simulator over a :class:`~robosr.ros.transport.Transport`."""

    def __init__(self, transport: Transport, timing: AgentTiming | None = None, *, profile: Profile | str = Profile.GSR,
                 owns_transport: bool = True, clock: Callable[[], float] = time.time, ground_truth: bool = False) -> None:
        super().__init__(profile)
        self.transport = transport
        self.timing = timing or AgentTiming()
        self._owns = owns_transport
        self._clock = clock
        self._cv = threading.Condition()
        self._graph: P.WireGraph | None = None
        self._graph_seq = 0  # accepted (newest-timestamp) graphs
        self._last_rx = time.monotonic()
        self._offset: float | None = None  # sim clock - our clock (ms), lower bound
        self._tasks: collections.deque[tuple[int | None, str, int]] = collections.deque()
        self._trigger_seq = 0
        self._faults: list[str] = []
        self._geometry: dict[str, Any] = {}
        self._observed: tuple[SceneGraph, tuple[str, ...], tuple[str, ...]] | None = None
        self.last_command: str | None = None  # the command being executed (for a record of a failed turn)
        self._initial: P.WireGraph | None = None
        self._shown_truth: P.TruthGraph | None = None
        self._over_sent = True
        self._pending: tuple[int | None, str, P.WireGraph] | None = None
        self._current_cmd: tuple[int | None, str] | None = None
        self._over_at = 0.0
        self.duplicates = 0  # duplicated /task_cmd messages dropped
        self.latencies: list[float] = []  # seconds from /instruction to the fresh stable graph, per executed command
        self.ground_truth = ground_truth
        self._truths: collections.OrderedDict[int, P.TruthGraph] = collections.OrderedDict()  # by timestamp
        self._perceived: collections.OrderedDict[int, P.WireGraph] = collections.OrderedDict()
        self._spoken: tuple[str, str] | None = None  # (command in true names, the agent's own text)
        for topic in (P.INSTRUCTION, P.AGENT_OVER, P.SCENE_GRAPH_INIT) + ((P.FRAME_REQUEST,) if ground_truth else ()):
            transport.advertise(topic)
        if ground_truth:
            transport.subscribe(P.GROUND_TRUTH, self._on_truth)
            transport.subscribe(P.SCENE_GRAPH, self._on_perceived)
        else:
            transport.subscribe(P.SCENE_GRAPH, self._on_graph)
        transport.subscribe(P.TASK_CMD, self._on_task)
        transport.subscribe(P.AGENT_TRIGGER, self._on_trigger)

    # -- callbacks (transport thread) -------------------------------------------------------
    def _on_graph(self, data: Any) -> None:
        self._take_graph(data, None)

    def _on_truth(self, data: Any) -> None:
        self._take_graph(data, P.GROUND_TRUTH)

    def _on_perceived(self, data: Any) -> None:
        with self._cv:
            try:
                g = P.parse_graph_payload(P.check_data(P.SCENE_GRAPH, data))  # type: ignore[arg-type]
            except ProtocolError as exc:
                self._faults.append(str(exc))
            else:
                self._perceived[g.timestamp] = g
                while len(self._perceived) > _KEEP:
                    self._perceived.popitem(last=False)
            self._cv.notify_all()

    def _take_graph(self, data: Any, topic: str | None) -> None:
        """The state stream: ``/scene_graph``, or ``/robosr/ground_truth`` (``topic``) in ground-truth mode."""
        rx = self._clock() * 1000.0
        with self._cv:
            self._last_rx = time.monotonic()
            try:
                if topic is None:
                    g = P.parse_graph_payload(P.check_data(P.SCENE_GRAPH, data))  # type: ignore[arg-type]
                else:
                    truth = P.parse_truth_payload(P.check_data(topic, data))  # type: ignore[arg-type]
                    g = truth.graph
                    self._truths[g.timestamp] = truth
                    while len(self._truths) > _KEEP:
                        self._truths.popitem(last=False)
            except ProtocolError as exc:
                self._faults.append(str(exc))
                self._cv.notify_all()
                return
            off = g.timestamp - rx
            self._offset = off if self._offset is None else min(self._offset, off)
            if self._graph is None or g.timestamp >= self._graph.timestamp:
                self._graph = g
                self._graph_seq += 1
            self._cv.notify_all()

    def _on_task(self, data: Any) -> None:
        with self._cv:
            try:
                number, query = P.parse_task_cmd(P.check_data(P.TASK_CMD, data))  # type: ignore[arg-type]
            except ProtocolError as exc:
                self._faults.append(str(exc))
            else:
                current = self._current_cmd
                if current is not None and current == (number, query) and (
                        not self._over_sent or time.monotonic() - self._over_at < DUPLICATE_WINDOW):
                    self.duplicates += 1  # the same task again while (or just after) running it
                elif not self._tasks or self._tasks[-1][:2] != (number, query):
                    self._tasks.append((number, query, self._graph_seq))
                else:
                    self.duplicates += 1
            self._cv.notify_all()

    def _on_trigger(self, data: Any) -> None:
        with self._cv:
            try:
                if P.check_data(P.AGENT_TRIGGER, data):
                    self._trigger_seq += 1
            except ProtocolError as exc:
                self._faults.append(str(exc))
            self._cv.notify_all()

    # -- waiting ----------------------------------------------------------------------------
    def _check(self, silence: bool = True) -> None:
        """Raise the first fault (caller holds the lock); ``silence``: a quiet simulator is a fault too
        (only once it has published at all: an agent may start before its simulator)."""
        if self._faults:
            fault = self._faults.pop(0)
            raise ProtocolError(f"malformed message from the simulator: {fault}")
        failure = self.transport.failure
        if failure is not None:
            raise TransportError(f"{self.transport.name} transport lost: {failure}")
        silent = time.monotonic() - self._last_rx
        if silence and self._graph is not None and silent > self.timing.graph_timeout:
            raise InfrastructureError(f"the simulator stopped publishing {P.SCENE_GRAPH}: no message for "
                                      f"{silent:.1f} s (graph_timeout {self.timing.graph_timeout} s)")

    def _wait_for(self, pred: Callable[[], bool], timeout: float, *, silence: bool = True) -> bool:
        deadline = time.monotonic() + timeout
        with self._cv:
            while True:
                self._check(silence)
                if pred():
                    return True
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cv.wait(min(left, 0.05))

    def wait_task(self, timeout: float | None = None) -> tuple[int | None, str]:
        """The next ``/task_cmd`` ``(config number, query)``, without consuming it."""
        # between episodes a simulator may go quiet (a browser reloading) and come back: wait for the task
        if not self._wait_for(lambda: bool(self._tasks), self.timing.task_timeout if timeout is None else timeout,
                              silence=False):
            raise InfrastructureError(f"no {P.TASK_CMD} within {self.timing.task_timeout if timeout is None else timeout} s")
        number, query, _ = self._tasks[0]
        return number, query

    def latest(self) -> P.WireGraph:
        with self._cv:
            if self._graph is None:
                raise InfrastructureError(f"no {P.SCENE_GRAPH} received yet")
            return self._graph

    def _graph_of(self, g: P.WireGraph) -> SceneGraph:
        try:
            return from_wire(g.nodes, g.edges, geometry=self._geometry)
        except WireFormatError as exc:
            raise ProtocolError(f"{P.SCENE_GRAPH}: {exc}") from None

    # -- Environment ------------------------------------------------------------------------
    def next_task(self, timeout: float | None = None) -> tuple[int | None, str, P.WireGraph]:
        """Take the next ``/task_cmd`` and the first graph after it: ``(config number, query, graph)``.

        :meth:`reset` then starts that episode (a node that must build the task from
        what the simulator shows calls this first; a runner that knows its task just calls reset)."""
        if not self._over_sent:  # a runner that knows only the Environment protocol never says "over"
            self.end_episode()
        self.wait_task(timeout)
        with self._cv:
            number, query, seq = self._tasks.popleft()
            self._current_cmd = (number, query)
            self._offset = None  # re-estimated from this episode's graphs (the simulator may have restarted)
            self._over_sent = False  # the episode starts when its task is taken
        if not self._wait_for(lambda: self._graph_seq > seq, self.timing.graph_timeout):
            raise InfrastructureError(f"no {P.SCENE_GRAPH} after {P.TASK_CMD} within {self.timing.graph_timeout} s")
        self._pending = (number, query, self.latest())
        return self._pending

    def reset(self, task: Task) -> SceneGraph:
        pending, self._pending = self._pending, None
        number, query, initial = pending if pending is not None else self.next_task()
        if task.number is not None and number is not None and number != task.number:
            raise InfrastructureError(f"the simulator started config {number} ({query!r}) but the runner "
                                      f"expected config {task.number} ({task.id})")
        super().reset(task)
        self._geometry = {n.id: n.geometry for n in task.graph.nodes if n.geometry is not None}
        self._initial = initial
        self._over_sent = False
        self.last_command = None
        deadline = time.monotonic() + self.timing.graph_timeout
        while self.transport.subscribers(P.INSTRUCTION) == 0:  # outside the lock: it may be a service call
            if time.monotonic() > deadline:
                raise InfrastructureError(f"nobody subscribes {P.INSTRUCTION} (the simulator is not listening)")
            time.sleep(0.02)
        return self._show(initial)

    def _show(self, g: P.WireGraph) -> SceneGraph:
        """Make ``g`` the observation and the state (what the simulator shows is the truth here)."""
        graph = self._graph_of(g)
        try:
            state = self.world.state_of(graph)
        except SceneGraphError as exc:
            raise ProtocolError(f"the simulator's graph does not match the task: {exc}") from None
        self.state = state
        self._observed = (graph, g.nodes, g.edges)
        self._view = (state, graph, g.nodes, g.edges)
        with self._cv:
            self._shown_truth = self._truths.get(g.timestamp)  # kept: the agent may think longer than _KEEP ticks
        return graph

    # -- ground-truth mode (a perceiving simulator; robosr.ros.observed drives these) -----------
    def shown_truth(self) -> P.TruthGraph:
        """The ``/robosr/ground_truth`` message of the state shown now."""
        truth = self._shown_truth
        if truth is None:
            raise ProtocolError(f"no {P.GROUND_TRUTH} message behind the graph shown (not in ground-truth mode?)")
        return truth

    def perceived(self, truth: P.TruthGraph) -> SceneGraph:
        """The ``/scene_graph`` graph published with ``truth`` (same timestamp): what the agent sees."""
        ts = truth.graph.timestamp
        if not self._wait_for(lambda: ts in self._perceived, self.timing.graph_timeout):
            raise InfrastructureError(f"no {P.SCENE_GRAPH} with the timestamp {ts} of the {P.GROUND_TRUTH} message "
                                      f"within {self.timing.graph_timeout} s")
        with self._cv:
            return self._graph_of(self._perceived[ts])

    def take_turn(self, turn: int, request: bool) -> P.TruthGraph:
        """Wait for the simulator's turn ``turn`` (asking for it on ``/robosr/frame_request`` if ``request``:
        the last command was not executed, so the simulator has not started a turn) and show its state."""
        def reached() -> bool:
            g = self._graph
            t = self._truths.get(g.timestamp) if g is not None else None
            return t is not None and t.turn >= turn

        if request:
            self.transport.publish(P.FRAME_REQUEST, P.frame_request_payload(turn))
        if not self._wait_for(reached, self.timing.trigger_timeout):  # it perceives meanwhile (graphs go on)
            raise InfrastructureError(f"the simulator did not start turn {turn} within {self.timing.trigger_timeout} s"
                                      + (f" of {P.FRAME_REQUEST}" if request else " of the executed command"))
        g = self.latest()
        self._show(g)
        return self.shown_truth()

    def spoken(self, grounded: str, text: str) -> None:
        """The runner grounded the agent's ``text`` as ``grounded``: publish ``text`` (the simulator grounds it)."""
        self._spoken = (grounded, text)

    def view(self) -> tuple[SceneGraph, tuple[str, ...], tuple[str, ...]]:
        if self._observed is None:
            raise ConfigError("RosEnvironment used before reset(task)")
        return self._observed

    def set_state(self, state: Any) -> None:
        raise ConfigError("over ROS the world is the simulator's: robosr cannot displace objects in it "
                          "(perturb mode needs the symbolic environment)")

    def step_action(self, act: Action | WorldOutcome, command: str) -> StepOutcome:
        """Refusals are decided here (never published); an accepted command goes to the simulator."""
        self.last_command = command
        if isinstance(act, WorldOutcome):
            return super().step_action(act, command)
        assert self.state is not None
        predicted = self.world.apply(self.state, act)
        if not predicted.ok:
            return super().step_action(predicted, command)
        out = self._remote(command, predicted)
        self.last_action = act
        return out

    def _remote(self, command: str, predicted: WorldOutcome) -> StepOutcome:
        before = self.latest()
        with self._cv:
            self._check()
            t_cmd = math.floor(self._clock() * 1000.0 + (self._offset or 0.0))
            trig0 = self._trigger_seq
        t0 = time.perf_counter()
        assert self._initial is not None
        self.transport.publish(P.SCENE_GRAPH_INIT, P.graph_payload(self._initial.nodes, self._initial.edges,
                                                                   self._initial.timestamp))
        said = self._spoken
        self.transport.publish(P.INSTRUCTION, said[1] if said is not None and said[0] == command else command)
        self._spoken = None
        triggered = self._wait_for(lambda: self._trigger_seq > trig0, self.timing.trigger_timeout)
        if triggered and self.timing.post_trigger:
            time.sleep(self.timing.post_trigger)
        same = (set(before.nodes), set(before.edges))
        hit: list[P.WireGraph] = []  # the graph that satisfied the wait, taken under the lock

        def fresh() -> bool:
            g = self._graph
            if g is not None and g.timestamp >= t_cmd and (_stable(g) or not triggered):
                hit[:] = [g]
                return True
            return False

        def changed() -> bool:
            g = self._graph
            return g is not None and (set(g.nodes), set(g.edges)) != same and fresh()

        # after a trigger, prefer a graph that shows the change: a duplicated or late trigger then
        # cannot pair this command with the state before it; an unchanged graph is accepted after the grace
        if not (triggered and self._wait_for(changed, self.timing.unchanged_grace)) and \
                not self._wait_for(fresh, self.timing.graph_timeout):
            raise InfrastructureError(f"no fresh {P.SCENE_GRAPH} (timestamp after the command) within "
                                      f"{self.timing.graph_timeout} s of {'the trigger' if triggered else 'the timeout'}")
        after = hit[0]
        graph = self._show(after)
        if triggered:
            self.latencies.append(time.perf_counter() - t0)
            status = Outcome.EXECUTED
        else:
            status = Outcome.NO_EFFECT if (set(after.nodes), set(after.edges)) == same else Outcome.TIMEOUT
        expected = _NOTE_STATUS.get(predicted.note, Outcome.EXECUTED) if predicted.note else Outcome.EXECUTED
        message = predicted.message if status is expected else (
            f"{predicted.message}; the simulator " + (f"signalled completion on {P.AGENT_TRIGGER}" if triggered else
                                                      f"sent no {P.AGENT_TRIGGER} within {self.timing.trigger_timeout} s"))
        return StepOutcome(status, command, graph, None, message)

    def end_episode(self, final_text: str = "Episode over.") -> None:
        """Publish ``/agent_over`` (final text + the final graph); the simulator moves on."""
        if self._over_sent:
            return
        self._over_sent = True
        self._over_at = time.monotonic()
        try:
            g = self.latest()
            if self.ground_truth:  # the agent's last view, not the evaluator's truth
                g = self._perceived.get(g.timestamp, g)
        except InfrastructureError:
            g = P.WireGraph(0, (), ())
        with contextlib.suppress(TransportError):
            self.transport.publish(P.AGENT_OVER, P.agent_over_text(final_text, g))

    def close(self) -> None:
        if not self._over_sent:
            self.end_episode()
        super().close()
        if self._owns:
            self.transport.close()


__all__ = ["AgentTiming", "RosEnvironment"]
