"""``robosr bench``: closed-loop GSR-bench evaluation (``gsr``) and run comparison (``compare``)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Optional

import typer

from robosr.cli.runconfig import run_config_option

if TYPE_CHECKING:
    from robosr.tasks.task import Task

bench_app = typer.Typer(help="Closed-loop benchmark of agents on GSR-bench tasks.", no_args_is_help=True)


def register(app: typer.Typer) -> None:
    app.add_typer(bench_app, name="bench")


def coerce_options(agent: str, pairs: list[str]) -> dict[str, Any]:
    """``key=value`` strings -> typed options of the agent's config dataclass."""
    from robosr.agents.base import agent_class

    return coerce_fields(agent_class(agent), pairs, owner=f"agent {agent!r}", what="agent", flag="--agent-option")


def coerce_fields(cls: type, pairs: list[str], *, owner: str, what: str, flag: str) -> dict[str, Any]:
    """``key=value`` strings -> values typed by the fields of the config dataclass ``cls`` (an agent's,
    a goal parser's); errors name the ``owner`` (``agent 'llm'``), the kind of option and the ``flag``."""
    from robosr.errors import ConfigError

    # annotations are strings under 'from __future__ import annotations', types otherwise (plug-ins)
    fields = {f.name: f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
              for f in dataclasses.fields(cls)}
    out: dict[str, Any] = {}
    for pair in pairs:
        key, sep, raw = pair.partition("=")
        key = key.strip().replace("-", "_")
        if not sep or not key:
            raise ConfigError(f"{flag} expects key=value, got {pair!r}")
        if key not in fields:
            raise ConfigError(f"{owner} has no option {key!r}; options: {sorted(fields)}")
        kind = fields[key]
        value = raw.strip()
        try:
            if "None" in kind and value.lower() in ("none", "null", ""):
                out[key] = None
            elif kind.startswith("bool"):
                if value.lower() not in ("true", "false", "1", "0", "yes", "no"):
                    raise ValueError(value)
                out[key] = value.lower() in ("true", "1", "yes")
            elif kind.startswith("int"):
                out[key] = int(value)
            elif kind.startswith("float"):
                out[key] = float(value)
            else:
                out[key] = raw
        except ValueError:
            raise ConfigError(f"{what} option {key}={raw!r}: expected {kind}") from None
    return out


def read_instructions(path: Path) -> dict[int, str]:
    """``{"<config number>": "<instruction>", ...}`` -> ``{number: instruction}``."""
    from robosr.errors import SchemaError
    from robosr.textio import load_json, unsafe_character

    if not path.exists():
        raise SchemaError(f"instructions file not found: {path}")
    doc = load_json(path, SchemaError)
    if not isinstance(doc, dict):
        raise SchemaError(f"{path}: expected an object mapping config numbers to instructions")
    out: dict[int, str] = {}
    for k, v in doc.items():
        if not (isinstance(k, str) and k.strip().isascii() and k.strip().isdigit() and len(k.strip()) <= 9):
            raise SchemaError(f"{path}: key {k[:20]!r} is not a config number (1 to 9 digits 0-9)")
        if not isinstance(v, str) or not v.strip():
            raise SchemaError(f"{path}: instruction for config {k} must be a non-empty string, got {v!r}")
        bad = unsafe_character(v, allow="\n\t")
        if bad is not None:
            raise SchemaError(f"{path}: instruction for config {k} contains {bad} (a control or "
                              "bidirectional-override character)")
        out[int(k)] = v
    return out


def plots_available(plots: bool) -> bool:
    """``plots``, unless matplotlib is missing: then one note on stderr, and the tables are written anyway."""
    if not plots:
        return False
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        typer.echo("note: matplotlib is not installed, so no plots are written (pip install 'robosr[bench]')",
                   err=True)
        return False
    return True


def select_tasks(configs: Path | None, generate: int | None, seed: int,
                 instructions: Path | None) -> tuple[list[Task], dict[int, str] | None]:
    """The run's tasks (``--configs`` or ``--generate``; the bundled sample by default) and shown instructions."""
    from robosr.errors import ConfigError

    if generate is not None and configs is not None:
        raise ConfigError("give either --configs or --generate, not both")
    if generate is not None:
        if generate < 1:
            raise ConfigError(f"--generate needs N >= 1 tasks per cell, got {generate}")
        try:
            from robosr.tasks.generate import generate_tasks
        except ModuleNotFoundError as exc:
            raise ConfigError(f"procedural task generation is not available in this build ({exc})") from None
        tasks = generate_tasks(generate, seed)
    else:
        from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path

        tasks = load_gsr_tasks(configs if configs is not None else sample_configs_path())
    shown = read_instructions(instructions) if instructions is not None else None
    if shown:
        numbers = {t.number for t in tasks}
        unknown = sorted(set(shown) - numbers)
        if unknown:
            typer.echo(f"warning: --instructions names config(s) not in this run: {unknown[:10]}", err=True)
    return list(tasks), shown


@bench_app.command("gsr")
def bench_gsr(
    agent: Annotated[str, typer.Option("--agent", "-a", help="agent: planner, interpreter, llm, random, noop, model, an entry point of 'robosr.agents', or my_pkg.agents:MyAgentConfig")],
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="run folder (episodes.jsonl, summary.json, table.md); default runs/<agent>-<mode>-seed<S>")] = None,  # noqa: UP045
    configs: Annotated[Optional[Path], typer.Option("--configs", help="saved_configs.yaml (default: bundled sample)")] = None,  # noqa: UP045
    generate: Annotated[Optional[int], typer.Option("--generate", help="procedural suites: N tasks per cell")] = None,  # noqa: UP045
    mode: Annotated[str, typer.Option("--mode", help="reference | feedback | perturb")] = "reference",
    profile: Annotated[Optional[str], typer.Option("--profile", help="semantics: gsr (the benchmark's code, bug for bug) | robosr (principled rules); reference mode is always gsr, the other modes default to robosr")] = None,  # noqa: UP045
    seed: Annotated[int, typer.Option("--seed", help="episode seed (perturbations; task generation)")] = 0,
    workers: Annotated[int, typer.Option("--workers", "-j", help="worker processes")] = 1,
    max_steps: Annotated[Optional[int], typer.Option("--max-steps", help="step budget (default per mode: 14/20/28)")] = None,  # noqa: UP045
    instructions: Annotated[Optional[Path], typer.Option("--instructions", help="JSON: config number -> instruction shown")] = None,  # noqa: UP045
    agent_option: Annotated[Optional[list[str]], typer.Option("--agent-option", "-O", help="agent option key=value (repeatable); 'robosr agents' lists every agent's options, e.g. llm: model, base_url, sampling=gsr|local|api|none, prompt, few_shot, timeout, deadline")] = None,  # noqa: UP045
    perturb_p: Annotated[float, typer.Option("--perturb-p", help="perturbation probability per turn")] = 0.3,
    plots: Annotated[bool, typer.Option("--plots/--no-plots", help="write PNG plots (needs matplotlib)")] = True,
    env: Annotated[str, typer.Option("--env", help="symbolic (in-process world model) | ros (simulator node + agent over ROS topics)")] = "symbolic",
    transport: Annotated[str, typer.Option("--transport", help="with --env ros: rosbridge | rclpy")] = "rosbridge",
    observe: Annotated[str, typer.Option("--observe", help="true (= symbolic) | corrupted | perception: the agent sees the true graph, one damaged by the data engine's noise model, or the belief graph perceived from rendered RGB-D frames (the world and scores stay true)")] = "true",
    noise_rate: Annotated[float, typer.Option("--noise-rate", help="with --observe corrupted: share of location edges damaged per observation; objects renamed/missing with probability R/4")] = 0.2,
    noise: Annotated[str, typer.Option("--noise", help="with --observe perception: clean | moderate | heavy (rendered RGB-D noise, documented in robosr.sim.noise)")] = "moderate",
    run_config: Annotated[Optional[Path], run_config_option()] = None,  # noqa: UP045
) -> None:
    """Evaluate an agent closed-loop on GSR-bench configs or procedural suites; resumes from episodes.jsonl.

    Episodes cut short by the infrastructure (endpoint down, timeouts) are not scored: they are reported
    as unfinished, re-run by the same command, and the exit code is 3 while any remain. An endpoint that
    rejects the request (HTTP 400/401/403/404) stops the run with a one-line error (exit 2)."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from robosr.bench.corrupt import observation_model
    from robosr.bench.records import EpisodeRecord
    from robosr.bench.report import incomplete_line, table_document
    from robosr.bench.runner import run_benchmark
    from robosr.errors import ConfigError

    if env not in ("symbolic", "ros"):
        raise ConfigError(f"--env must be symbolic or ros, got {env!r}")
    if env == "ros" and workers != 1:
        raise ConfigError("--env ros drives one simulator node: --workers must be 1")
    if env == "ros" and transport == "rclpy":
        from robosr.ros.rclpy_transport import reexec_in_netns

        reexec_in_netns()  # DDS traffic stays inside a loopback-only network namespace
    tasks, shown = select_tasks(configs, generate, seed, instructions)
    options = coerce_options(agent, agent_option or [])
    corruptor = observation_model(observe, noise_rate, noise)
    if env == "ros" and observe == "corrupted":
        raise ConfigError("--observe corrupted runs on the symbolic environment only (--env symbolic); over ROS "
                          "use --observe perception (the simulator node publishes perceived graphs)")
    if out is None:
        from robosr.agents.base import agent_class

        tag = f"gen{generate}-" if generate is not None else ""
        noisy = "" if corruptor is None else f"noise{noise_rate:g}-" if observe == "corrupted" else f"{noise}-"
        out = Path("runs") / f"{agent_class(agent).name}-{mode}-{tag}{noisy}seed{seed}"
    errors = 0
    with Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  TextColumn("{task.fields[status]}"), transient=False) as progress:
        bar = progress.add_task(f"{agent} ({mode})", total=len(tasks), status="")
        tp_sum = 0.0
        seen = 0

        unfinished = 0

        def on_episode(rec: EpisodeRecord) -> None:
            nonlocal tp_sum, seen, errors, unfinished
            if not rec.finished:
                unfinished += 1
                progress.update(bar, advance=1, status=f"TP {tp_sum / max(seen, 1):.3f}, {unfinished} unfinished")
                return
            if rec.official_progress is not None:
                seen += 1
                tp_sum += rec.official_progress
            errors += rec.error is not None
            tail = f", {unfinished} unfinished" if unfinished else ""
            progress.update(bar, advance=1, status=f"TP {tp_sum / max(1, seen):.3f}{tail}")

        if env == "ros":
            from robosr.ros.harness import run_ros_benchmark

            summary = run_ros_benchmark(tasks, agent, options, mode=mode, seed=seed, out_dir=out, instructions=shown,
                                        max_steps=max_steps, transport=transport, on_episode=on_episode,
                                        plots=plots_available(plots), profile=profile, observe=corruptor)
        else:
            summary = run_benchmark(tasks, agent, options, mode=mode, seed=seed, workers=workers, out_dir=out,
                                    instructions=shown, max_steps=max_steps, perturb_probability=perturb_p,
                                    on_episode=on_episode, plots=plots_available(plots), profile=profile,
                                    observe=corruptor)
    typer.echo(table_document([summary]))
    if errors:
        typer.echo(f"warning: {errors} episode(s) ended with an agent error (see 'error' in episodes.jsonl)", err=True)
    typer.echo(f"wrote {out / 'summary.json'}, {out / 'episodes.jsonl'}, {out / 'table.md'}")
    from robosr.viewer import write_report

    report = write_report(out)
    typer.echo(f"report: {report} (open in a browser: {report.resolve().as_uri()})")
    line = incomplete_line(summary)
    if line:
        stopped = summary["episodes"].get("stopped")
        typer.echo(f"{stopped}\n" if stopped else "", err=True, nl=False)
        typer.echo(line, err=True)
        raise typer.Exit(code=3)


@bench_app.command("compare")
def bench_compare(
    dirs: Annotated[list[Path], typer.Argument(help="run folders (each with summary.json)")],
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="also write the table to this file")] = None,  # noqa: UP045
) -> None:
    """Put several benchmark runs in one table (rows = runs, columns = suite x level)."""
    from robosr.bench.report import compare
    from robosr.fsio import atomic_write_text

    if out is not None:
        from robosr.bench.parallel import EPISODES, RUN_FILE
        from robosr.errors import ConfigError

        inputs = {(Path(d) / name).resolve() for d in dirs for name in ("summary.json", EPISODES, RUN_FILE)}
        if out.resolve() in inputs:
            raise ConfigError(f"--out {out} is a file of a run being compared; write the table elsewhere")
    text = compare(dirs)
    typer.echo(text)
    if out is not None:
        atomic_write_text(out, text)
