"""The paper's four questions at small scale (``robosr experiment q1|q2|q3|q4``).

* **q1 — scale of in-domain post-training**: an SFT model on general data, then continued on
  k = 12 / 24 / 36 planner trajectories per GSR cell (the ``ft`` preset), steps proportional to k;
* **q2 — data composition**: SFT on every sample type, then without scene abstraction
  (scene <-> text), forward, inverse or goal interpretation, the other types' counts unchanged;
* **q3 — augmentation and noise injection**: SFT with the data engine's augmentation views and
  prompt-graph noise versus without, each evaluated on true and on corrupted graphs;
* **q4 — SFT versus SFT + GRPO** (the world-model rewards plus the shaping reward, see
  :mod:`robosr.training.rewards`).

Every arm is evaluated closed-loop (reference protocol) on the same generated tasks, next to the
non-privileged symbolic ``interpreter`` as a reference row; trained arms are shared between
questions in one workspace (``q2``'s full arm is ``q3``'s augmented arm).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import Any

from robosr.experiments.report import write_outputs
from robosr.experiments.workspace import Options, Workspace

ALL_TYPES: list[str] = []  # task_types filter: every sample type
FT_KS = (12, 24, 36)
DROPS = {"scene abstraction": ("scene_to_text", "text_to_scene"), "forward": ("forward",),
         "inverse": ("inverse",), "goal interpretation": ("goal_interp",)}


def _sft(ws: Workspace, arm: str = "sft", task_types: list[str] | None = None) -> Path:
    return ws.train("sft", arm, ws.general_data(), steps=ws.opts.spec.sft_steps, task_types=task_types)


def q1_scale(ws: Workspace) -> dict[str, Any]:
    base = _sft(ws)
    summaries = [ws.evaluate("sft", base, label="SFT (no in-domain data)")]
    for k in FT_KS:
        model = ws.train("sft", f"ft{k}", ws.ft_data(k), steps=k * ws.opts.spec.ft_steps_per_k, init=base)
        summaries.append(ws.evaluate(f"ft{k}", model, label=f"SFT + FT k={k}"))
    return {"title": "Q1: in-domain post-training, k trajectories per GSR cell", "summaries": summaries,
            "notes": [f"FT continues the SFT model for {ws.opts.spec.ft_steps_per_k} x k steps on the ft preset "
                      "(generated GSR-cell tasks, task seed 1000; evaluation tasks use seed 0)"]}


def _drop_mix(ws: Workspace, drop: tuple[str, ...]) -> tuple[list[tuple[str, float]], int]:
    from robosr.data.config import preset

    cfg = preset("smoke", samples=ws.opts.spec.samples, seed=ws.opts.seed)
    total = sum(s for _, s in cfg.mix)
    kept = [(t, s) for t, s in cfg.mix if t not in drop]
    return kept, round(ws.opts.spec.samples * sum(s for _, s in kept) / total)


def q2_composition(ws: Workspace) -> dict[str, Any]:
    from robosr.data.config import preset

    full = _sft(ws, "sft-all", ALL_TYPES)
    summaries = [ws.evaluate("sft-all", full, label="all sample types")]
    for name, drop in DROPS.items():
        mix, samples = _drop_mix(ws, drop)
        slug = "no-" + "-".join(drop)
        data = ws.data(slug, dataclasses.replace(preset("smoke", samples=samples, seed=ws.opts.seed),
                                                 mix=tuple(mix)))
        model = ws.train("sft", slug, data, steps=ws.opts.spec.sft_steps, task_types=ALL_TYPES)
        summaries.append(ws.evaluate(slug, model, label=f"without {name}"))
    return {"title": "Q2: data composition (one sample type removed at a time)", "summaries": summaries,
            "notes": ["each arm trains on every remaining sample type; removed types are not replaced "
                      "(the other types keep their counts); same steps for every arm"]}


def q3_augmentation(ws: Workspace) -> dict[str, Any]:
    from robosr.data.augment import AugmentConfig

    aug = _sft(ws, "sft-all", ALL_TYPES)
    plain_data = ws.general_data("plain", views_per_unit=1, augment=AugmentConfig(noise_rate=0.0))
    plain = ws.train("sft", "sft-plain", plain_data, steps=ws.opts.spec.sft_steps, task_types=ALL_TYPES)
    summaries = []
    for arm, model, label in (("sft-all", aug, "augmented + noise"), ("sft-plain", plain, "no augmentation/noise")):
        summaries.append(ws.evaluate(arm, model, label=f"{label} / true graph"))
        summaries.append(ws.evaluate(arm, model, corrupted=True, label=f"{label} / corrupted"))
    return {"title": "Q3: augmentation and noise injection, evaluated on true and corrupted graphs",
            "summaries": summaries,
            "notes": [f"corrupted: --observe corrupted --noise-rate {ws.opts.noise_rate} (robosr.bench.corrupt)",
                      "augmented: 6 views per unit (renumbering, recolouring, shuffles, distractors), 10% of prompts "
                      "with a noisy graph; plain: the identity view only, no noise"]}


def q4_grpo(ws: Workspace) -> dict[str, Any]:
    sft = _sft(ws)
    data = ws.general_data()
    grpo = ws.train("grpo", "sft-grpo", data, steps=ws.opts.spec.grpo_steps, init=sft)
    curve_path = ws.root / "train" / "sft-grpo" / "reward_curve.json"
    summaries = [ws.evaluate("sft", sft, label="SFT"), ws.evaluate("sft-grpo", grpo, label="SFT + GRPO")]
    notes = []
    if curve_path.is_file():
        from robosr.experiments.workspace import load_json

        steps = load_json(curve_path)["steps"]
        if steps:
            notes.append(f"GRPO reward (mean per step) {steps[0]['reward']:.3f} -> {steps[-1]['reward']:.3f} over "
                         f"{len(steps)} steps; groups with zero reward variance at the last step: "
                         f"{steps[-1].get('frac_reward_zero_std', float('nan')):.2f} ({curve_path})")
    return {"title": "Q4: SFT versus SFT + GRPO", "summaries": summaries, "notes": notes}


EXPERIMENTS: dict[str, Callable[[Workspace], dict[str, Any]]] = {
    "q1": q1_scale, "q2": q2_composition, "q3": q3_augmentation, "q4": q4_grpo}


def run_experiment(name: str, opts: Options, *, log: Callable[[str], None] = print, plots: bool = True
                   ) -> dict[str, Any]:
    """Run (or resume) experiment ``name`` in ``opts.out``; writes ``<name>/table.md``, ``failures.png``
    and ``results.json``."""
    from robosr.errors import ConfigError

    if name not in EXPERIMENTS:
        raise ConfigError(f"unknown experiment {name!r}; expected one of {sorted(EXPERIMENTS)}")
    ws = Workspace(opts, log)
    res = EXPERIMENTS[name](ws)
    res["summaries"].append(ws.baseline())
    if name == "q3":
        res["summaries"].append(ws.baseline(corrupted=True))
    out = ws.root / name
    out.mkdir(parents=True, exist_ok=True)
    notes = [*res["notes"], f"scale: {opts.scale.value} ({_model_words(opts)}); evaluation: "
             f"{len(ws.tasks())} generated tasks (seed 0), reference protocol"]
    files = write_outputs(out, res["title"], res["summaries"], notes, plots=plots)
    doc = {"format": "robosr.experiment", "version": 1, "experiment": name, "scale": opts.scale.value,
           "title": res["title"], "notes": notes,
           "arms": [{"label": s["label"], "task_progress": s["overall"]["task_progress"],
                     "success_rate": s["overall"]["success_rate"], "n": s["overall"]["n"],
                     "failures": s["overall"]["failures"], "cells": {c: v["task_progress"] for c, v in s["cells"].items()}}
                    for s in res["summaries"]],
           "files": [str(f) for f in files]}
    ws.write(f"{name}/results.json", doc)
    return doc


def _model_words(opts: Options) -> str:
    from robosr.experiments.workspace import Scale

    return ("tiny Qwen3 from config: 2 layers, hidden 64, trained BPE tokenizer, every weight trained"
            if opts.scale is Scale.TINY else "SmolLM2-135M-Instruct + LoRA r=16")
