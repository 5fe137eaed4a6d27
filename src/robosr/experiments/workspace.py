"""The shared machinery of the paper's experiments: data builds, a base model, trainings, evaluations.

An experiment folder holds one sub-folder per artefact (``data/<name>``, ``base``, ``train/<arm>``,
``eval/<arm>``); every step is skipped when its output is already there, so a rerun of
``robosr experiment NAME`` resumes where it stopped.  Two scales:

* ``tiny`` — the from-config tiny Qwen3 (2 layers, hidden 64, a BPE tokenizer trained on the data;
  every weight trains): minutes on a CPU, the CI smoke scale;
* ``smollm2`` — SmolLM2-135M-Instruct with LoRA (the shipped ``smollm2_135m_*`` recipes): hours on a
  CPU, minutes on a GPU.

Evaluation is closed-loop, GSR-bench's reference protocol, on generated tasks of the nine cells
(:func:`robosr.tasks.generate.generate_tasks` with seed 0, which training data never uses), the
true graph or one corrupted by the data engine's noise model.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

from robosr.errors import ConfigError
from robosr.fsio import atomic_write_json

EVAL_SEED = 0

Log = Callable[[str], None]


class Scale(StrEnum):
    TINY = "tiny"
    SMOLLM2 = "smollm2"


@dataclass(frozen=True, slots=True)
class ScaleSpec:
    """Step counts and sizes of one scale (the recipes give everything else)."""

    prefix: str  # bundled recipe prefix
    samples: int  # data-engine samples of a general (smoke-mix) build
    sft_steps: int
    ft_steps_per_k: int  # in-domain post-training steps per trajectory per cell
    grpo_steps: int
    eval_per_cell: int
    max_new_tokens: int


SCALES = {
    Scale.TINY: ScaleSpec("tiny", samples=600, sft_steps=120, ft_steps_per_k=2, grpo_steps=8, eval_per_cell=2,
                          max_new_tokens=40),
    Scale.SMOLLM2: ScaleSpec("smollm2_135m", samples=4000, sft_steps=600, ft_steps_per_k=10, grpo_steps=60,
                             eval_per_cell=10, max_new_tokens=64),
}


@dataclass(frozen=True, slots=True)
class Options:
    out: Path
    scale: Scale = Scale.TINY
    seed: int = 0
    eval_per_cell: int | None = None  # None: the scale's
    noise_rate: float = 0.2  # corrupted evaluations
    threads: int = 1  # torch CPU threads

    @property
    def spec(self) -> ScaleSpec:
        return SCALES[self.scale]


class Workspace:
    """One experiment folder; every method returns an existing result instead of recomputing it."""

    def __init__(self, opts: Options, log: Log = print) -> None:
        self.opts = opts
        self.root = opts.out.resolve()
        self.root.mkdir(parents=True, exist_ok=True)
        self.log = log
        self._base: Path | None = None

    # -- data ------------------------------------------------------------------------------------
    def data(self, name: str, cfg: Any) -> Path:
        """A data-engine build (``cfg``: :class:`robosr.data.config.BuildConfig`) under ``data/<name>``."""
        from robosr.data.engine import build, load_manifest

        out = self.root / "data" / name
        m = load_manifest(out) if out.exists() else None
        if m is not None and m.get("complete"):
            return out
        summary = build(cfg, out)
        self.log(f"data {name}: {summary.rows} samples {summary.counts}")
        return out

    def general_data(self, name: str = "general", **sampling: Any) -> Path:
        """The smoke mix of every sample type at this scale; ``sampling`` overrides MixConfig fields,
        ``mix`` the task-type shares."""
        from robosr.data.config import preset

        mix = sampling.pop("mix", None)
        cfg = preset("smoke", samples=self.opts.spec.samples, seed=self.opts.seed)
        if mix is not None:
            cfg = dataclasses.replace(cfg, mix=tuple(mix))
        if sampling:
            cfg = dataclasses.replace(cfg, sampling=dataclasses.replace(cfg.sampling, **sampling))
        cfg.validate()
        return self.data(name, cfg)

    def ft_data(self, k: int) -> Path:
        from robosr.data.config import ft_preset

        return self.data(f"ft{k}", ft_preset(k, seed=self.opts.seed))

    # -- models ----------------------------------------------------------------------------------
    def base(self, corpus: Path) -> Path:
        """The base model: the tiny Qwen3 with a tokenizer trained on ``corpus``, or SmolLM2-135M."""
        from robosr.training import models
        from robosr.training.config import bundled_recipe, load_recipe
        from robosr.training.demo import _texts

        out = self.root / "base"
        if (out / "config.json").is_file():
            return out
        if self.opts.scale is Scale.SMOLLM2:
            return Path(models.export_base(load_recipe(bundled_recipe("smollm2_135m_sft")).model, out))
        tok = models.train_tiny_tokenizer(_texts(corpus), self.root / "tokenizer", vocab_size=1024)
        return Path(models.build_tiny_qwen3(tok, out, layers=2, hidden=64, intermediate=128))

    def _recipe(self, stage: str, arm: str, data: Path, steps: int, init: Path | None,
                task_types: list[str] | None, base: Path) -> Any:
        from robosr.training.config import bundled_recipe, load_recipe

        r = load_recipe(bundled_recipe(f"{self.opts.spec.prefix}_{stage}"))
        lora = r.lora.enabled
        model_path = str(init) if init is not None and not lora else str(base)
        model = dataclasses.replace(r.model, path=model_path, gguf_file=None)
        train = dataclasses.replace(r.train, output_dir=str(self.root / "train" / arm), max_steps=steps,
                                    seed=self.opts.seed)
        spec = dataclasses.replace(r.data, train=str(data),
                                   task_types=r.data.task_types if task_types is None else task_types)
        return dataclasses.replace(r, model=model, train=train, data=spec,
                                   adapter=str(init) if init is not None and lora else None, name=f"{r.name}:{arm}")

    def train(self, stage: str, arm: str, data: Path, *, steps: int, init: Path | None = None,
              task_types: list[str] | None = None) -> Path:
        """``sft`` (from the base, or continuing ``init``) or ``grpo`` (from ``init``); the final folder."""
        from robosr.training.grpo import run_grpo
        from robosr.training.sft import run_sft

        final = self.root / "train" / arm / "final"
        if (final / "config.json").is_file() or (final / "adapter_config.json").is_file():
            return final
        self._threads()
        base = self.base(data)
        recipe = self._recipe("grpo" if stage == "grpo" else "sft", arm, data, steps, init, task_types, base)
        report = run_grpo(recipe) if stage == "grpo" else run_sft(recipe)
        curve = report.rewards if stage == "grpo" else report.losses
        self.log(f"train {arm} ({stage}, {report.steps} steps, {report.seconds:.0f} s): "
                 f"{'reward' if stage == 'grpo' else 'loss'} {[round(x, 3) for x in curve[:1] + curve[-1:]]}")
        return Path(report.final_dir)

    def _threads(self) -> None:
        import torch

        torch.set_num_threads(self.opts.threads)

    # -- evaluation ------------------------------------------------------------------------------
    def tasks(self) -> list[Any]:
        from robosr.tasks.generate import generate_tasks

        return list(generate_tasks(self.opts.eval_per_cell or self.opts.spec.eval_per_cell, EVAL_SEED))

    def evaluate(self, arm: str, model: Path, *, corrupted: bool = False, label: str | None = None) -> dict[str, Any]:
        """The bench summary of ``model`` (reference protocol), labelled for the experiment's table."""
        from robosr.bench.corrupt import Corruptor
        from robosr.training.evaluate import run_batched

        name = f"{arm}-corrupted" if corrupted else arm
        out = self.root / "eval" / name
        self._threads()
        summary = run_batched(self.tasks(), {"model_path": str(model), "max_new_tokens": self.opts.spec.max_new_tokens},
                              out_dir=out, batch_size=9,
                              observe=Corruptor(self.opts.noise_rate) if corrupted else None)
        summary = {**summary, "label": label or name}
        self.log(f"eval {name}: TP {summary['overall']['task_progress']:.3f} (n={summary['overall']['n']})")
        return summary

    def baseline(self, agent: str = "interpreter", *, corrupted: bool = False) -> dict[str, Any]:
        """A symbolic agent on the same tasks: the table's reference row (non-privileged interpreter)."""
        from robosr.bench.corrupt import Corruptor
        from robosr.bench.runner import run_benchmark

        name = f"{agent}-corrupted" if corrupted else agent
        summary = run_benchmark(self.tasks(), agent, {}, mode="reference", seed=EVAL_SEED,
                                out_dir=self.root / "eval" / name,
                                observe=Corruptor(self.opts.noise_rate) if corrupted else None)
        return {**summary, "label": f"{agent} (symbolic){' / corrupted' if corrupted else ''}"}

    def write(self, name: str, doc: dict[str, Any]) -> Path:
        path = self.root / name
        atomic_write_json(path, doc)
        return path


def check_scale(scale: str) -> Scale:
    try:
        return Scale(scale)
    except ValueError:
        raise ConfigError(f"unknown scale {scale!r}; expected one of {[s.value for s in Scale]}") from None


def load_json(path: Path) -> Any:
    return json.loads(path.read_text(encoding="utf-8"))
