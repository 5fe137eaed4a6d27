"""``robosr gsr score`` and ``robosr gsr step``: the benchmark's judges and rules as filters over JSONL.

Useful to rescore another simulator's runs (``score``) or to check what GSR-bench's code does with a
state and a command or a raw model reply (``step``).  One JSON object per input line, in order; a bad
line is an error naming the file, the line and the field.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated, Any, Optional

import typer


def register(app: typer.Typer) -> None:
    from robosr.cli.core import gsr_app

    gsr_app.command("score")(gsr_score)
    gsr_app.command("step")(gsr_step)


def _lines(path: Path, required: set[str], optional: frozenset[str] | set[str] = frozenset()) -> Iterator[tuple[str, dict[str, Any]]]:
    from robosr.errors import SchemaError
    from robosr.schema.jsonio import _check_keys
    from robosr.textio import parse_json, read_text

    text = read_text(path, SchemaError)  # a folder, a path under a file, bytes that are not UTF-8: one error
    for i, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        where = f"{path}:{i}"
        doc = parse_json(line, where, SchemaError)  # also: nesting, 4,300-digit integers, keys given twice
        d = _check_keys(doc, where, required, optional)
        for key in ("nodes", "edges"):
            v = d.get(key)
            if key in required and (not isinstance(v, list) or not all(isinstance(x, str) for x in v)):
                raise SchemaError(f"{where}: {key!r} must be a list of strings")
        yield where, dict(d)


def _graph(where: str, d: dict[str, Any]) -> Any:
    from robosr.errors import RobosrError, SchemaError
    from robosr.schema.validate import validate
    from robosr.schema.wire import from_wire

    try:
        g = from_wire(d["nodes"], d["edges"])
        validate(g).raise_if_invalid()
    except RobosrError as exc:
        raise SchemaError(f"{where}: {exc}") from None
    return g


def gsr_score(
    configs: Annotated[Path, typer.Argument(help="GSR-bench saved_configs.yaml holding the tasks")],
    states: Annotated[Path, typer.Option("--states", help='JSONL: {"number": N, "nodes": [...], "edges": [...]} per final scene')],
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="write the JSONL here instead of stdout")] = None,  # noqa: UP045
) -> None:
    """Score final scenes with the official judges (bug-compatible) and the strict scorer."""
    from robosr.errors import RobosrError, SchemaError
    from robosr.fsio import atomic_write_text
    from robosr.tasks.gsr.configs import load_gsr_tasks
    from robosr.tasks.scoring import score_final

    tasks = {t.number: t for t in load_gsr_tasks(configs)}
    rows = []
    for where, d in _lines(states, {"number", "nodes", "edges"}):
        n = d["number"]
        if not isinstance(n, int) or isinstance(n, bool) or n not in tasks:
            raise SchemaError(f"{where}: number {n!r} is not a config of {configs}")
        try:
            s = score_final(tasks[n], _graph(where, d))
        except RobosrError as exc:
            raise SchemaError(f"{where}: {exc}") from None
        rows.append({"number": n, "official_progress": s.official.progress, "official_success": s.official.success,
                     "strict_progress": s.strict.progress, "strict_success": s.strict.success})
    _write(rows, out, atomic_write_text)


def _write(rows: list[dict[str, Any]], out: Path | None, writer: Any) -> None:
    text = "".join(json.dumps(r, ensure_ascii=False) + "\n" for r in rows)
    if out is None:
        typer.echo(text, nl=False)
    else:
        writer(out, text)


def gsr_step(
    cases: Annotated[Path, typer.Option("--cases", help='JSONL: {"nodes", "edges", "command"} or {"nodes", "edges", "reply"}')],
    profile: Annotated[str, typer.Option("--profile", help="gsr (the benchmark's code) | robosr")] = "gsr",
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="write the JSONL here instead of stdout")] = None,  # noqa: UP045
) -> None:
    """Apply one command (or a raw model reply, through the reference reply parser) to each state."""
    from robosr.errors import CommandParseError, SchemaError
    from robosr.fsio import atomic_write_text
    from robosr.schema.wire import to_wire
    from robosr.world import gsr
    from robosr.world.commands import extract_command, parse_command
    from robosr.world.model import Note, Outcome, World
    from robosr.world.profiles import Profile, profile_of

    prof = profile_of(profile)
    rows = []
    for where, d in _lines(cases, {"nodes", "edges"}, {"command", "reply"}):
        if ("command" in d) == ("reply" in d):
            raise SchemaError(f"{where}: give exactly one of 'command' and 'reply'")
        text = d.get("command", d.get("reply"))
        if not isinstance(text, str):
            raise SchemaError(f"{where}: {'command' if 'command' in d else 'reply'!r} must be a string")
        graph = _graph(where, d)
        world = World(graph, prof)
        nodes, edges = to_wire(graph)
        row: dict[str, Any] = {"status": "unparseable", "reason": None, "command": None, "nodes": nodes,
                               "edges": edges}
        if "reply" in d:
            text = gsr.reply_command(text) if prof is Profile.GSR else extract_command(text)
        if text is not None:
            try:
                cmd = gsr.parse_validator_command(text) if prof is Profile.GSR else parse_command(text)
            except CommandParseError:
                cmd = None
            row["command"] = text
            if cmd is not None:
                act = world.resolve(cmd)
                res = act if isinstance(act, Outcome) else world.apply(world.initial, act)
                if not res.ok:
                    row.update(status="refused", reason=res.reason.value if res.reason else None)
                else:
                    status = {Note.NO_EFFECT: "no_effect", Note.NO_COMPLETION: "timeout"}.get(res.note, "executed") \
                        if res.note is not None else "executed"
                    n2, e2 = to_wire(world.to_graph(res.state))
                    row.update(status=status, nodes=n2, edges=e2)
        rows.append(row)
    _write(rows, out, atomic_write_text)
