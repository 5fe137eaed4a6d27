"""Benchmark execution: resume from ``episodes.jsonl``, optional worker processes, reports.

Workers are ``spawn`` processes (safe on every platform, no forked state): each
builds the agent once from its registry name and options, receives picklable
tasks, and returns episode records as versioned JSON, which the parent
validates and appends in task order.  Nothing in an episode depends on the
process or the order it runs in (agents are reset per episode, perturbations
are keyed by seed and task id), so ``workers=K`` gives the same records as
``workers=1`` up to the timing fields.

``run.json`` pins the run's configuration: resuming into a folder that holds
another configuration is refused instead of mixing results.

Infrastructure (issue 10).  An episode that ended on an
:class:`~robosr.errors.InfrastructureError` (``EndReason.INFRASTRUCTURE``) is
recorded but unfinished: it is not scored, and a resume continues it from the
turn that failed, replaying the recorded replies of the turns before it
(:mod:`robosr.bench.resume`: exact, no endpoint call repeated) for agents that
support ``replay``, and re-runs it from the start for the others.  After
:data:`INFRA_PATIENCE` consecutive unfinished episodes the run stops early
instead of spending every episode's retries on a dead endpoint; the summary
counts what is unfinished.  An :class:`~robosr.errors.EndpointConfigError`
(HTTP 400/401/403/404) stops the run at once; finished episodes are kept.

Secrets.  Everything written (``run.json``, each episode line, the summary)
passes :func:`robosr.redact.redact_json`, with the values of the environment
variables that agent options name (``*_env``, e.g. ``api_key_env``) as known
secrets.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import multiprocessing as mp
import os
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robosr.agents.base import Agent, agent_class, agent_config
from robosr.bench.perturb import DEFAULT_PROBABILITY
from robosr.bench.records import EpisodeRecord, Mode, episode_from_json, episode_to_json
from robosr.bench.resume import resume_episode
from robosr.bench.runner import DEFAULT_MAX_STEPS, resolve_profile, run_episode, with_instructions
from robosr.errors import ConfigError, EndpointConfigError, SchemaError
from robosr.fsio import append_jsonl, atomic_write_json, atomic_write_text, ensure_dir
from robosr.redact import redact, redact_json
from robosr.textio import load_json, os_problem, parse_json
from robosr.world.profiles import Profile

if TYPE_CHECKING:
    from robosr.bench.corrupt import Corruptor
    from robosr.tasks.task import Task

RUN_FORMAT = "robosr.bench.run"
RUN_VERSION = 1
EPISODES = "episodes.jsonl"
RUN_FILE = "run.json"
INFRA_PATIENCE = 3  # consecutive unfinished (infrastructure) episodes before a run stops early


def secret_values(options: Mapping[str, Any]) -> tuple[str, ...]:
    """Values of the environment variables named by ``*_env`` options (API keys): never written."""
    out = []
    for k, v in options.items():
        if k.endswith("_env") and isinstance(v, str) and v and os.environ.get(v):
            out.append(os.environ[v])
    return tuple(out)


def run_config(agent: str, options: Mapping[str, Any], mode: Mode, seed: int, max_steps: int,
               perturb_probability: float, instructions: Mapping[int, str] | None,
               profile: Profile | str = Profile.GSR, observe: Corruptor | None = None) -> dict[str, Any]:
    digest = None
    if instructions:
        blob = json.dumps({str(k): v for k, v in sorted(instructions.items())}, ensure_ascii=False)
        digest = hashlib.sha256(blob.encode()).hexdigest()[:16]
    cls = agent_class(agent)
    doc = {"format": RUN_FORMAT, "version": RUN_VERSION, "agent": agent, "options": dict(options),
           "privileged": bool(cls.privileged), "mode": mode.value, "seed": seed,
           "max_steps": max_steps, "perturb_probability": perturb_probability, "instructions": digest,
           "profile": str(profile)}
    if cls.name != agent:  # a plug-in found by module path or entry point: reports show its own name
        doc["name"] = cls.name
    from robosr.bench.corrupt import Corruptor

    if isinstance(observe, Corruptor):  # only non-symbolic runs carry the keys: earlier folders still resume
        doc.update(observe="corrupted", noise_rate=observe.rate)
    elif observe is not None:
        doc.update(observe="perception", noise=observe.noise)
    return doc


def _check_run_file(out: Path, config: dict[str, Any]) -> bool:
    """Refuse a folder that holds another configuration; ``True`` when ``run.json`` is already there."""
    path = out / RUN_FILE
    if not path.exists():
        return False
    old = load_json(path, SchemaError)
    if isinstance(old, dict) and "profile" not in old:
        old = {**old, "profile": Profile.ROBOSR.value}  # runs before profiles used robosr's rules
    if old != config:
        diff = sorted(k for k in set(old) | set(config) if old.get(k) != config.get(k)) if isinstance(old, dict) \
            else ["the whole file"]
        raise ConfigError(f"{out} holds a run with a different configuration (differs in {diff}); "
                          f"use another --out folder or delete {path}")
    return True


def load_episodes(path: Path) -> list[EpisodeRecord]:
    """Finished episodes of ``episodes.jsonl``; a torn last line (crash mid-write, possibly inside a UTF-8
    character) is dropped from the file, any other bad line is an error naming it (the file is kept)."""
    if not path.exists():
        return []
    try:
        lines = path.read_bytes().split(b"\n")
    except OSError as exc:
        raise SchemaError(os_problem(exc, path)) from None
    if lines and not lines[-1].strip():
        lines.pop()
    records: list[EpisodeRecord] = []
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        where = f"{path}:{i + 1}"
        try:
            doc = parse_json(line, where, SchemaError, finite=True)
        except SchemaError:
            if i == len(lines) - 1:
                atomic_write_text(path, "".join(ln.decode("utf-8") + "\n" for ln in lines[:i]))
                break
            raise
        records.append(episode_from_json(doc, f"{path.name}:{i + 1}"))
    return records


# -- worker processes ----------------------------------------------------------------------
_WORKER: dict[str, Any] = {}


def _init_worker(agent: str, options: dict[str, Any], mode: str, seed: int, max_steps: int, p: float,
                 profile: str, observe: Corruptor | None = None) -> None:
    # An initializer that raises makes the pool respawn workers forever: keep the error for _work instead.
    try:
        built = agent_config(agent, options).build()
    except Exception as exc:
        _WORKER.update(error=f"agent {agent!r} could not be built in a worker: {type(exc).__name__}: {exc}")
        return
    _WORKER.update(agent=built, mode=mode, seed=seed, max_steps=max_steps, p=p, profile=profile, observe=observe,
                   error=None)


def _work(item: tuple[Task, str | None, EpisodeRecord | None]) -> dict[str, Any]:
    task, shown, prior = item
    w = _WORKER
    if w.get("error"):
        raise ConfigError(w["error"])

    def run(agent: Agent) -> EpisodeRecord:
        return run_episode(task, agent, mode=w["mode"], seed=w["seed"], max_steps=w["max_steps"], instruction=shown,
                           perturb_probability=w["p"], profile=w["profile"], observe=w["observe"])

    return episode_to_json(resume_episode(run, w["agent"], prior))


def execute(
    tasks: Sequence[Task],
    agent_name: str,
    agent_options: dict[str, Any],
    *,
    mode: Mode | str,
    seed: int,
    workers: int,
    out_dir: str | Path,
    instructions: Mapping[int, str] | None,
    max_steps: int | None,
    perturb_probability: float = DEFAULT_PROBABILITY,
    on_episode: Callable[[EpisodeRecord], None] | None = None,
    plots: bool = False,
    profile: Profile | str | None = None,
    patience: int = INFRA_PATIENCE,
    observe: Corruptor | None = None,
    env: Callable[[], Any] | None = None,
) -> dict[str, Any]:
    """``env``: makes the environment each episode runs in (a declarative domain's
    :class:`~robosr.domains.env.DomainEnvironment`; its ``profile`` is the run's), in this process."""
    from robosr.bench.report import build_summary, write_reports

    try:
        mode = Mode(mode)
    except ValueError:
        raise ConfigError(f"unknown mode {mode!r}; expected one of {[m.value for m in Mode]}") from None
    if env is None:
        prof: Any = resolve_profile(mode, profile)
    else:
        probe = env()
        check = getattr(probe, "check_mode", None)
        if check is not None:
            check(mode)
        prof = probe.profile
        if workers != 1:
            raise ConfigError(f"runs in another environment ({prof}) use workers=1, got {workers}")
    if workers < 1:
        raise ConfigError(f"workers must be >= 1, got {workers}")
    budget = DEFAULT_MAX_STEPS[mode] if max_steps is None else max_steps
    if budget < 1:
        raise ConfigError(f"max_steps must be >= 1, got {budget}")
    if not 0.0 <= perturb_probability <= 1.0:  # also refuses NaN
        raise ConfigError(f"perturb probability must be in [0, 1], got {perturb_probability}")
    ids = [t.id for t in tasks]
    dup = sorted({i for i in ids if ids.count(i) > 1}) if len(set(ids)) != len(ids) else []
    if dup:
        raise ConfigError(f"task ids must be unique to resume runs; duplicated: {dup[:5]}")
    cfg_obj = agent_config(agent_name, agent_options)  # validates the options before any work
    agent_options = dataclasses.asdict(cfg_obj)
    known = secret_values(agent_options)
    out = ensure_dir(out_dir)
    config = run_config(agent_name, agent_options, mode, seed, budget, perturb_probability, instructions, prof,
                        observe)
    run_doc = redact_json(config, known)
    # run.json is written with the first episode, so a run that fails before any work (an agent that
    # cannot be built, an option out of range) leaves the folder free for the corrected command.
    pinned = _check_run_file(out, run_doc)
    episodes_path = out / EPISODES
    wanted = set(ids)
    loaded = {(r.task_id, r.seed): r for r in load_episodes(episodes_path) if r.task_id in wanted}
    done = {k: r for k, r in loaded.items() if r.finished}  # unfinished episodes are resumed
    todo = [(t, s, loaded.get((t.id, seed))) for t, s in with_instructions(tasks, instructions)
            if (t.id, seed) not in done]  # an unfinished record comes along: its completed turns are replayed
    for r in done.values():
        if on_episode is not None:
            on_episode(r)
    t0 = time.perf_counter()
    streak: list[EpisodeRecord] = []
    stopped: str | None = None

    def pin() -> None:
        nonlocal pinned
        if not pinned:
            atomic_write_json(out / RUN_FILE, run_doc)
            pinned = True

    def finish(rec: EpisodeRecord, doc: dict[str, Any]) -> bool:
        """Record one episode; False when the run should stop (too many unfinished in a row)."""
        nonlocal stopped
        pin()
        append_jsonl(episodes_path, redact_json(doc, known))
        done[(rec.task_id, rec.seed)] = rec
        if on_episode is not None:
            on_episode(rec)
        if rec.finished:
            streak.clear()
            return True
        streak.append(rec)
        if len(streak) >= patience:
            stopped = (f"stopped after {len(streak)} consecutive episodes failed on infrastructure "
                       f"(last: {(rec.error or '').splitlines()[0] if rec.error else 'unknown'})")
            return False
        return True

    try:
        if todo and workers == 1:
            agent = cfg_obj.build()
            for task, shown, prior in todo:

                def run(a: Agent, task: Task = task, shown: str | None = shown) -> EpisodeRecord:
                    return run_episode(task, a, mode=mode, seed=seed, max_steps=budget, instruction=shown,
                                       perturb_probability=perturb_probability, profile=None if env else prof,
                                       observe=observe, env=env() if env is not None else None)

                rec = resume_episode(run, agent, prior)
                if not finish(rec, episode_to_json(rec)):
                    break
        elif todo:
            ctx = mp.get_context("spawn")
            chunk = max(1, len(todo) // (workers * 4))
            with ctx.Pool(min(workers, len(todo)), initializer=_init_worker,
                          initargs=(agent_name, agent_options, mode.value, seed, budget, perturb_probability,
                                    prof.value, observe)) as pool:
                for doc in pool.imap(_work, todo, chunksize=chunk):
                    if not finish(episode_from_json(doc, "worker"), doc):
                        break  # leaving the block terminates the workers
    except EndpointConfigError as exc:
        kept = sum(1 for r in done.values() if r.finished)
        msg = " ".join(redact(str(exc), known).split())
        raise EndpointConfigError(f"{msg}; the run stopped ({kept} finished episode(s) kept in {episodes_path})") \
            from None
    wall = time.perf_counter() - t0
    pin()
    records = [done[(t.id, seed)] for t in tasks if (t.id, seed) in done]
    summary = build_summary(records, config, wall_seconds=wall, workers=workers, total=len(tasks),
                            stopped=stopped, new_episodes=len(todo))
    summary = redact_json(summary, known)
    write_reports(out, summary, plots=plots)
    return summary
