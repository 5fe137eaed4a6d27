"""In-domain trajectories for post-training (the paper's RoBoSR-8B-FT): procedural GSR-cell tasks.

Unit ``i`` is task ``i // 9`` of cell ``i % 9`` (SOD/SAS/GCG x easy/medium/difficult) drawn by
:func:`robosr.tasks.generate.generate_task` with ``task_seed``, planned optimally: ``per_cell`` units
per cell give the paper's k trajectories per cell (k = 12, 24, 36).  The tasks are generated, never
the evaluation configs: a task whose scene equals a bundled GSR config's scene is refused, and the
seed is kept apart from the seeds the experiments evaluate on (:data:`EVAL_SEEDS`).
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from functools import lru_cache
from typing import ClassVar

from robosr.data.decompose import RobosrTrace
from robosr.data.records import Dynamics, Episode, scene_key
from robosr.data.sources.base import SOURCES, UnitEpisodes
from robosr.errors import ConfigError
from robosr.planning.search import plan
from robosr.tasks.generate import ALL_CELLS, generate_task
from robosr.world.goals import ground
from robosr.world.model import World

EVAL_SEEDS = (0,)  # the experiments evaluate on generate_tasks(n, 0) and the bundled GSR configs
DEFAULT_TASK_SEED = 1_000


@lru_cache(maxsize=1)
def _evaluation_scenes() -> frozenset[str]:
    from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path

    return frozenset(scene_key(t.graph) for t in load_gsr_tasks(sample_configs_path()))


@dataclass(frozen=True, slots=True)
class GsrCellsConfig:
    name: ClassVar[str] = "gsr_cells"
    per_cell: int = 12
    task_seed: int = DEFAULT_TASK_SEED
    max_expansions: int = 50_000

    def build(self) -> GsrCellsSource:
        if self.per_cell < 1:
            raise ConfigError(f"gsr_cells: per_cell must be >= 1, got {self.per_cell}")
        if self.task_seed in EVAL_SEEDS:
            raise ConfigError(f"gsr_cells: task_seed {self.task_seed} is an evaluation seed {EVAL_SEEDS}; "
                              "post-training must never see the evaluation tasks")
        return GsrCellsSource(self)


SOURCES.add("gsr_cells", GsrCellsConfig)


class GsrCellsSource:
    name = "gsr_cells"

    def __init__(self, cfg: GsrCellsConfig) -> None:
        self.cfg = cfg

    def unit(self, index: int, rng: random.Random) -> UnitEpisodes | None:
        cfg = self.cfg
        suite, level = ALL_CELLS[index % len(ALL_CELLS)]
        k = index // len(ALL_CELLS)
        if k >= cfg.per_cell:
            return None
        task = generate_task(suite, level, k, cfg.task_seed, 181 + index)
        key = scene_key(task.graph)
        if key in _evaluation_scenes():
            return None
        world = World(task.graph)
        res = plan(world, ground(task.goal, world), max_expansions=cfg.max_expansions)
        if not res.solved or res.length == 0:
            return None
        states = [world.initial]
        for a in res.actions:
            states.append(world.apply(states[-1], a).state)
        tr = RobosrTrace(world, states, list(res.actions))
        ep = Episode("gsr_cells", f"{suite}/{level}", f"cell-{task.id}", key, tuple(tr.graph(s) for s in states),
                     res.texts, tuple(task.phrasings) or (task.instruction,), task.goal, (True,) * res.length,
                     Dynamics.ROBOSR, {"cell": f"{suite}/{level}", "task": task.id})
        return [(ep, tr)]
