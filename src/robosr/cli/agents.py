"""``robosr agents``: every registered agent with its ``-O key=value`` options (type, default, meaning)."""

from __future__ import annotations

import dataclasses
import inspect
import re
from typing import Annotated, Any, Optional

import typer

_FIELD = re.compile(r"^\s+(\w+)\s*:\s*[^=#]+?(?:=[^#]*)?(?:#\s*(.*))?$")


def register(app: typer.Typer) -> None:
    app.command("agents")(agents_cmd)


def option_docs(cls: type) -> dict[str, str]:
    """``{option: comment}`` from the trailing comments of the config dataclass's field lines."""
    try:
        lines = inspect.getsource(cls).splitlines()
    except (OSError, TypeError):
        return {}
    out: dict[str, str] = {}
    for line in lines:
        m = _FIELD.match(line)
        if m and m.group(2):
            out.setdefault(m.group(1), m.group(2).strip())
    return out


def describe(name: str) -> list[str]:
    from robosr.agents.base import AGENTS

    cls = AGENTS.get(name)
    doc = (inspect.getdoc(cls) or "").splitlines()
    head = f"{name}{' (privileged: sees the evaluator goal)' if cls.privileged else ''}"
    lines = [head + (f" — {doc[0]}" if doc and not doc[0].startswith(cls.__name__ + "(") else "")]
    docs = option_docs(cls)
    for f in dataclasses.fields(cls):
        default: Any = f.default
        if default is dataclasses.MISSING:
            factory: Any = f.default_factory
            default = factory() if factory is not dataclasses.MISSING else "(required)"
        text = f"  -O {f.name}: {f.type} = {default!r}"
        if f.name in docs:
            text += f"  # {docs[f.name]}"
        lines.append(text)
    presets = getattr(inspect.getmodule(cls), "SAMPLING_PRESETS", None)
    if isinstance(presets, dict):
        lines.append("  sampling presets: " + "; ".join(
            f"{k}: " + (", ".join(f"{a}={getattr(v, a)}" for a in ("temperature", "top_p", "top_k", "max_tokens",
                                                                   "thinking") if getattr(v, a) is not None)
                        or "only the options set explicitly")
            for k, v in presets.items()))
    return lines


def agents_cmd(
    name: Annotated[Optional[str], typer.Argument(help="one agent (default: all)")] = None,  # noqa: UP045
) -> None:
    """List the registered agents and the options 'robosr bench gsr -O key=value' accepts."""
    from robosr.agents.base import AGENTS, _load_builtin_agents

    _load_builtin_agents()
    names = [name] if name else sorted(AGENTS.names())
    for n in names:
        typer.echo("\n".join(describe(n)))
