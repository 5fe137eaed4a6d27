"""``robosr`` entry point: sub-command groups registered from their own modules."""

from __future__ import annotations

import os
import sys

import typer

from robosr.cli import core

app = typer.Typer(
    name="robosr",
    help="Robot task reasoning over structured scene graphs.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
core.register(app)


def _version(value: bool) -> None:
    if value:
        from robosr.provenance import git_commit, robosr_version

        git = git_commit()
        typer.echo(f"robosr {robosr_version()}" + (f" (git {git['commit'][:12]}{'+dirty' if git['dirty'] else ''})"
                                                   if git else ""))
        raise typer.Exit()


@app.callback()
def _root(version: bool = typer.Option(False, "--version", is_eager=True, callback=_version,
                                       help="print robosr's version (and git commit) and exit")) -> None:
    """Robot task reasoning over structured scene graphs."""


# offline joins the bench and data groups: keep it after them
for _module in ("gsr_tools", "bench", "data", "train", "view", "agents", "ros", "perceive", "domains", "experiment", "offline"):
    try:
        _mod = __import__(f"robosr.cli.{_module}", fromlist=["register"])
    except ModuleNotFoundError as _exc:  # a sub-package not present in this build
        if _exc.name != f"robosr.cli.{_module}":
            raise
        continue
    _mod.register(app)


def _one_line(message: str, limit: int = 2000) -> str:
    """An error message as one line of bounded length (a message can quote a huge bad value)."""
    text = " ".join(ln.strip() for ln in message.splitlines() if ln.strip())
    return text if len(text) <= limit else f"{text[:limit]} ... ({len(text) - limit:,} more characters)"


def main(argv: list[str] | None = None) -> int:
    from robosr.errors import RobosrError

    try:
        rv = app(args=argv, standalone_mode=False)
    except RobosrError as exc:
        typer.echo("error: " + _one_line(str(exc)), err=True)
        return 2
    except typer.Exit as exc:
        return int(exc.exit_code or 0)
    except typer.Abort:
        typer.echo("aborted", err=True)
        return 130
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        return 130
    except Exception as exc:  # click usage errors (typer may vendor its own click: duck-type them)
        show = getattr(exc, "show", None)
        code = getattr(exc, "exit_code", None)
        if callable(show) and isinstance(code, int):
            show()
            return code
        # The safety net, not the fix: every bad input must meet a precise RobosrError at its source. One
        # line still, so scripts parsing stderr never meet a traceback (ROBOSR_TRACEBACK=1 re-raises).
        if os.environ.get("ROBOSR_TRACEBACK"):
            raise
        typer.echo(f"error: internal error ({type(exc).__name__}): {_one_line(str(exc), 500)}", err=True)
        return 2
    return rv if isinstance(rv, int) else 0


if __name__ == "__main__":
    sys.exit(main())
