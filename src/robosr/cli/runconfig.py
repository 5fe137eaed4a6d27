"""``--run-config run.yaml``: a command's options from a YAML file, overridden by flags on the command line.

The file is a mapping of the command's option names (``agent``, ``mode``,
``agent_option`` ...; dashes or underscores) to values.  An eager option
callback loads it into click's ``Context.default_map`` before any other option
is read, so click itself converts and validates every value exactly as if it
had been typed, and a flag given on the command line wins over the file.  An
unknown key is an error that names it.  A repeatable option takes a list, and
a ``key=value`` one such as ``agent_option`` (``-O``) also takes a mapping
(``{model: Qwen/Qwen3-8B}``); mappings and lists inside values are passed on as
JSON text (``source: [{name: virtualhome, root: /data/vh}]``).  Relative paths
are relative to the working directory, as on the command line.

Example (``run.yaml``)::

    agent: llm
    mode: feedback
    agent_option: {base_url: "http://127.0.0.1:8000/v1", model: Qwen/Qwen3-8B}
    out: runs/qwen3-feedback
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import typer

RUN_CONFIG_HELP = "YAML file of this command's options (flags given here override it)"


def _scalar(x: Any) -> str:
    if x is None:
        return "null"
    if isinstance(x, bool):
        return str(x).lower()
    return json.dumps(x) if isinstance(x, (dict, list)) else str(x)


def _text(x: Any) -> Any:
    """Mappings and lists inside a value travel as JSON text (e.g. ``data build --source``)."""
    return json.dumps(x) if isinstance(x, (dict, list)) else x


def _load(ctx: typer.Context, param: typer.CallbackParam, value: Path | None) -> Path | None:
    if value is None or getattr(ctx, "resilient_parsing", False):
        return value
    import yaml

    from robosr.errors import ConfigError

    try:
        doc = yaml.safe_load(Path(value).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"--run-config: file not found: {value}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"--run-config {value}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if doc is None:
        doc = {}
    if not isinstance(doc, dict):
        raise ConfigError(f"--run-config {value}: expected a mapping of option names to values, "
                          f"got {type(doc).__name__}")
    params = {p.name: p for p in ctx.command.params if p.name and p.name != param.name}
    defaults: dict[str, Any] = {}
    for key, v in doc.items():
        name = str(key).replace("-", "_")
        target = params.get(name)
        if target is None:
            raise ConfigError(f"--run-config {value}: unknown key {key!r} for '{ctx.command_path}'; "
                              f"known: {', '.join(sorted(params))}")
        if getattr(target, "multiple", False):
            if isinstance(v, dict):  # {key: value} for a repeatable key=value option such as -O
                v = [f"{k}={_scalar(x)}" for k, x in v.items()]
            elif isinstance(v, list):
                v = [_text(x) for x in v]
            else:
                v = [_text(v)]
        else:
            v = _text(v)
        defaults[name] = v
    ctx.default_map = {**(ctx.default_map or {}), **defaults}
    return value


def run_config_option() -> Any:
    """The ``--run-config`` option (eager: it must run before the options it supplies)."""
    return typer.Option("--run-config", help=RUN_CONFIG_HELP, is_eager=True, callback=_load,
                        dir_okay=False)


__all__ = ["RUN_CONFIG_HELP", "run_config_option"]
