"""Corrupted observations (``robosr bench gsr --observe corrupted --noise-rate R``).

The paper evaluates agents on corrupted or incomplete scene graphs.  Here the environment keeps the
true state (commands are checked and applied on it, episodes are scored on it) and only the graph
*shown to the agent* is damaged, with the data engine's noise model (:mod:`robosr.schema.noise`):

* edges and states (:func:`~robosr.schema.noise.corrupt`): ``max(1, round(R x location edges))``
  draws of a dropped, spurious or wrong edge or a flipped open/closed state;
* objects (:func:`~robosr.schema.noise.corrupt_objects`): each object but the table is, with
  probability ``R / 4``, renamed (another instance of its family) or missing.

``R = 0`` shows the true graph (the run is the symbolic one exactly).  The damage of a turn is a
pure function of ``(seed, task_id, turn)`` (a BLAKE2-seeded generator, stable across processes),
so a run is reproducible whatever the worker count; each step records what was damaged and the
true graph (:class:`~robosr.bench.records.Corruption`).
"""

from __future__ import annotations

import hashlib
import random
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from robosr.errors import ConfigError
from robosr.schema.graph import SceneGraph
from robosr.schema.noise import corrupt, corrupt_objects

DEFAULT_NOISE_RATE = 0.2
OBJECT_SHARE = 0.25  # per-object probability of a rename/missing object, as a share of R


class Observe(StrEnum):
    """What the agent is shown: the true graph or a corrupted one."""

    TRUE = "true"
    CORRUPTED = "corrupted"
    PERCEPTION = "perception"  # render -> perceive -> belief (robosr.sim.observer), at a noise level


def corruption_rng(seed: int, task_id: str, turn: int) -> random.Random:
    digest = hashlib.blake2b(f"robosr.corrupt:{seed}:{task_id}:{turn}".encode(), digest_size=8).digest()
    return random.Random(int.from_bytes(digest, "big"))


@dataclass(frozen=True, slots=True)
class Corruptor:
    """The observation model of ``--observe corrupted`` (picklable: it travels to worker processes)."""

    rate: float = DEFAULT_NOISE_RATE

    def __post_init__(self) -> None:
        if not 0.0 <= self.rate <= 1.0:
            raise ConfigError(f"noise rate must be in [0, 1], got {self.rate}")

    def observe(self, graph: SceneGraph, *, seed: int, task_id: str, turn: int) -> tuple[SceneGraph, tuple[str, ...]]:
        """The graph shown at ``turn`` and what was damaged (``()``: the true graph)."""
        if self.rate == 0.0:
            return graph, ()
        rng = corruption_rng(seed, task_id, turn)
        g, ops = corrupt(graph, rng, self.rate)
        g, obj_ops = corrupt_objects(g, rng, self.rate * OBJECT_SHARE)
        return g, ops + obj_ops


def observation_model(observe: Observe | str, noise_rate: float = DEFAULT_NOISE_RATE,
                      noise: str = "moderate") -> Any:
    """``None`` for the true graph (``symbolic`` is a synonym of ``true``), the corruptor
    (``--observe corrupted --noise-rate R``) or the perception model (``--observe perception
    --noise clean|moderate|heavy``; needs the ``perception`` extra)."""
    try:
        kind = Observe("true" if observe == "symbolic" else observe)
    except ValueError:
        raise ConfigError(f"unknown observation {observe!r}; expected one of "
                          f"{[o.value for o in Observe] + ['symbolic']}") from None
    if kind is Observe.PERCEPTION:
        try:
            from robosr.sim.observer import Perception
        except ModuleNotFoundError as exc:
            raise ConfigError(f"--observe perception needs the perception extra ({exc.name} is missing): "
                              "pip install 'robosr[perception]'") from None
        return Perception(noise)
    return Corruptor(noise_rate) if kind is Observe.CORRUPTED else None


__all__ = ["DEFAULT_NOISE_RATE", "Corruptor", "Observe", "corruption_rng", "observation_model"]
