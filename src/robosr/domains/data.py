"""Training samples from any domain: ``next_action``, ``forward``, ``inverse`` and ``goal_interp``.

For every task, the optimal plan is walked; at each state the builder emits the
next optimal action (planning), the effect of that action and of one refused
action (forward prediction, answered as a sorted fact diff or the refusal's reason
and message), and the action between consecutive states (inverse); once per task, the goal of the
instruction in the text form :func:`robosr.domains.goals.parse_goal_text` reads (goal_interp).  Scenes are
rendered with :func:`robosr.schema.text.render_compact` plus the domain's flag
states; the system prompt lists the domain's own command forms.  Records are
versioned JSON lines (or Parquet through pyarrow).
"""

from __future__ import annotations

import json
import random
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from robosr.domains.search import plan
from robosr.domains.spec import Domain
from robosr.domains.tasks import DomainTask
from robosr.domains.world import DomainWorld, DState
from robosr.errors import ConfigError, DataError
from robosr.fsio import atomic_write_text
from robosr.prompts import END, robosr_action_answer
from robosr.schema.text import render_compact

SAMPLE_FORMAT = "robosr.domain_sample"
TYPES = ("next_action", "forward", "inverse", "goal_interp")


def system_prompt(domain: Domain) -> str:
    forms = "; ".join(f"'{s}'" for a in domain.actions for s in a.syntax)
    return (f"You are RoBoSR, a robot task planner for the {domain.name} domain, reasoning over scene graphs. "
            f"Commands: {forms} (alternatives separated by '|', exact object names). Answer with one line "
            f"'Action: <command>', or 'Action: {END}' when the task is done.")


def scene_text(world: DomainWorld, state: DState) -> str:
    text = render_compact(world.to_graph(state), include_parts=True)
    flags = sorted(f"{f[1]} {f[0]}" for f in state.facts if len(f) == 2)
    return text + ("\nStates: " + "; ".join(flags) if flags else "")


def fact_diff(before: DState, after: DState) -> str:
    def show(f: tuple[str, ...]) -> str:
        return f"{f[0]}({', '.join(f[1:])})"

    lines = [f"- {show(f)}" for f in sorted(before.facts - after.facts)]
    lines += [f"+ {show(f)}" for f in sorted(after.facts - before.facts)]
    return "\n".join(lines) or "no change"


def _sample(kind: str, domain: Domain, task: DomainTask, step: int, user: str, answer: str) -> dict[str, Any]:
    return {"format": SAMPLE_FORMAT, "version": 1, "type": kind, "domain": domain.name, "task": task.id,
            "step": step, "messages": [{"role": "system", "content": system_prompt(domain)},
                                       {"role": "user", "content": user}], "answer": answer}


def task_samples(domain: Domain, task: DomainTask, *, seed: int = 0,
                 types: tuple[str, ...] = TYPES) -> Iterator[dict[str, Any]]:
    world = task.world(domain)
    goal = task.goal(world)
    result = plan(world, goal)
    if not result.solved:
        raise DataError(f"{task.source}: task {task.id!r} has no plan ({result.status.value}); cannot build samples")
    rng = random.Random(f"{seed}:{task.id}")
    actions = world.ground_actions()
    s = world.initial
    history: list[str] = []
    if "goal_interp" in types:
        from robosr.domains.goals import goal_text

        yield _sample("goal_interp", domain, task, 0,
                      f"Scene:\n{scene_text(world, s)}\nTask: {task.instruction}\nWhat is the goal? Answer with "
                      "facts like rel(a, b), !rel(a, b) and seq(rel, target: a|b < c), joined by ' & '.",
                      goal_text(goal))
    for k, a in enumerate((*result.actions, None)):
        scene = scene_text(world, s)
        if "next_action" in types:
            done = "; ".join(history)
            user = f"Scene:\n{scene}\nTask: {task.instruction}\n" + (f"Done: {done}\n" if done else "") + "Next action?"
            yield _sample("next_action", domain, task, k, user, robosr_action_answer(END if a is None else world.text(a)))
        if a is None:
            break
        nxt = world.apply(s, a).state
        if "forward" in types:
            yield _sample("forward", domain, task, k, f"Scene:\n{scene}\nCommand: {world.text(a)}\nWhat changes?",
                          fact_diff(s, nxt))
            refused = [b for b in rng.sample(actions, min(len(actions), 40)) if not world.apply(s, b).ok]
            if refused:
                b = refused[0]
                out = world.apply(s, b)
                yield _sample("forward", domain, task, k, f"Scene:\n{scene}\nCommand: {world.text(b)}\nWhat changes?",
                              f"refused ({out.reason}): {out.message}")
        if "inverse" in types:
            yield _sample("inverse", domain, task, k,
                          f"Before:\n{scene}\nAfter:\n{scene_text(world, nxt)}\nWhich command leads from before to after?",
                          world.text(a))
        history.append(world.text(a))
        s = nxt


def build_domain_data(domain: Domain, tasks: list[DomainTask], out: str | Path, *, seed: int = 0,
                      types: tuple[str, ...] = TYPES, fmt: str = "jsonl") -> dict[str, Any]:
    """Write ``samples.jsonl`` (or ``samples.parquet``) and ``manifest.json`` into ``out``; returns the manifest."""
    bad = [t for t in types if t not in TYPES]
    if bad:
        raise ConfigError(f"unknown sample types {bad}; known: {list(TYPES)}")
    if fmt not in ("jsonl", "parquet"):
        raise ConfigError(f"--format must be jsonl or parquet, got {fmt!r}")
    rows = [r for t in tasks for r in task_samples(domain, t, seed=seed, types=types)]
    d = Path(out)
    d.mkdir(parents=True, exist_ok=True)
    if fmt == "jsonl":
        path = d / "samples.jsonl"
        atomic_write_text(path, "".join(json.dumps(r, ensure_ascii=False) + "\n" for r in rows))
    else:
        import pyarrow as pa
        import pyarrow.parquet as pq

        path = d / "samples.parquet"
        table = pa.Table.from_pylist([{**r, "messages": json.dumps(r["messages"])} for r in rows])
        tmp = path.with_suffix(".parquet.tmp")
        pq.write_table(table, tmp)
        tmp.replace(path)
    counts = {t: sum(r["type"] == t for r in rows) for t in types}
    manifest = {"format": "robosr.domain_dataset", "version": 1, "domain": domain.name, "profile": domain.profile,
                "tasks": [t.id for t in tasks], "seed": seed, "counts": counts, "rows": len(rows), "file": path.name}
    atomic_write_text(d / "manifest.json", json.dumps(manifest, indent=2) + "\n")
    return manifest


__all__ = ["SAMPLE_FORMAT", "TYPES", "build_domain_data", "fact_diff", "scene_text", "system_prompt", "task_samples"]
