"""``robosr data build|verify|stats|show|push``: the data engine's command line (heavy imports inside).

Bad input ends in one ``error:`` line naming the option or file (``RobosrError``, turned into exit
code 2 by ``robosr.cli.main``); a dataset that fails verification exits 1.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Any

import typer

from robosr.cli.runconfig import run_config_option


def parse_mix(text: str) -> tuple[tuple[str, float], ...]:
    """``'type=share,...'`` -> pairs; shares must be finite, >= 0 and sum to 1 (no silent renormalising)."""
    from robosr.errors import ConfigError

    pairs = []
    for part in text.split(","):
        name, sep, value = part.partition("=")
        try:
            share = float(value)
        except ValueError:
            share = math.nan if sep else -1.0
        if not sep or not name.strip():
            raise ConfigError(f"--mix {text!r}: {part!r} is not 'type=share' (e.g. 'next_action=0.6,forward=0.4')")
        if not math.isfinite(share) or share < 0:
            raise ConfigError(f"--mix {text!r}: the share of {name.strip()!r} must be a finite number >= 0, "
                              f"got {value!r}")
        pairs.append((name.strip(), share))
    total = sum(s for _, s in pairs)
    if abs(total - 1.0) > 1e-6:
        raise ConfigError(f"--mix {text!r}: the shares sum to {total:g}; they must sum to 1")
    return tuple(pairs)


def parse_sources(texts: list[str], share: float) -> tuple[tuple[Any, float], ...]:
    from robosr.data.sources.base import source_from_json
    from robosr.data.sources.procedural import ProceduralConfig
    from robosr.errors import ConfigError

    if not texts:
        return ()
    if not math.isfinite(share) or not 0 < share * len(texts) < 1:
        raise ConfigError(f"--source-share {share}: each extra source's share must be > 0 and together < 1")
    extra = []
    for s in texts:
        try:
            doc = json.loads(s)
        except (ValueError, RecursionError) as exc:
            raise ConfigError(f"--source {s[:80]!r}: not JSON ({exc}); expected e.g. "
                              "'{\"name\": \"virtualhome\", \"root\": \"...\"}'") from None
        extra.append((source_from_json(doc), share))
    return ((ProceduralConfig(), 1.0 - share * len(extra)), *extra)


def register(app: typer.Typer) -> None:
    data = typer.Typer(help="Build, verify, inspect and publish training datasets.", no_args_is_help=True)
    app.add_typer(data, name="data")

    @data.command("build")
    def build_cmd(
        out: Annotated[Path, typer.Option("--out", help="output directory (resumed if it holds this build)")],
        preset: Annotated[str, typer.Option(
            help="paper (1.6M, the paper's mix), smoke (tiny) or ft (in-domain GSR cells, --per-cell k)")] = "smoke",
        samples: Annotated[int | None, typer.Option(help="total samples (default: the preset's)")] = None,
        workers: Annotated[int, typer.Option(help="worker processes (each writes its own shards) / ray CPUs")] = 1,
        seed: Annotated[int, typer.Option(help="seed; same seed -> same dataset for any worker count")] = 0,
        engine: Annotated[str, typer.Option(help="local or ray")] = "local",
        jsonl: Annotated[bool, typer.Option("--jsonl", help="also write JSONL shards")] = False,
        source: Annotated[list[str] | None, typer.Option(
            help="extra source as JSON, e.g. '{\"name\": \"virtualhome\", \"root\": \"...\"}' (repeatable)")] = None,
        source_share: Annotated[float, typer.Option(help="share of units given to each extra source")] = 0.1,
        mix: Annotated[str | None, typer.Option(
            help="task-type shares summing to 1, e.g. 'next_action=0.5,forward=0.2,inverse=0.1,goal_interp=0.2'")
        ] = None,
        domain: Annotated[str | None, typer.Option(
            "--domain", help="a declarative domain file or shipped name: build next_action/forward/inverse/goal_interp "
                             "samples from its --tasks instead (the domain's own source and mix)")] = None,
        tasks: Annotated[Path | None, typer.Option("--tasks", help="with --domain: task file or folder")] = None,
        per_cell: Annotated[int, typer.Option(min=1, help="ft preset: trajectories per GSR cell (k = 12, 24, 36)")] = 12,
        run_config: Annotated[Path | None, run_config_option()] = None,
    ) -> None:
        """Build a dataset (streaming, resumable, deterministic; damaged shards are rebuilt on rerun);
        with --domain, from a domain's tasks."""
        from dataclasses import replace

        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

        from robosr.data.config import preset as make_preset
        from robosr.data.engine import Engine, build, check_sources
        from robosr.errors import ConfigError

        if samples is not None and samples <= 0:
            raise ConfigError(f"--samples must be a positive number of samples, got {samples}")
        if workers < 1:
            raise ConfigError(f"--workers must be >= 1, got {workers}")
        if engine not in {e.value for e in Engine}:
            raise ConfigError(f"--engine {engine!r}: expected one of {[e.value for e in Engine]}")
        if per_cell < 1:
            raise ConfigError(f"--per-cell must be >= 1, got {per_cell}")
        if domain is not None:
            from robosr.data.sources.domain import domain_build_config

            if source:
                raise ConfigError("--domain builds from the domain's tasks alone; --source is not mixed in")
            cfg = domain_build_config(domain, str(tasks) if tasks is not None else "", samples=samples, seed=seed)
        else:
            cfg = make_preset(preset, samples=samples, seed=seed, sources=parse_sources(source or [], source_share),
                              per_cell=per_cell)
        if mix:
            cfg = replace(cfg, mix=parse_mix(mix))
        cfg.validate()
        check_sources(cfg)
        with Progress("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
                      TimeRemainingColumn()) as bar:
            task = bar.add_task("samples", total=cfg.samples)
            s = build(cfg, out, workers=workers, engine=engine, jsonl=jsonl,
                      progress=lambda done, total: bar.update(task, completed=done))
        rate = s.rows_built / s.seconds if s.seconds else 0.0
        typer.echo(f"{s.rows} samples in {s.shards} shards ({s.units} units; {s.resumed_chunks} chunks resumed, "
                   f"{s.repaired_chunks} rebuilt) -> {out}")
        typer.echo(f"this run: {s.rows_built} samples in {s.seconds:.1f}s wall, {s.cpu_seconds:.1f}s CPU "
                   f"({workers} workers) = {rate:.0f} samples/s")
        typer.echo("counts: " + json.dumps(s.counts) + "  dropped: " + json.dumps(s.dropped))

    @data.command("verify")
    def verify_cmd(
        directory: Annotated[Path, typer.Argument(help="a dataset built by 'robosr data build'")],
        sample_rate: Annotated[float, typer.Option(help="share of samples to re-check (0..1]")] = 1.0,
        workers: Annotated[int, typer.Option(help="processes (one shard each at a time)")] = 1,
        show: Annotated[int, typer.Option(help="bad samples to print")] = 20,
    ) -> None:
        """Re-check every label with the world model and every shard's checksum; exit 1 if anything is bad."""
        import time

        from robosr.data.verify import verify_dataset
        from robosr.errors import ConfigError

        if not (math.isfinite(sample_rate) and 0 < sample_rate <= 1):
            raise ConfigError(f"--sample-rate must be in (0, 1], got {sample_rate}")
        if workers < 1:
            raise ConfigError(f"--workers must be >= 1, got {workers}")
        t0 = time.perf_counter()
        rep = verify_dataset(directory, sample_rate=sample_rate, workers=workers)
        secs = time.perf_counter() - t0
        typer.echo(f"checked {rep.checked} samples ({rep.skipped} skipped) in {secs:.1f}s = "
                   f"{rep.checked / max(secs, 1e-9):.0f} samples/s: " + json.dumps(rep.by_type))
        for b in rep.bad[:show]:
            typer.echo(f"BAD {b.sample_id} [{b.task_type}] {b.problem.value}: {b.detail}")
        if rep.bad:
            typer.echo(f"{len(rep.bad)} bad samples or shards")
            raise typer.Exit(1)
        typer.echo("all samples verified")

    @data.command("stats")
    def stats_cmd(
        directory: Annotated[Path, typer.Argument()],
        tokenizer: Annotated[Path | None, typer.Option(help="local tokenizer folder: token-length histograms")] = None,
        limit: Annotated[int | None, typer.Option(help="tokenise at most this many samples")] = None,
        plot: Annotated[Path | None, typer.Option(help="also write the length histograms as a PNG")] = None,
    ) -> None:
        """Counts per split, held-out reason, task type, source and family (from the manifest), then lengths."""
        from robosr.data.engine import load_manifest, manifest_files
        from robosr.data.lengths import show_lengths
        from robosr.data.shards import merge_stats
        from robosr.errors import DataError

        if not directory.is_dir():
            raise DataError(f"{directory} is not a directory; expected a dataset built by 'robosr data build'")
        man = load_manifest(directory)
        if man is None:
            raise DataError(f"{directory} has no .robosr/manifest.json; build it with 'robosr data build'")
        files = manifest_files(man)
        st = merge_stats(files)
        typer.echo(json.dumps({"complete": man["complete"], "shards": len(files),
                               "rows": sum(f["rows"] for f in files), **st["counts"], "dropped": man["dropped"]},
                              indent=2))
        typer.echo(show_lengths(directory, st["lengths"], tokenizer=tokenizer, limit=limit, plot=plot), nl=False)

    @data.command("show")
    def show_cmd(
        directory: Annotated[Path, typer.Argument()],
        type_: Annotated[str | None, typer.Option("--type", help="task type, e.g. forward")] = None,
        split: Annotated[str | None, typer.Option(help="train, validation or test")] = None,
        n: Annotated[int, typer.Option("--n")] = 3,
    ) -> None:
        """Print a few samples (prompt and answer)."""
        from robosr.data.records import SPLITS, TaskType
        from robosr.data.shards import iter_rows
        from robosr.errors import ConfigError, DataError

        types = [t.value for t in TaskType]
        if type_ is not None and type_ not in types:
            raise ConfigError(f"--type {type_!r}: unknown task type; expected one of {types}")
        if split is not None and split not in SPLITS:
            raise ConfigError(f"--split {split!r}: expected one of {list(SPLITS)}")
        if n < 1:
            raise ConfigError(f"--n must be >= 1, got {n}")
        shown = 0
        for row in iter_rows(directory, split=split):
            if type_ and row.get("task_type") != type_:
                continue
            msgs = row.get("messages")
            if not isinstance(msgs, list):
                raise DataError(f"{directory}: sample {row.get('sample_id')!r} has no messages list")
            g = row.get
            typer.echo(f"=== {g('sample_id')} [{g('task_type')} | {g('source')}/{g('family')} | {g('split')} | "
                       f"heldout {g('heldout')}]")
            for m in msgs:
                m = m if isinstance(m, dict) else {}
                typer.echo(f"--- {m.get('role')}\n{m.get('content')}")
            shown += 1
            if shown >= n:
                break
        if not shown:
            raise DataError(f"{directory} has no {type_ or ''} samples{f' in {split}' if split else ''}".replace("  ", " "))

    @data.command("push")
    def push_cmd(
        directory: Annotated[Path, typer.Argument(help="a finished build")],
        repo: Annotated[str, typer.Option("--repo", help="Hub dataset repo, e.g. my-org/robosr-paper")],
        private: Annotated[bool, typer.Option("--private", help="create the repo private")] = False,
        revision: Annotated[str | None, typer.Option(help="branch to push to (default: main)")] = None,
    ) -> None:
        """Upload the card, the Parquet file sets and the manifest to the Hugging Face Hub.

        Needs network and a token (``huggingface-cli login`` or ``HF_TOKEN``); checks every checksum first."""
        from robosr.data.hub import push

        typer.echo(f"pushed {directory} -> {push(directory, repo, private=private, revision=revision)}")
