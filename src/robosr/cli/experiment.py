"""``robosr experiment NAME``: the paper's experiments at small scale (q1 scale, q2 composition,
q3 augmentation/noise, q4 GRPO); see :mod:`robosr.experiments`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer


def register(app: typer.Typer) -> None:
    app.command("experiment")(experiment)


def experiment(
    name: Annotated[str, typer.Argument(help="q1 (FT scale k=12/24/36) | q2 (data composition) | q3 (augmentation and noise, clean vs corrupted) | q4 (SFT vs SFT+GRPO) | all")],
    scale: Annotated[str, typer.Option("--scale", help="tiny (from-config tiny Qwen3, minutes on a CPU) | smollm2 (SmolLM2-135M + LoRA, hours on a CPU)")] = "tiny",
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="workspace (shared by the experiments; resumed); default runs/experiments/<scale>")] = None,  # noqa: UP045
    seed: Annotated[int, typer.Option("--seed", help="data and training seed")] = 0,
    eval_per_cell: Annotated[Optional[int], typer.Option("--eval-per-cell", help="evaluation tasks per GSR cell (default: the scale's)")] = None,  # noqa: UP045
    noise_rate: Annotated[float, typer.Option("--noise-rate", help="q3: noise rate of the corrupted evaluation")] = 0.2,
    threads: Annotated[int, typer.Option("--threads", help="torch CPU threads")] = 1,
    plots: Annotated[bool, typer.Option("--plots/--no-plots", help="write failures.png (needs matplotlib)")] = True,
) -> None:
    """Run (or resume) one experiment; writes <out>/<name>/table.md (paper-layout TP table and failure
    shares), failures.png and results.json."""
    from robosr.experiments import EXPERIMENTS, Options, run_experiment
    from robosr.experiments.workspace import check_scale

    opts = Options(out=out or Path("runs") / "experiments" / scale, scale=check_scale(scale), seed=seed,
                   eval_per_cell=eval_per_cell, noise_rate=noise_rate, threads=threads)
    names = sorted(EXPERIMENTS) if name == "all" else [name]
    for n in names:
        doc = run_experiment(n, opts, log=typer.echo, plots=plots)
        typer.echo((opts.out / n / "table.md").read_text(encoding="utf-8"))
        typer.echo(f"wrote {', '.join(doc['files'])}")
