"""``robosr train``: ``sft``, ``grpo`` (recipes, ``--dry-run``), ``demo`` (the CPU miniature), ``recipes``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

train_app = typer.Typer(help="LoRA SFT and GRPO with world-model rewards (needs the training extra).",
                        no_args_is_help=True)


def register(app: typer.Typer) -> None:
    app.add_typer(train_app, name="train")


def _recipe(config: str, data: Path | None, output_dir: Path | None):  # type: ignore[no-untyped-def]
    import dataclasses

    from robosr.training.config import bundled_recipe, load_recipe

    path = Path(config)
    recipe = load_recipe(path if path.is_file() or path.suffix else bundled_recipe(config))
    if data is not None:
        recipe = dataclasses.replace(recipe, data=dataclasses.replace(recipe.data, train=str(data)))
    if output_dir is not None:
        recipe = dataclasses.replace(recipe, train=dataclasses.replace(recipe.train, output_dir=str(output_dir)))
    return recipe


ConfigOpt = Annotated[str, typer.Option("--config", "-c", help="recipe YAML (or a bundled recipe name)")]
DryOpt = Annotated[bool, typer.Option("--dry-run", help="validate recipe, arguments, batch math, data; no weights")]
WorldOpt = Annotated[Optional[int], typer.Option("--world-size", help="GPU count for the batch math (default: launcher's)")]  # noqa: UP045
DataOpt = Annotated[Optional[Path], typer.Option("--data", help="override data.train (Parquet file/dir/glob)")]  # noqa: UP045
OutOpt = Annotated[Optional[Path], typer.Option("--output-dir", help="override train.output_dir")]  # noqa: UP045


def _print(report) -> None:  # type: ignore[no-untyped-def]
    from robosr.training.run import dumps_report

    typer.echo(dumps_report(report))


@train_app.command("sft")
def sft_cmd(config: ConfigOpt, dry_run: DryOpt = False, world_size: WorldOpt = None, data: DataOpt = None,
            output_dir: OutOpt = None) -> None:
    """Stage 1: LoRA SFT with trl's SFTTrainer (loss on the assistant answer only)."""
    from robosr.extras import require

    require("training", "robosr train sft")
    from robosr.training import sft

    recipe = _recipe(config, data, output_dir)
    _print(sft.dry_run(recipe, world_size=world_size) if dry_run else sft.run_sft(recipe, world_size=world_size))


@train_app.command("grpo")
def grpo_cmd(config: ConfigOpt, dry_run: DryOpt = False, world_size: WorldOpt = None, data: DataOpt = None,
             output_dir: OutOpt = None) -> None:
    """Stage 2: GRPO from the SFT adapter with R = λ1·R_S + λ2·R_G + λ3·R_T."""
    from robosr.extras import require

    require("training", "robosr train grpo")
    from robosr.training import grpo

    recipe = _recipe(config, data, output_dir)
    _print(grpo.dry_run(recipe, world_size=world_size) if dry_run else grpo.run_grpo(recipe, world_size=world_size))


@train_app.command("recipes")
def recipes_cmd() -> None:
    """List the bundled recipes."""
    from robosr.training.config import bundled_recipes_dir

    for p in sorted(bundled_recipes_dir().glob("*.yaml")):
        typer.echo(f"{p.stem}\t{p}")


@train_app.command("curves")
def curves_cmd(output_dir: Annotated[Path, typer.Argument(help="a training output folder (trainer_state.json)")]) -> None:
    """Plot loss/reward curves of a (finished or interrupted) run to OUTPUT_DIR/curves.png."""
    from robosr.training.curves import write_curves

    for note in write_curves(output_dir):
        typer.echo(note)


@train_app.command("demo")
def demo_cmd(
    out: Annotated[Path, typer.Option("--out", "-o", help="run directory")],
    base: Annotated[str, typer.Option(help="tiny (Qwen3-architecture from a config) or smollm2")] = "tiny",
    tokenizer: Annotated[str, typer.Option(help="tiny base: trained (BPE on the data) or qwen3")] = "trained",
    sft_steps: Annotated[Optional[int], typer.Option(help="override the recipe's SFT steps")] = None,  # noqa: UP045
    grpo_steps: Annotated[Optional[int], typer.Option(help="override the recipe's GRPO steps")] = None,  # noqa: UP045
    train_per_cell: Annotated[int, typer.Option(help="procedural training tasks per cell (fallback data)")] = 6,
    eval_per_cell: Annotated[int, typer.Option(help="procedural evaluation tasks per cell")] = 2,
    data: Annotated[Optional[Path], typer.Option(help="train on this data-engine output instead")] = None,  # noqa: UP045
    baselines: Annotated[bool, typer.Option(help="also evaluate planner and interpreter")] = True,
    samples: Annotated[Optional[int], typer.Option(help="data-engine samples (default: smoke preset)")] = None,  # noqa: UP045
) -> None:
    """CPU miniature: data, base, SFT, a few GRPO steps, closed-loop evaluation of the `model` agent."""
    from robosr.errors import ConfigError
    from robosr.extras import require

    require("training", "robosr train demo")
    from robosr.training.demo import Base, DemoOptions, TokenizerKind, run_demo

    try:
        b, t = Base(base), TokenizerKind(tokenizer)
    except ValueError as exc:
        raise ConfigError(f"train demo: {exc}; --base: tiny|smollm2, --tokenizer: trained|qwen3") from None
    run_demo(DemoOptions(out=out, base=b, tokenizer=t, sft_steps=sft_steps, grpo_steps=grpo_steps,
                         train_per_cell=train_per_cell, eval_per_cell=eval_per_cell, data_dir=data, data_samples=samples,
                         baselines=baselines), log=typer.echo)
