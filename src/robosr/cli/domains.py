"""Declarative domains on the command line: ``robosr domain check|list|schema``, ``robosr bench domain``,
and the ``--domain`` forms of ``robosr plan`` and ``robosr pddl`` (which call here); ``robosr data build
--domain`` is the data engine's own build with the ``domain`` source."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Optional

import typer

domain_app = typer.Typer(help="Declarative domains: check a domain file (and tasks), list shipped ones, print the schema.",
                         no_args_is_help=True)


def register(app: typer.Typer) -> None:
    app.add_typer(domain_app, name="domain")
    try:
        from robosr.cli.bench import bench_app
    except ModuleNotFoundError:  # pragma: no cover - a build without the bench commands
        return
    bench_app.command("domain")(bench_domain)


def _tasks(domain_spec: str, tasks: Path | None):  # type: ignore[no-untyped-def]
    from robosr.domains import load_domain, load_tasks, shipped_tasks

    domain = load_domain(domain_spec)
    if tasks is None:
        folder = shipped_tasks(domain.name)
        if not folder.is_dir():
            from robosr.errors import ConfigError

            raise ConfigError(f"--task/--tasks is required: domain {domain.name!r} ships no example tasks")
        tasks = folder
    return domain, load_tasks(tasks, domain)


def plan_domain(domain_spec: str, task: Path | None, *, as_json: bool = False, max_expansions: int = 200_000,
                engine: str = "astar") -> None:
    """``robosr plan --domain FILE --task TASK``: optimal plans of domain tasks (A* or Fast Downward)."""
    from robosr.domains.search import plan

    domain, tasks = _tasks(domain_spec, task)
    failed = 0
    for t in tasks:
        world = t.world(domain)
        goal = t.goal(world)
        if engine == "fd":
            from robosr.domains.pddl import solve_fd

            fd = solve_fd(world, goal)
            texts, solved, status, seconds = tuple(world.text(a) for a in fd.actions), fd.solved, fd.status, fd.seconds
        elif engine == "astar":
            r = plan(world, goal, max_expansions=max_expansions)
            texts, solved, status, seconds = r.texts, r.solved, r.status.value, r.seconds
        else:
            from robosr.errors import ConfigError

            raise ConfigError(f"--engine must be 'astar' or 'fd', got {engine!r}")
        failed += not solved
        if as_json:
            typer.echo(json.dumps({"task": t.id, "profile": domain.profile, "status": status, "plan": list(texts),
                                   "length": len(texts), "optimal": t.optimal, "seconds": round(seconds, 6)}))
        else:
            typer.echo(f"{t.id} {t.instruction!r}: {status}, {len(texts)} commands ({domain.profile}, "
                       f"{seconds * 1000:.1f} ms)")
            for i, text in enumerate(texts, 1):
                typer.echo(f"   {i:2d}. {text}")
    if failed:
        raise typer.Exit(1)


def pddl_domain(domain_spec: str, task: Path | None, out: Path) -> None:
    """``robosr pddl --domain FILE --task TASK --out DIR``: domain.pddl plus one problem per task."""
    from robosr.domains.pddl import export_domain_pddl

    domain, tasks = _tasks(domain_spec, task)
    for t in tasks:
        world = t.world(domain)
        dp, pp = export_domain_pddl(world, t.goal(world), name=t.id).write(out, t.id)
        typer.echo(f"{t.id}: {dp} {pp}")


def bench_domain(
    domain: Annotated[str, typer.Option("--domain", help="domain file, or a shipped name (gsr, household, robosr)")],
    tasks: Annotated[Optional[Path], typer.Option("--tasks", help="task file or folder (default: the domain's examples)")] = None,  # noqa: UP045
    agent: Annotated[str, typer.Option(help="planner (A* to the evaluator goal), goal-planner (goal read from the "
                                            "instruction), random, or any registered agent (llm, model, ...)")] = "planner",
    agent_option: Annotated[Optional[list[str]], typer.Option("--agent-option", "-O", help="agent option key=value (repeatable), as in 'robosr bench gsr'")] = None,  # noqa: UP045
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="run folder (episodes.jsonl, summary.json, table.md); resumable")] = None,  # noqa: UP045
    seed: Annotated[int, typer.Option(help="agent seed")] = 0,
    max_steps: Annotated[int, typer.Option(help="turn budget per episode")] = 30,
) -> None:
    """Run an agent closed-loop on a domain's task suite through the standard runner (feedback mode, the
    domain's rules and command language): the records, summary and tables of ``robosr bench gsr``."""
    import tempfile

    from robosr.agents.domain import SHORT_NAMES
    from robosr.bench.records import StepStatus
    from robosr.bench.runner import run_benchmark
    from robosr.cli.bench import coerce_options
    from robosr.domains.env import DomainEnvironment

    dom, loaded = _tasks(domain, tasks)
    name = SHORT_NAMES.get(agent, agent)
    options = coerce_options(name, agent_option or [])
    if name == "domain-random" and "seed" not in options:
        options["seed"] = seed
    optimal = {t.id: t.optimal for t in loaded}
    lines: list[str] = []

    def show(r):  # type: ignore[no-untyped-def]
        executed = sum(s.status is StepStatus.EXECUTED for s in r.steps)
        best = optimal.get(r.task_id)
        lines.append(f"{r.task_id}: {'success' if r.strict_success else 'failure'}, {executed} executed / "
                     f"{len(r.steps)} steps" + (f" (optimal {best})" if best is not None else "")
                     + ("" if r.strict_success else f", progress {r.strict_progress:.2f}, ended {r.end_reason.value}")
                     + (f" (parsed goal: {r.parsed_goal})" if r.parsed_goal and not r.strict_success else ""))

    with tempfile.TemporaryDirectory() as tmp:
        summary = run_benchmark(loaded, name, options, mode="feedback", seed=seed, out_dir=out or Path(tmp),
                                max_steps=max_steps, on_episode=show, env=lambda: DomainEnvironment(dom))
    for line in lines:
        typer.echo(line)
    o = summary["overall"]
    typer.echo(json.dumps({"domain": dom.name, "profile": dom.profile, "agent": name, "episodes": o["n"],
                           "success_rate": o["success_rate"], "task_progress": o["strict_task_progress"],
                           "refused": sum(o["refusals"].values()), "mean_executed": o["mean_executed"]}))
    if out is not None:
        typer.echo(f"wrote {out / 'episodes.jsonl'}, {out / 'summary.json'} and {out / 'table.md'}")


@domain_app.command("check")
def check_cmd(
    domain: Annotated[str, typer.Argument(help="domain file, or a shipped name")],
    tasks: Annotated[Optional[Path], typer.Option("--tasks", help="task file or folder to check against it")] = None,  # noqa: UP045
) -> None:
    """Load a domain (strict schema, cross-references, hooks) and optionally its tasks; print a summary."""
    from robosr.domains import load_domain, load_tasks

    dom = load_domain(domain)
    typer.echo(f"{dom.source}: domain {dom.name!r} ({dom.profile}): {len(dom.actions)} actions "
               f"({', '.join(a.name for a in dom.actions)}), relations {sorted(dom.relations)}, "
               f"states {sorted(dom.states)}")
    if tasks is not None:
        for t in load_tasks(tasks, dom):
            typer.echo(f"  {t.id}: {len(t.graph.nodes)} objects, goal ok")


@domain_app.command("list")
def list_cmd() -> None:
    """The shipped domains and their example task folders."""
    from robosr.domains import shipped_domains, shipped_tasks

    for name in shipped_domains():
        folder = shipped_tasks(name)
        n = len([f for f in folder.iterdir() if f.suffix == ".yaml"]) if folder.is_dir() else 0
        typer.echo(f"{name}: {n} example tasks" + (f" in {folder}" if n else ""))


@domain_app.command("schema")
def schema_cmd(
    kind: Annotated[str, typer.Argument(help="domain or task")] = "domain",
) -> None:
    """Print the JSON Schema of domain files (or of domain task files)."""
    from robosr.domains.validate import schema

    if kind not in ("domain", "task"):
        from robosr.errors import ConfigError

        raise ConfigError(f"schema kind must be 'domain' or 'task', got {kind!r}")
    typer.echo(json.dumps(schema(kind), indent=2))
