"""Closed-loop evaluation of the ``model`` agent with episodes batched through one ``generate``.

The bench runner steps one episode at a time; a local model is much faster when
the next action of many episodes is generated in one padded batch.  Here each
episode runs the unmodified :func:`robosr.bench.runner.run_episode` in its own
thread with a thin proxy agent; the proxies hand their observations to a hub
that calls :meth:`ModelAgent.act_batch` once every running episode is waiting.
Records, ``episodes.jsonl`` and ``summary.json`` are the bench's own.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robosr.agents.base import Observation
from robosr.errors import ConfigError
from robosr.schema.graph import SceneGraph

if TYPE_CHECKING:
    from robosr.agents.model import ModelAgent
    from robosr.bench.corrupt import Corruptor
    from robosr.tasks.task import Task


class _Hub:
    def __init__(self, agent: ModelAgent, batch_size: int) -> None:
        self.agent = agent
        self.batch_size = batch_size
        self.cv = threading.Condition()
        self.pending: list[tuple[int, Observation, tuple[str, ...]]] = []
        self.results: dict[int, str | BaseException] = {}
        self.live = 0
        self._next = 0
        self.batches: list[int] = []  # sizes of the generate calls, for diagnostics

    def enter(self) -> None:
        with self.cv:
            self.live += 1

    def leave(self) -> None:
        with self.cv:
            self.live -= 1
            self._flush()

    def ask(self, obs: Observation, history: tuple[str, ...]) -> str:
        with self.cv:
            slot = self._next
            self._next += 1
            self.pending.append((slot, obs, history))
            self._flush()
            while slot not in self.results:
                self.cv.wait()
            out = self.results.pop(slot)
        if isinstance(out, BaseException):
            raise out
        return out

    def _flush(self) -> None:
        """Generate once every running episode waits (or a full batch is ready); the lock is held."""
        if not self.pending or len(self.pending) < min(max(self.live, 1), self.batch_size):
            return
        batch, self.pending = self.pending[:self.batch_size], self.pending[self.batch_size:]
        self.batches.append(len(batch))
        try:
            replies: list[str | BaseException] = list(
                self.agent.act_batch([b[1] for b in batch], [b[2] for b in batch]))
        except Exception as exc:  # every waiting episode records the agent error
            replies = [exc] * len(batch)
        for (slot, _, _), reply in zip(batch, replies):
            self.results[slot] = reply
        self.cv.notify_all()


class _EpisodeProxy:
    """The agent one episode sees: its own memory of executed commands, generation via the hub."""

    name = "model"
    privileged = False

    def __init__(self, hub: _Hub) -> None:
        self.hub = hub
        self.history: list[str] = []

    def reset(self, instruction: str, graph: SceneGraph, task: Task | None = None) -> None:
        self.history = []

    def act(self, obs: Observation) -> str:
        if obs.previous_action and obs.previous_ok and len(self.history) < obs.step:
            self.history.append(obs.previous_action)
        return self.hub.ask(obs, obs.history or tuple(self.history))


def run_batched(tasks: Sequence[Task], agent_options: dict[str, Any], *, out_dir: str | Path, mode: str = "reference",
                seed: int = 0, batch_size: int = 8, max_steps: int | None = None,
                observe: Corruptor | None = None) -> dict[str, Any]:
    """Evaluate the ``model`` agent on ``tasks`` (resuming ``out_dir``); writes and returns the bench summary.
    ``observe`` corrupts what the model is shown (:mod:`robosr.bench.corrupt`)."""
    import dataclasses
    import time

    from robosr.agents.base import agent_config
    from robosr.agents.model import ModelAgent
    from robosr.bench.parallel import EPISODES, _check_run_file, load_episodes, run_config
    from robosr.bench.perturb import DEFAULT_PROBABILITY
    from robosr.bench.records import EpisodeRecord, Mode, episode_to_json
    from robosr.bench.report import build_summary, write_reports
    from robosr.bench.runner import DEFAULT_MAX_STEPS, resolve_profile, run_episode
    from robosr.fsio import append_jsonl

    if batch_size < 1:
        raise ConfigError(f"batch_size must be >= 1, got {batch_size}")
    try:
        run_mode = Mode(mode)
    except ValueError:
        raise ConfigError(f"unknown mode {mode!r}; expected one of {[m.value for m in Mode]}") from None
    budget = DEFAULT_MAX_STEPS[run_mode] if max_steps is None else max_steps
    cfg = agent_config("model", {**agent_options, "batch_size": batch_size})
    options = dataclasses.asdict(cfg)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    config = run_config("model", options, run_mode, seed, budget, DEFAULT_PROBABILITY, None,  # = run_benchmark's
                        resolve_profile(run_mode, None), observe)
    _check_run_file(out, config)
    path = out / EPISODES
    done: dict[str, EpisodeRecord] = {r.task_id: r for r in load_episodes(path) if r.seed == seed}
    todo = [t for t in tasks if t.id not in done]
    agent = cfg.build()
    assert isinstance(agent, ModelAgent)
    hub = _Hub(agent, batch_size)
    lock = threading.Lock()

    def one(task: Task) -> None:
        hub.enter()
        try:
            rec = run_episode(task, _EpisodeProxy(hub), mode=run_mode, seed=seed, max_steps=budget, observe=observe)
        finally:
            hub.leave()
        with lock:
            append_jsonl(path, episode_to_json(rec))
            done[task.id] = rec

    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=batch_size) as pool:
        for f in [pool.submit(one, t) for t in todo]:
            f.result()
    summary = build_summary([done[t.id] for t in tasks], config, wall_seconds=time.perf_counter() - t0, workers=1)
    write_reports(out, summary, plots=False)
    return summary
