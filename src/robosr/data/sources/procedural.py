"""Procedural tabletop trajectories from robosr's world model and optimal planner.

Each unit draws a random scene and a task family, plans it optimally (A*), and with
``recover_rate`` also a recovered trajectory: at a random step the scene is perturbed by a valid
but off-plan command (someone moved something) and the planner finds the plan that restores the goal.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field
from typing import ClassVar

from robosr.data.decompose import RobosrTrace, all_actions
from robosr.data.families import FAMILIES
from robosr.data.records import Dynamics, Episode, scene_key
from robosr.data.scenes import SceneSpec, random_scene
from robosr.data.sources.base import SOURCES, UnitEpisodes
from robosr.errors import ConfigError
from robosr.planning.search import plan
from robosr.world.goals import ground
from robosr.world.model import Action, State, World


@dataclass(frozen=True, slots=True)
class ProceduralConfig:
    name: ClassVar[str] = "procedural"
    families: tuple[str, ...] = tuple(FAMILIES)
    scene: SceneSpec = field(default_factory=SceneSpec)
    recover_rate: float = 0.6
    phrasings: int = 8
    max_expansions: int = 4000
    max_plan_length: int = 12
    attempts: int = 30

    def build(self) -> ProceduralSource:
        unknown = [f for f in self.families if f not in FAMILIES]
        if unknown:
            raise ConfigError(f"unknown task families {unknown}; known: {sorted(FAMILIES)}")
        if not self.families:
            raise ConfigError("procedural source needs at least one task family")
        return ProceduralSource(self)


SOURCES.add("procedural", ProceduralConfig)


def _rollout(world: World, s: State, actions: tuple[Action, ...]) -> list[State]:
    states = [s]
    for a in actions:
        out = world.apply(states[-1], a)
        if not out.ok:  # pragma: no cover - the planner only returns valid plans
            raise AssertionError(f"planner returned an invalid step {world.text(a)}: {out.message}")
        states.append(out.state)
    return states


class ProceduralSource:
    name = "procedural"

    def __init__(self, cfg: ProceduralConfig) -> None:
        self.cfg = cfg

    def unit(self, index: int, rng: random.Random) -> UnitEpisodes | None:
        cfg = self.cfg
        for _attempt in range(cfg.attempts):
            scene = random_scene(rng, cfg.scene)
            family = rng.choice(cfg.families)
            task = FAMILIES[family](scene, rng, cfg.phrasings)
            if task is None:
                continue
            world = World(scene)
            gg = ground(task.goal, world)
            res = plan(world, gg, max_expansions=cfg.max_expansions)
            if not res.solved or not 0 < res.length <= cfg.max_plan_length:
                continue
            key = scene_key(scene)
            tag = f"proc-{index:07d}"
            states = _rollout(world, world.initial, res.actions)
            tr = RobosrTrace(world, states, list(res.actions))
            opt = Episode("procedural", task.family, f"{tag}-opt", key, tuple(tr.graph(s) for s in states),
                          res.texts, task.instructions, task.goal, (True,) * res.length, Dynamics.ROBOSR)
            out: UnitEpisodes = [(opt, tr)]
            if rng.random() < cfg.recover_rate:
                rec = self._recover(world, gg, tr, rng, index)
                if rec is not None:
                    rtr, k = rec
                    texts = tuple(world.text(a) for a in rtr.actions if a is not None)
                    flags = tuple(i != k for i in range(len(texts)))
                    out.append((Episode("procedural", task.family, f"{tag}-rec", key,
                                        tuple(rtr.graph(s) for s in rtr.states), texts, task.instructions,
                                        task.goal, flags, Dynamics.ROBOSR,
                                        {"perturbation_steps": [k]}), rtr))
            return out
        return None

    def _recover(self, world: World, gg: object, tr: RobosrTrace, rng: random.Random,
                 index: int) -> tuple[RobosrTrace, int] | None:
        k = rng.randrange(len(tr.actions))
        s = tr.states[k]
        pool = all_actions(world)
        for _ in range(15):
            a = rng.choice(pool)
            if a == tr.actions[k]:
                continue
            out = world.apply(s, a)
            if not out.ok or out.state == s:
                continue
            res = plan(world, gg, out.state, max_expansions=self.cfg.max_expansions)  # type: ignore[arg-type]
            if not res.solved:
                continue
            prefix = list(tr.actions[:k]) + [a]
            states = tr.states[: k + 1] + _rollout(world, out.state, res.actions)
            rtr = RobosrTrace(world, states, prefix + list(res.actions), tr.graph_cache)
            return rtr, k
        return None
