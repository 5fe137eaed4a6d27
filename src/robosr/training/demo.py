"""The CPU miniature of the whole loop: data -> base -> SFT -> GRPO -> closed-loop evaluation.

It runs the shipped recipes (``tiny_*`` or ``smollm2_135m_*``) with paths pointed
into ``out`` and step counts scaled down, so the miniature exercises exactly the
code a GPU run uses.  Data comes from the data engine (``robosr data build
--preset smoke``) when it is installed, else from planner trajectories of the
procedural tasks (or, without a task generator, of the bundled GSR sample —
then train and test overlap, which ``demo.json`` says).
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

from robosr.errors import ConfigError, DataError
from robosr.fsio import atomic_write_json, ensure_dir
from robosr.tasks.task import Task
from robosr.training.config import Recipe, bundled_recipe, load_recipe
from robosr.training.run import TrainReport, quiet_libraries

DEMO_FORMAT = "robosr.train_demo"
DEMO_VERSION = 1
TRAIN_SEED = 1
EVAL_SEED = 0


class Base(StrEnum):
    TINY = "tiny"
    SMOLLM2 = "smollm2"


class TokenizerKind(StrEnum):
    TRAINED = "trained"  # BPE trained on the dataset (fast on CPU)
    QWEN3 = "qwen3"  # the real Qwen3 tokenizer (151k vocabulary)


@dataclass(frozen=True, slots=True)
class DemoOptions:
    out: Path
    base: Base = Base.TINY
    tokenizer: TokenizerKind = TokenizerKind.TRAINED
    sft_steps: int | None = None  # None: the recipe's
    grpo_steps: int | None = None
    train_per_cell: int = 6
    eval_per_cell: int = 2
    eval_gsr_sample: bool = True
    baselines: bool = True  # also evaluate planner and interpreter on the same tasks
    tiny_layers: int = 2
    tiny_hidden: int = 64
    vocab_size: int = 1024
    data_dir: Path | None = None  # existing data-engine output to train on
    data_samples: int | None = None  # data-engine samples (None: the smoke preset's)
    max_new_tokens: int = 96
    eval_batch: int = 8  # episodes whose next action is generated together


Log = Callable[[str], None]


def _has(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:
        return False


def procedural_tasks(per_cell: int, seed: int) -> list[Task] | None:
    if not _has("robosr.tasks.generate"):
        return None
    from robosr.tasks.generate import generate_tasks

    return list(generate_tasks(per_cell, seed))


def gsr_sample() -> list[Task]:
    from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path

    return load_gsr_tasks(sample_configs_path())


def build_data(opts: DemoOptions, log: Log) -> tuple[Path, list[str]]:
    """The training Parquet directory and notes on where it came from."""
    from robosr.training.data import trajectory_rows, write_rows

    if opts.data_dir is not None:
        return opts.data_dir, [f"data: given {opts.data_dir}"]
    out = opts.out / "data"
    if _has("robosr.cli.data"):
        from robosr.cli.main import main as cli_main

        argv = ["data", "build", "--preset", "smoke", "--out", str(out)]
        if opts.data_samples is not None:
            argv += ["--samples", str(opts.data_samples)]
        log("data: robosr " + " ".join(argv))
        rc = cli_main(argv)
        if rc != 0:
            raise DataError(f"robosr {' '.join(argv)} failed with exit code {rc}")
        return out, ["data: robosr " + " ".join(argv)]
    tasks = procedural_tasks(opts.train_per_cell, TRAIN_SEED)
    notes = []
    if tasks is None:
        tasks = gsr_sample()
        notes.append("data: planner trajectories of the bundled GSR sample (no data engine, no task generator): "
                     "train and test tasks overlap")
    else:
        notes.append(f"data: planner trajectories of generate_tasks({opts.train_per_cell}, seed={TRAIN_SEED})")
    rows = trajectory_rows(tasks)
    write_rows(rows, out / "train.parquet")
    log(f"data: {len(rows)} next_action rows from {len(tasks)} planner trajectories")
    return out, notes


def _texts(data_dir: Path) -> list[str]:
    import pyarrow.parquet as pq

    from robosr.training.data import resolve_files

    texts: list[str] = []
    for f in resolve_files(str(data_dir)):
        for msgs in pq.read_table(f, columns=["messages"]).column("messages").to_pylist():
            texts.extend(m["content"] for m in msgs)
    return texts


def build_base(opts: DemoOptions, data_dir: Path, log: Log) -> Path:
    from robosr.training import models

    out = opts.out / "base"
    if (out / "config.json").is_file():
        log(f"base: reusing {out}")
        return out
    if opts.base is Base.SMOLLM2:
        recipe = load_recipe(bundled_recipe("smollm2_135m_sft"))
        log("base: de-quantising SmolLM2-135M-Instruct GGUF to safetensors")
        return models.export_base(recipe.model, out)
    tok: Any
    if opts.tokenizer is TokenizerKind.QWEN3:
        from transformers import AutoTokenizer

        tok = AutoTokenizer.from_pretrained(models.qwen3_tokenizer_dir())
        models.ensure_pad(tok)
    else:
        tok = models.train_tiny_tokenizer(_texts(data_dir), opts.out / "tokenizer", vocab_size=opts.vocab_size)
    log(f"base: tiny Qwen3 ({opts.tiny_layers} layers, hidden {opts.tiny_hidden}, vocabulary {len(tok)})")
    return models.build_tiny_qwen3(tok, out, layers=opts.tiny_layers, hidden=opts.tiny_hidden,
                                   intermediate=2 * opts.tiny_hidden)


def _point(recipe: Recipe, *, model_path: str, data: Path, out: Path, steps: int | None,
           adapter: str | None) -> Recipe:
    model = dataclasses.replace(recipe.model, path=model_path, gguf_file=None)
    train = dataclasses.replace(recipe.train, output_dir=str(out),
                                max_steps=recipe.train.max_steps if steps is None else steps)
    return dataclasses.replace(recipe, model=model, data=dataclasses.replace(recipe.data, train=str(data)),
                               train=train, adapter=adapter)


def recipes(opts: DemoOptions, base: Path, data: Path) -> tuple[Recipe, Callable[[TrainReport], Recipe]]:
    prefix = "smollm2_135m" if opts.base is Base.SMOLLM2 else "tiny"
    sft = _point(load_recipe(bundled_recipe(f"{prefix}_sft")), model_path=str(base), data=data,
                 out=opts.out / "sft", steps=opts.sft_steps, adapter=None)
    grpo_template = load_recipe(bundled_recipe(f"{prefix}_grpo"))

    def grpo_for(sft_report: TrainReport) -> Recipe:
        if sft.lora.enabled:  # GRPO continues the SFT adapter on the same base
            return _point(grpo_template, model_path=str(base), data=data, out=opts.out / "grpo",
                          steps=opts.grpo_steps, adapter=sft_report.final_dir)
        return _point(grpo_template, model_path=sft_report.final_dir, data=data, out=opts.out / "grpo",
                      steps=opts.grpo_steps, adapter=None)

    return sft, grpo_for


def evaluate(model_dir: str, out: Path, opts: DemoOptions, log: Log) -> dict[str, Any]:
    """Closed-loop, reference protocol: the model (and baselines) on procedural suites and the GSR sample."""
    suites: dict[str, list[Task]] = {}
    proc = procedural_tasks(opts.eval_per_cell, EVAL_SEED)
    if proc is not None:
        suites["procedural"] = proc
    if opts.eval_gsr_sample or proc is None:
        suites["gsr_sample"] = gsr_sample()
    agents: list[tuple[str, dict[str, Any]]] = [("model", {"model_path": model_dir,
                                                           "max_new_tokens": opts.max_new_tokens})]
    if opts.baselines:
        agents += [("planner", {}), ("interpreter", {})]
    results: dict[str, Any] = {}
    for suite, tasks in suites.items():
        for agent, options in agents:
            log(f"eval: {agent} on {suite} ({len(tasks)} tasks, reference protocol)")
            try:
                if agent == "model":  # batched: one generate for the next action of every running episode
                    from robosr.training.evaluate import run_batched

                    summary = run_batched(tasks, options, out_dir=out / suite / agent, batch_size=opts.eval_batch)
                else:
                    summary = run_suite(tasks, agent, options, out / suite / agent)
            except ConfigError as exc:
                if agent == "model":
                    raise
                log(f"eval: skipped {agent}: {exc}")
                continue
            results.setdefault(suite, {})[agent] = summary
    return results


def run_suite(tasks: Sequence[Task], agent: str, options: dict[str, Any], out: Path) -> dict[str, Any]:
    from robosr.agents.base import AGENTS, _load_builtin_agents
    from robosr.bench.runner import run_benchmark

    _load_builtin_agents()
    if agent not in AGENTS:
        raise ConfigError(f"agent {agent!r} is not available in this build")
    return run_benchmark(tasks, agent, options, mode="reference", seed=0, workers=1, out_dir=out)


def progress_table(results: dict[str, Any]) -> str:
    """Markdown Task Progress table (official judge, %) per suite, cell and agent."""
    lines = []
    for suite, by_agent in results.items():
        cells: list[str] = []
        for s in by_agent.values():
            cells.extend(c for c in s.get("cells", {}) if c not in cells)
        lines.append(f"\n{suite}\n")
        lines.append("| agent | " + " | ".join(cells) + " | overall |")
        lines.append("|---" * (len(cells) + 2) + "|")
        for agent, s in by_agent.items():
            row = [f"{100 * s['cells'][c]['task_progress']:.1f}" if c in s.get("cells", {}) else "-" for c in cells]
            lines.append(f"| {agent} | " + " | ".join(row) + f" | {100 * s['overall']['task_progress']:.1f} |")
    return "\n".join(lines)


def check_options(opts: DemoOptions) -> None:
    """Refuse out-of-range options before minutes of work (and before any folder is made)."""
    flags = {"sft_steps": "--sft-steps", "grpo_steps": "--grpo-steps", "data_samples": "--samples",
             "train_per_cell": "--train-per-cell", "eval_per_cell": "--eval-per-cell", "eval_batch": "eval_batch",
             "max_new_tokens": "max_new_tokens"}
    for name, flag in flags.items():
        value = getattr(opts, name)
        if value is not None and value < 1:
            raise ConfigError(f"train demo: {flag} must be >= 1, got {value}")
    if opts.data_dir is not None and not opts.data_dir.is_dir():
        raise ConfigError(f"train demo: --data {opts.data_dir} is not a folder of data-engine output")
    if opts.out.exists() and not opts.out.is_dir():
        raise ConfigError(f"train demo: --out {opts.out} exists and is not a folder")


def run_demo(opts: DemoOptions, log: Log = print) -> dict[str, Any]:
    """Run the miniature end to end; writes ``demo.json`` (and each stage's files) under ``opts.out``."""
    check_options(opts)
    quiet_libraries()
    from robosr.training.grpo import run_grpo
    from robosr.training.sft import run_sft

    opts = dataclasses.replace(opts, out=ensure_dir(opts.out).resolve())  # adapters record their base by this path
    data, notes = build_data(opts, log)
    base = build_base(opts, data, log)
    sft_recipe, grpo_for = recipes(opts, base, data)
    log(f"sft: {sft_recipe.name} ({sft_recipe.train.max_steps} steps)")
    sft = run_sft(sft_recipe)
    log(f"sft: loss {sft.losses[0]:.3f} -> {sft.losses[-1]:.3f} in {sft.seconds:.0f} s" if sft.losses else "sft: done")
    grpo_recipe = grpo_for(sft)
    log(f"grpo: {grpo_recipe.name} ({grpo_recipe.train.max_steps} steps)")
    grpo = run_grpo(grpo_recipe)
    log(f"grpo: mean reward per step {[round(r, 2) for r in grpo.rewards]} in {grpo.seconds:.0f} s")
    results = evaluate(grpo.final_dir, opts.out / "eval", opts, log)
    doc = {"format": DEMO_FORMAT, "version": DEMO_VERSION, "base": opts.base.value,
           "tokenizer": opts.tokenizer.value, "notes": notes, "sft": sft.to_json(), "grpo": grpo.to_json(),
           "model_dir": grpo.final_dir,
           "task_progress": {suite: {agent: s["overall"]["task_progress"] for agent, s in by.items()}
                             for suite, by in results.items()},
           "summaries": {suite: {agent: str(opts.out / "eval" / suite / agent / "summary.json") for agent in by}
                         for suite, by in results.items()}}
    atomic_write_json(opts.out / "demo.json", doc)
    (opts.out / "task_progress.md").write_text(progress_table(results) + "\n", encoding="utf-8")
    log(progress_table(results))
    return doc


def load_demo(path: str | Path) -> dict[str, Any]:
    doc = json.loads(Path(path).read_text(encoding="utf-8"))
    if doc.get("format") != DEMO_FORMAT or doc.get("version") != DEMO_VERSION:
        raise DataError(f"{path}: not a {DEMO_FORMAT} v{DEMO_VERSION} document")
    return doc
