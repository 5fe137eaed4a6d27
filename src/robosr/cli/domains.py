"""Declarative domains on the command line: ``robosr domain check|list|schema``, ``robosr bench domain``,
and the ``--domain`` forms of ``robosr plan``, ``robosr pddl`` and ``robosr data build`` (which call here)."""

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


def data_domain(domain_spec: str, tasks: Path | None, out: Path, *, seed: int = 0, fmt: str = "jsonl",
                types: str | None = None) -> None:
    """``robosr data build --domain FILE --tasks DIR --out DIR``: next_action/forward/inverse/goal_interp samples."""
    from robosr.domains.data import TYPES, build_domain_data

    domain, loaded = _tasks(domain_spec, tasks)
    chosen = tuple(s.strip() for s in types.split(",")) if types else TYPES
    manifest = build_domain_data(domain, loaded, out, seed=seed, types=chosen, fmt=fmt)
    typer.echo(f"{manifest['rows']} samples from {len(loaded)} tasks ({domain.profile}) -> {out / str(manifest['file'])}")
    typer.echo("counts: " + json.dumps(manifest["counts"]))


def bench_domain(
    domain: Annotated[str, typer.Option("--domain", help="domain file, or a shipped name (gsr, household, robosr)")],
    tasks: Annotated[Optional[Path], typer.Option("--tasks", help="task file or folder (default: the domain's examples)")] = None,  # noqa: UP045
    agent: Annotated[str, typer.Option(help="planner (A* to the evaluator goal), goal-planner (goal read from the instruction) or random")] = "planner",
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="folder for episodes.jsonl and summary.json")] = None,  # noqa: UP045
    seed: Annotated[int, typer.Option(help="agent seed")] = 0,
    max_steps: Annotated[int, typer.Option(help="turn budget per episode")] = 30,
) -> None:
    """Run an agent closed-loop on a domain's task suite (symbolic environment under the domain's rules)."""
    from robosr.domains.env import run_suite, summarize
    from robosr.fsio import atomic_write_text

    dom, loaded = _tasks(domain, tasks)
    episodes = run_suite(dom, loaded, agent, seed=seed, max_steps=max_steps)
    for e in episodes:
        executed = sum(s.status == "executed" for s in e.steps)
        typer.echo(f"{e.task}: {'success' if e.success else 'failure'}, {executed} executed / {len(e.steps)} steps"
                   + (f" (optimal {e.optimal})" if e.optimal is not None else "")
                   + ("" if e.success else f", unmet: {'; '.join(e.unmet)}")
                   + (f" (agent gave up: {e.agent_error})" if e.agent_error else ""))
    summary = {"domain": dom.name, "profile": dom.profile, "agent": agent, **summarize(episodes)}
    typer.echo(json.dumps(summary))
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "episodes.jsonl", "".join(json.dumps(e.to_json()) + "\n" for e in episodes))
        atomic_write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
        typer.echo(f"wrote {out / 'episodes.jsonl'} and {out / 'summary.json'}")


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
