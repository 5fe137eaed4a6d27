"""``domain``: the tasks of a declarative domain (:mod:`robosr.domains`) as a data source.

Unit ``i`` is task ``i % n`` of the domain's task files (the shipped examples when ``tasks`` is
empty), started from its initial scene (``i < n``) or after a seeded random walk of 1..``walk``
executable actions, then planned optimally to the goal (A* with the schema heuristic).  A task
whose goal cannot be reached from there gives no unit.  The episode's labels are the domain's
(:class:`~robosr.data.records.Dynamics` ``domain``); :mod:`robosr.data.domain` decomposes it.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, ClassVar

from robosr.data.records import Dynamics, Episode, TaskType, scene_key
from robosr.data.sources.base import SOURCES
from robosr.errors import ConfigError, DataError


@dataclass(frozen=True, slots=True)
class DomainSourceConfig:
    name: ClassVar[str] = "domain"
    domain: str = "household"  # a shipped name or a domain file
    tasks: str = ""  # a task file or folder ("" = the domain's shipped examples)
    walk: int = 3  # longest random walk before planning (0: initial scenes only)
    max_expansions: int = 200_000

    def build(self) -> DomainSource:
        if self.walk < 0 or self.max_expansions < 1:
            raise ConfigError(f"source 'domain': walk must be >= 0 and max_expansions >= 1, got {self.walk}, "
                              f"{self.max_expansions}")
        return DomainSource(self)


SOURCES.add("domain", DomainSourceConfig)


@lru_cache(maxsize=8)
def _load(domain: str, tasks: str) -> tuple[Any, tuple[Any, ...], str]:
    from robosr.domains.load import domain_ref, load_domain, shipped_tasks
    from robosr.domains.tasks import load_tasks

    dom = load_domain(domain)
    folder = tasks or str(shipped_tasks(dom.name))
    return dom, tuple(load_tasks(folder, dom)), domain_ref(dom)


class DomainSource:
    name = "domain"

    def __init__(self, cfg: DomainSourceConfig) -> None:
        self.cfg = cfg
        self.domain, self.tasks, self.ref = _load(cfg.domain, cfg.tasks)
        if not self.tasks:
            raise DataError(f"source 'domain': {cfg.tasks or cfg.domain} has no tasks")

    def unit(self, index: int, rng: random.Random) -> list[tuple[Episode, Any]] | None:
        from robosr.data.domain import TYPES, DomainTrace
        from robosr.domains.goals import goal_text
        from robosr.domains.search import plan

        task = self.tasks[index % len(self.tasks)]
        world = task.world(self.domain)
        goal = task.goal(world)
        s = world.initial
        walk = 0 if index < len(self.tasks) or not self.cfg.walk else rng.randint(1, self.cfg.walk)
        actions = world.ground_actions()
        for _ in range(walk):
            moves = [o.state for o in (world.apply(s, a) for a in rng.sample(actions, min(len(actions), 64)))
                     if o.ok and o.state != s]
            if not moves:
                break
            s = rng.choice(moves)
        result = plan(world, goal, s, max_expansions=self.cfg.max_expansions)
        if not result.solved:
            return None
        states = [s]
        for a in result.actions:
            states.append(world.apply(states[-1], a).state)
        trace = DomainTrace(self.domain, self.ref, world, states, list(result.actions), goal, goal_text(goal))
        graphs = tuple(trace.graph(x) for x in states)
        ep = Episode(source="domain", family=task.id, episode_id=f"{task.id}#{index}", scene_key=scene_key(graphs[0]),
                     graphs=graphs, actions=tuple(world.text(a) for a in result.actions),
                     instructions=(task.instruction,), optimal_from=(True,) * len(result.actions),
                     dynamics=Dynamics.DOMAIN,
                     meta={"task_types": [t.value for t in TYPES], "domain": self.ref, "task": task.id})
        return [(ep, trace)]


def domain_build_config(domain: str, tasks: str = "", *, samples: int | None = None, seed: int = 0,
                        walk: int = 3) -> Any:
    """A build of one domain's samples: the four types a domain has, in the smoke preset's proportions."""
    from robosr.data.config import BuildConfig

    src = DomainSourceConfig(domain=domain, tasks=tasks, walk=walk)
    n = len(src.build().tasks)
    mix = ((TaskType.NEXT_ACTION.value, 0.4), (TaskType.FORWARD.value, 0.25), (TaskType.INVERSE.value, 0.15),
           (TaskType.GOAL_INTERP.value, 0.2))
    return BuildConfig(samples=samples if samples is not None else 40 * n, mix=mix, sources=((src, 1.0),), seed=seed,
                       preset="domain", samples_per_unit=12, holdout_families=(), shard_rows=2_000)


__all__ = ["DomainSource", "DomainSourceConfig", "domain_build_config"]
