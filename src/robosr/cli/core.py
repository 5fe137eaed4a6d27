"""Core commands: ``gsr import|scene|generate``, ``plan``, ``validate``, ``schema``."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Optional

import typer

if TYPE_CHECKING:
    from robosr.tasks.task import Task

gsr_app = typer.Typer(help="GSR-bench configs: import (and generate, with the bench extra).", no_args_is_help=True)


def register(app: typer.Typer) -> None:
    app.add_typer(gsr_app, name="gsr")
    app.command("plan")(plan_cmd)
    app.command("validate")(validate_cmd)
    app.command("pddl")(pddl_cmd)
    app.command("schema")(schema_cmd)


@gsr_app.command("import")
def gsr_import(
    configs: Annotated[Path, typer.Argument(help="GSR-bench saved_configs.yaml")],
    out: Annotated[Path, typer.Option("--out", "-o", help="tasks JSONL to write")],
) -> None:
    """Read a whole saved_configs.yaml into robosr tasks (graph, instruction, cell, evaluator goal)."""
    from robosr.errors import ConfigError
    from robosr.tasks.gsr.configs import load_gsr_tasks
    from robosr.tasks.task import save_tasks

    if out.resolve() == configs.resolve():
        raise ConfigError(f"--out {out} is the configs file being read; write the tasks elsewhere")
    tasks = load_gsr_tasks(configs)
    n = save_tasks(tasks, out)
    typer.echo(f"wrote {n} tasks to {out}")


@gsr_app.command("scene")
def gsr_scene(
    configs: Annotated[Optional[Path], typer.Argument(help="saved_configs.yaml (default: the bundled sample)")] = None,  # noqa: UP045
    number: Annotated[int, typer.Option("--number", "-n", help="config number")] = 1,
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="file to write (default: print)")] = None,  # noqa: UP045
    wire: Annotated[bool, typer.Option("--wire", help="GSR wire JSON {nodes, edges} instead of robosr JSON")] = False,
) -> None:
    """Write the initial scene graph of one config (robosr JSON, or GSR wire JSON) — e.g. for 'robosr validate'."""
    from robosr.errors import ConfigError
    from robosr.fsio import atomic_write_text
    from robosr.schema.jsonio import dumps
    from robosr.schema.wire import to_wire
    from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path

    path = configs if configs is not None else sample_configs_path()
    tasks = load_gsr_tasks(path)
    chosen = [t for t in tasks if t.number == number]
    if not chosen:
        known = ", ".join(str(t.number) for t in tasks[:20]) + (" ..." if len(tasks) > 20 else "")
        raise ConfigError(f"--number {number}: no config with that number in {path} (it has {known})")
    graph = chosen[0].graph
    if wire:
        nodes, edges = to_wire(graph)
        text = json.dumps({"nodes": nodes, "edges": edges}, indent=2, ensure_ascii=False)
    else:
        text = dumps(graph, indent=2)
    if out is None:
        typer.echo(text)
        return
    atomic_write_text(out, text + "\n")
    typer.echo(f"wrote config {number}'s scene ({len(graph.nodes)} nodes, {len(graph.edges)} edges) to {out}")


@gsr_app.command("generate")
def gsr_generate(
    out: Annotated[Path, typer.Option("--out", "-o", help="saved_configs.yaml to write")],
    per_cell: Annotated[int, typer.Option("--per-cell", "-n", help="tasks per suite x level cell")] = 15,
    seed: Annotated[int, typer.Option("--seed", "-s", help="generator seed")] = 0,
) -> None:
    """Generate procedural GSR-bench tasks (valid, planner-solvable) in the saved_configs.yaml schema."""
    from robosr.errors import ConfigError
    from robosr.tasks.generate import generate_tasks
    from robosr.tasks.gsr.writer import write_gsr_yaml

    if per_cell < 1:
        raise ConfigError(f"--per-cell needs N >= 1 tasks per cell, got {per_cell}")
    tasks = generate_tasks(per_cell, seed)
    n = write_gsr_yaml(tasks, out)
    typer.echo(f"wrote {n} configs ({per_cell} per cell, seed {seed}) to {out}")
    beyond = [t.number for t in tasks if t.number is not None and t.number > 180]
    if beyond:
        typer.echo(f"note: {len(beyond)} configs are numbered {min(beyond)}..{max(beyond)}, beyond GSR-bench's 1..180 "
                   "(a cell's range holds 15 or 30); they carry 'suite'/'level' keys", err=True)


def plan_cmd(
    configs: Annotated[Optional[Path], typer.Argument(help="saved_configs.yaml (default: the bundled sample)")] = None,  # noqa: UP045
    number: Annotated[Optional[int], typer.Option("--number", "-n", help="only this config number")] = None,  # noqa: UP045
    as_json: Annotated[bool, typer.Option("--json", help="one JSON line per config")] = False,
    max_expansions: Annotated[int, typer.Option(help="A* expansion budget per task")] = 200_000,
    engine: Annotated[str, typer.Option(help="astar (robosr) or fd (unified-planning + Fast Downward)")] = "astar",
    profile: Annotated[str, typer.Option("--profile", help="semantics the plan must hold under: robosr | gsr (the benchmark's code; A* only)")] = "robosr",
    domain_file: Annotated[Optional[str], typer.Option("--domain", help="a declarative domain file or shipped name: plan its --task files instead")] = None,  # noqa: UP045
    task_file: Annotated[Optional[Path], typer.Option("--task", help="with --domain: a task file or folder (default: the domain's examples)")] = None,  # noqa: UP045
) -> None:
    """Plan GSR-bench configs optimally and score the reached state (official and strict); with --domain,
    plan a declarative domain's tasks."""
    if domain_file is not None:
        from robosr.cli.domains import plan_domain

        return plan_domain(domain_file, task_file, as_json=as_json, max_expansions=max_expansions, engine=engine)
    from robosr.errors import ConfigError, PlanningError
    from robosr.world.profiles import Profile, profile_of

    prof = profile_of(profile)
    if engine == "fd" and prof is not Profile.ROBOSR:
        raise ConfigError("the PDDL export (--engine fd) encodes the robosr profile only; use --engine astar "
                          "for --profile gsr")
    if engine not in ("astar", "fd"):
        raise ConfigError(f"--engine must be 'astar' or 'fd', got {engine!r}")
    if max_expansions < 1:
        raise ConfigError(f"--max-expansions must be >= 1, got {max_expansions}")
    from robosr.planning.search import plan
    from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
    from robosr.tasks.scoring import score_final
    from robosr.world.goals import ground
    from robosr.world.model import Action, World

    path = configs if configs is not None else sample_configs_path()
    tasks = select_number(load_gsr_tasks(path), number, path)
    failed = 0
    for task in tasks:
        t0 = time.perf_counter()
        world = World(task.graph, prof)
        state = world.initial
        if engine == "fd":
            from robosr.planning.classical import solve_classical

            fd = solve_classical(world, ground(task.goal, world))
            seconds = time.perf_counter() - t0
            texts, solved, status = tuple(str(c) for c in fd.commands), fd.solved, fd.status.value
            for c in fd.commands:
                act = world.resolve(c)
                if not isinstance(act, Action):
                    raise PlanningError(f"Fast Downward plan names unknown objects: {c}")
                out = world.apply(state, act)
                if not out.ok:
                    raise PlanningError(f"Fast Downward plan step {c} is invalid in robosr: {out.message}")
                state = out.state
        else:
            result = plan(world, ground(task.goal, world), max_expansions=max_expansions)
            seconds = time.perf_counter() - t0
            texts, solved, status = result.texts, result.solved, result.status.value
            for a in result.actions:
                state = world.apply(state, a).state
        scores = score_final(task, world.to_graph(state))
        failed += not solved
        row = {
            "number": task.number, "suite": task.suite, "level": task.level, "plan": list(texts),
            "length": len(texts), "official_progress": None if scores.official.progress is None else round(scores.official.progress, 6),
            "strict_progress": round(scores.strict.progress or 0.0, 6), "seconds": round(seconds, 6),
        }
        if not solved:
            row["status"] = status
        if as_json:
            typer.echo(json.dumps(row))
        else:
            typer.echo(f"#{task.number} {task.cell} {task.instruction!r}: {status}, {len(texts)} "
                       f"commands, official {_pct(scores.official.progress)}, strict {_pct(scores.strict.progress)}, "
                       f"{seconds * 1000:.1f} ms")
            for i, text in enumerate(texts, 1):
                typer.echo(f"   {i:2d}. {text}")
    if failed:
        raise typer.Exit(1)


def select_number(tasks: list[Task], number: int | None, path: Path) -> list[Task]:
    """All tasks, or the one numbered ``number`` (a number the file lacks is an error, not an empty run)."""
    if number is None:
        return tasks
    chosen = [t for t in tasks if t.number == number]
    if not chosen:
        from robosr.errors import ConfigError

        known = ", ".join(str(t.number) for t in tasks[:20]) + (" ..." if len(tasks) > 20 else "")
        raise ConfigError(f"--number {number}: no config with that number in {path} (it has {known})")
    return chosen


def pddl_cmd(
    configs: Annotated[Optional[Path], typer.Argument(help="saved_configs.yaml (default: the bundled sample)")] = None,  # noqa: UP045
    out: Annotated[Path, typer.Option("--out", "-o", help="folder for domain.pddl and one <task>.pddl per task")] = Path("pddl"),
    number: Annotated[Optional[int], typer.Option("--number", "-n", help="only this config number")] = None,  # noqa: UP045
    domain_file: Annotated[Optional[str], typer.Option("--domain", help="a declarative domain file or shipped name: export its --task files instead")] = None,  # noqa: UP045
    task_file: Annotated[Optional[Path], typer.Option("--task", help="with --domain: a task file or folder (default: the domain's examples)")] = None,  # noqa: UP045
) -> None:
    """Export GSR-bench tasks (or, with --domain, a declarative domain's tasks) as PDDL domain + problem files."""
    if domain_file is not None:
        from robosr.cli.domains import pddl_domain

        return pddl_domain(domain_file, task_file, out)
    from robosr.planning.pddl import export_pddl
    from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
    from robosr.world.goals import ground
    from robosr.world.model import World

    path = configs if configs is not None else sample_configs_path()
    tasks = select_number(load_gsr_tasks(path), number, path)
    for task in tasks:
        world = World(task.graph)
        domain, problem = export_pddl(world, ground(task.goal, world), name=task.id).write(out, task.id)
        typer.echo(f"{task.id}: {domain} {problem}")


def validate_cmd(
    graph: Annotated[Path, typer.Argument(help="scene graph: robosr JSON or GSR wire JSON")],
) -> None:
    """Validate a scene graph; print every problem and exit non-zero on any."""
    from robosr.schema.jsonio import load_any
    from robosr.schema.validate import validate

    report = validate(load_any(graph))
    if report.ok:
        typer.echo(f"{graph}: valid")
        return
    for p in report.problems:
        typer.echo(str(p))
    typer.echo(f"{graph}: {len(report.problems)} problem(s)", err=True)
    raise typer.Exit(1)


def schema_cmd() -> None:
    """Print the JSON Schema of robosr scene-graph documents."""
    from robosr.schema.jsonio import json_schema

    typer.echo(json.dumps(json_schema(), indent=2))


def _pct(p: float | None) -> str:
    return "undefined (0 of 0)" if p is None else f"{p:.2f}"
