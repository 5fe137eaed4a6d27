"""Dataset rows and episodes: the contract between sources, the engine, training and ``verify``.

A row is a plain dict with exactly :data:`COLUMNS` (the dataset schema of the project's
interface contract); episodes are what sources hand to the decomposer.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from robosr.schema.graph import SceneGraph
from robosr.world.goals import Goal


class TaskType(StrEnum):
    SCENE_TO_TEXT = "scene_to_text"
    TEXT_TO_SCENE = "text_to_scene"
    NEXT_ACTION = "next_action"
    FORWARD = "forward"
    INVERSE = "inverse"
    GOAL_INTERP = "goal_interp"


class Dynamics(StrEnum):
    """Which transition model produced (and re-checks) an episode's labels."""

    ROBOSR = "robosr"  # robosr's world model (World.apply): full replay in verify
    SYMBOLIC = "symbolic"  # robosr.data.sources.symbolic verb-effect rules (VirtualHome, EPIC)
    RECORDED = "recorded"  # per-step graphs recorded from an external simulator/PDDL stepper
    DOMAIN = "domain"  # a declarative domain's rules (robosr.domains; meta names the domain): full replay


SPLITS = ("train", "validation", "test")
# Why a row is held out (held-out rows live only in ``test``): not at all, its task family, or (set by
# the goal decomposer) its goal construction.
HELDOUT = ("none", "family", "construction")

COLUMNS = ("sample_id", "task_type", "source", "family", "split", "heldout", "trajectory_id", "messages",
           "scene_graph", "goal", "instruction", "valid_objects", "reference", "meta")

Row = dict[str, Any]


@dataclass(frozen=True, slots=True)
class Episode:
    """One trajectory ``SG_0 -a_0-> SG_1 ... SG_T`` of a task, as a source delivers it.

    ``optimal_from[t]`` says whether ``actions[t:]`` is an optimal plan from ``graphs[t]`` to the goal
    (so ``actions[t]`` is a valid ``next_action`` target); perturbation steps are ``False``.
    """

    source: str
    family: str
    episode_id: str
    scene_key: str
    graphs: tuple[SceneGraph, ...]
    actions: tuple[str, ...]
    instructions: tuple[str, ...] = ()
    goal: Goal | None = None
    optimal_from: tuple[bool, ...] = ()
    dynamics: Dynamics = Dynamics.ROBOSR
    meta: dict[str, Any] = field(default_factory=dict, hash=False, compare=False)


def dedup_key(messages: list[dict[str, str]]) -> int:
    """64-bit hash of prompt + answer (all message contents); equal keys mean duplicate samples."""
    h = hashlib.blake2b(digest_size=8)
    for m in messages:
        h.update(m["content"].encode())
        h.update(b"\x00")
    return int.from_bytes(h.digest(), "little")


def scene_key(graph: SceneGraph) -> str:
    """Order-independent fingerprint of a scene (split leakage is checked on it)."""
    parts = sorted(f"{n.id}({n.state})" for n in graph.nodes) + sorted(str(e) for e in graph.edges)
    return hashlib.blake2b("|".join(parts).encode(), digest_size=8).hexdigest()
