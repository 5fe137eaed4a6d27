"""``robosr data build|verify|stats|show``: the data engine's command line (heavy imports inside)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from robosr.cli.runconfig import run_config_option


def register(app: typer.Typer) -> None:
    data = typer.Typer(help="Build, verify and inspect training datasets.", no_args_is_help=True)
    app.add_typer(data, name="data")

    @data.command("build")
    def build_cmd(
        out: Annotated[Path, typer.Option("--out", help="output directory (resumed if it holds this build)")],
        preset: Annotated[str, typer.Option(help="paper (1.6M, the paper's mix), smoke (tiny) or ft (in-domain GSR cells, --per-cell k)")] = "smoke",
        samples: Annotated[int | None, typer.Option(help="total samples (default: the preset's)")] = None,
        workers: Annotated[int, typer.Option(min=1, help="worker processes / ray CPUs")] = 1,
        seed: Annotated[int, typer.Option(help="seed; same seed -> same dataset for any worker count")] = 0,
        engine: Annotated[str, typer.Option(help="local or ray")] = "local",
        jsonl: Annotated[bool, typer.Option("--jsonl", help="also write JSONL shards")] = False,
        source: Annotated[list[str] | None, typer.Option(
            help="extra source as JSON, e.g. '{\"name\": \"virtualhome\", \"root\": \"...\"}' (repeatable)")] = None,
        source_share: Annotated[float, typer.Option(help="share of units given to each extra source")] = 0.1,
        mix: Annotated[str | None, typer.Option(
            help="task-type shares, e.g. 'next_action=0.5,forward=0.2,inverse=0.1,goal_interp=0.2'")] = None,
        domain: Annotated[str | None, typer.Option(
            "--domain", help="a declarative domain file or shipped name: build next_action/forward/inverse/goal_interp "
                             "samples from its --tasks instead")] = None,
        tasks: Annotated[Path | None, typer.Option("--tasks", help="with --domain: task file or folder")] = None,
        fmt: Annotated[str, typer.Option("--format", help="with --domain: jsonl or parquet")] = "jsonl",
        per_cell: Annotated[int, typer.Option(min=1, help="ft preset: trajectories per GSR cell (k = 12, 24, 36)")] = 12,
        run_config: Annotated[Path | None, run_config_option()] = None,
    ) -> None:
        """Build a dataset (streaming, resumable, deterministic); with --domain, from a domain's tasks."""
        if domain is not None:
            from robosr.cli.domains import data_domain

            return data_domain(domain, tasks, out, seed=seed, fmt=fmt)
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

        from robosr.data.config import preset as make_preset
        from robosr.data.engine import build
        from robosr.data.sources.base import source_from_json
        from robosr.data.sources.procedural import ProceduralConfig

        extra = tuple((source_from_json(json.loads(s)), source_share) for s in (source or []))
        base = 1.0 - source_share * len(extra)
        srcs = ((ProceduralConfig(), max(base, 0.0)),) + extra if extra else ()
        cfg = make_preset(preset, samples=samples, seed=seed, sources=srcs, per_cell=per_cell)
        if mix:
            from dataclasses import replace

            from robosr.errors import ConfigError

            try:
                pairs = tuple((k.strip(), float(v)) for k, v in (p.split("=") for p in mix.split(",")))
            except ValueError:
                raise ConfigError(f"--mix {mix!r}: expected 'type=share,type=share,...'") from None
            cfg = replace(cfg, mix=pairs)
            cfg.validate()
        with Progress("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
                      TimeRemainingColumn()) as bar:
            task = bar.add_task("samples", total=cfg.samples)
            summary = build(cfg, out, workers=workers, engine=engine, jsonl=jsonl,
                            progress=lambda done, total: bar.update(task, completed=done))
        rate = summary.rows / summary.seconds if summary.seconds else 0.0
        typer.echo(f"{summary.rows} samples in {summary.shards} shards ({summary.units} units, "
                   f"{summary.resumed_shards} shards resumed) in {summary.seconds:.1f}s = {rate:.0f} samples/s -> {out}")
        typer.echo("counts: " + json.dumps(summary.counts) + "  dropped: " + json.dumps(summary.dropped))

    @data.command("verify")
    def verify_cmd(
        directory: Annotated[Path, typer.Argument(help="a dataset built by 'robosr data build'")],
        sample_rate: Annotated[float, typer.Option(min=0.0, max=1.0, help="share of samples to re-check")] = 1.0,
        workers: Annotated[int, typer.Option(min=1)] = 1,
        show: Annotated[int, typer.Option(help="bad samples to print")] = 20,
    ) -> None:
        """Re-check every label with the world model; exit 1 if any sample is bad."""
        from robosr.data.verify import verify_dataset

        rep = verify_dataset(directory, sample_rate=sample_rate, workers=workers)
        typer.echo(f"checked {rep.checked} samples ({rep.skipped} skipped): " + json.dumps(rep.by_type))
        for b in rep.bad[:show]:
            typer.echo(f"BAD {b.sample_id} [{b.task_type}] {b.problem.value}: {b.detail}")
        if rep.bad:
            typer.echo(f"{len(rep.bad)} bad samples")
            raise typer.Exit(1)
        typer.echo("all samples verified")

    @data.command("stats")
    def stats_cmd(
        directory: Annotated[Path, typer.Argument()],
        tokenizer: Annotated[Path | None, typer.Option(help="local tokenizer folder: token-length histograms")] = None,
        limit: Annotated[int | None, typer.Option(help="tokenise at most this many samples")] = None,
        plot: Annotated[Path | None, typer.Option(help="also write the length histograms as a PNG")] = None,
    ) -> None:
        """Counts per task type, source, split and family (from the manifest), then length histograms."""
        from robosr.data.engine import load_manifest
        from robosr.data.shards import merge_stats

        man = load_manifest(directory)
        if man is None:
            from robosr.errors import DataError

            raise DataError(f"{directory} has no manifest.json; build it with 'robosr data build'")
        st = merge_stats(man["shards"])
        typer.echo(json.dumps({"complete": man["complete"], "shards": len(man["shards"]), **st["counts"],
                               "dropped": man["dropped"]}, indent=2))
        from robosr.data.lengths import show_lengths

        typer.echo(show_lengths(directory, st["lengths"], tokenizer=tokenizer, limit=limit, plot=plot), nl=False)

    @data.command("show")
    def show_cmd(
        directory: Annotated[Path, typer.Argument()],
        type_: Annotated[str | None, typer.Option("--type", help="task type, e.g. forward")] = None,
        n: Annotated[int, typer.Option("--n")] = 3,
    ) -> None:
        """Print a few samples (prompt and answer)."""
        from robosr.data.shards import iter_rows

        shown = 0
        for row in iter_rows(directory):
            if type_ and row["task_type"] != type_:
                continue
            typer.echo(f"=== {row['sample_id']} [{row['task_type']} | {row['source']}/{row['family']} | {row['split']}]")
            for m in row["messages"]:
                typer.echo(f"--- {m['role']}\n{m['content']}")
            shown += 1
            if shown >= n:
                break
