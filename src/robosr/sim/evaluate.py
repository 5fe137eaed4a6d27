"""Render -> perceive -> compare with ground truth, over GSR configs, generated tasks or clutter scenes.

Cases: a config's objects at their ``position``s; a generated task laid out by :func:`layout` at its
initial state and at ``walk`` further reachable states (seeded random legal commands, kept when the
benchmark's analyser can express them), whose truth is the world-model state's graph; a clutter
scene, whose truth is the ``full`` rules on the true poses plus amodal occlusion.  ``source="poses"`` skips rendering and
applies the rules to the true poses; ``source="render"`` renders at ``noise``, perceives and scores
against the observable graph (:mod:`robosr.perception.metrics`).
"""

from __future__ import annotations

import random
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from robosr.perception.camera import Camera, default_camera
from robosr.perception.metrics import FrameScore, score_frame
from robosr.perception.objects import ObjectGeometry
from robosr.perception.pipeline import Perceiver
from robosr.perception.rules import RULE_SETS
from robosr.schema.graph import SceneGraph
from robosr.sim.clutter import amodal_occlusion, clutter_camera, clutter_scene
from robosr.sim.layout import layout, layout_from_objects, representable
from robosr.sim.noise import apply_noise
from robosr.sim.scene import build_scene, render_scene

MIN_VISIBLE_PIXELS = 20
"""An object is observable in a 640 x 480 view with at least this many visible pixels (scaled by area)."""


@dataclass(frozen=True, slots=True)
class Case:
    id: str
    objects: tuple[ObjectGeometry, ...]
    rules: str  # gsr | full
    clutter: bool = False
    stored: tuple[tuple[str, ...], tuple[str, ...]] | None = None  # a config's stored graph: the truth


def config_cases(raw_configs: Sequence[dict[str, Any]]) -> Iterator[Case]:
    from robosr.perception.gsr import config_objects

    for cfg in raw_configs:
        objs, _ = config_objects(cfg)
        sg = cfg.get("scene_graph") or {}
        stored = (tuple(sg.get("nodes") or ()), tuple(sg.get("edges") or ()))
        yield Case(f"config-{cfg.get('number')}", tuple(objs), "gsr", stored=stored)


def task_cases(tasks: Sequence[Any], walk: int = 2, seed: int = 0) -> Iterator[Case]:
    from robosr.schema.wire import to_wire
    from robosr.world.model import CLOSE_V, IN, MOVE, ON, OPEN_V, Action, World

    def stored(g: SceneGraph) -> tuple[tuple[str, ...], tuple[str, ...]]:
        nodes, edges = to_wire(g)
        return tuple(nodes), tuple(edges)

    for task in tasks:
        lay = layout(task.graph)
        yield Case(f"{task.id}/0", tuple(lay.objects()), "gsr", stored=stored(task.graph))
        world, rng = World(task.graph), random.Random(f"{seed}:{task.id}")
        state = world.initial
        for step in range(1, walk + 1):
            acts = [Action(v, x) for x in range(world.n) for v in (OPEN_V, CLOSE_V)]
            acts += [Action(MOVE, x, y, r) for x in range(world.n) for y in range(world.n) for r in (IN, ON)]
            rng.shuffle(acts)
            for a in acts:
                out = world.apply(state, a)
                if out.ok and out.state != state and representable(g := world.to_graph(out.state)):
                    state = out.state
                    lay = layout(g, lay)
                    yield Case(f"{task.id}/{step}", tuple(lay.objects()), "gsr", stored=stored(g))
                    break
            else:
                break


def clutter_cases(n: int, seed: int = 0) -> Iterator[Case]:
    for k in range(n):
        yield Case(f"clutter-{seed}-{k}", tuple(clutter_scene(seed * 100_003 + k)), "full", clutter=True)


def seed_layout(graph: SceneGraph, objects: Sequence[ObjectGeometry]) -> Any:
    return layout_from_objects(graph, {o.name: o for o in objects})


def _truth(case: Case, rules: Any, objs: Sequence[ObjectGeometry]) -> SceneGraph:
    """The ground-truth graph: a config's stored ``scene_graph`` or the world-model state a layout was
    made for (so ``poses`` checks the rules against it), else (clutter) the rules on the true poses."""
    if case.stored is not None:
        from robosr.schema.wire import from_wire

        return from_wire(list(case.stored[0]), list(case.stored[1]))
    return rules.graph(objs)


def evaluate_case(case: Case, *, source: str = "render", noise: str = "clean", seed: int = 0,
                  camera: Camera | None = None, stride: int = 1) -> tuple[FrameScore, float, dict[str, Any]]:
    """``(score, perception ms, per-frame record)`` of one case."""
    import time

    rules = RULE_SETS.get(case.rules)().build()
    truth_objs = list(case.objects)
    if source == "poses":
        truth = _truth(case, rules, truth_objs)
        t0 = time.perf_counter()
        got = rules.graph(truth_objs)
        ms = (time.perf_counter() - t0) * 1e3
        score = score_frame(got, truth_objs, truth, truth_objs, [o.name for o in truth_objs])
        return score, ms, {"id": case.id, **score.to_json()}
    cam = camera or (clutter_camera() if case.clutter else default_camera())
    scene = build_scene(truth_objs)
    frame, rend = render_scene(scene, cam, amodal=case.clutter)
    min_px = max(3, round(MIN_VISIBLE_PIXELS * cam.width * cam.height / (640 * 480)))
    if case.clutter:
        truth_objs = amodal_occlusion(truth_objs, scene.owners, rend, rules.tolerances)
    truth = _truth(case, rules, truth_objs)
    counts = np.bincount(rend.ids.ravel())
    observable = [scene.owners[i] for i in scene.owners if i < len(counts) and counts[i] >= min_px]
    noisy = apply_noise(frame, noise, seed)
    perceiver = Perceiver(rules=rules, stride=stride)
    p = perceiver.perceive(noisy, cam)
    score = score_frame(p.graph, p.objects, truth, truth_objs, observable)
    return score, p.ms, {"id": case.id, "ms": round(p.ms, 2), **score.to_json()}


__all__ = ["MIN_VISIBLE_PIXELS", "Case", "clutter_cases", "config_cases", "evaluate_case", "task_cases"]
