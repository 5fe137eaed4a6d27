"""The source plug-in interface: a config dataclass (registered by name) builds a :class:`Source`,
which turns a unit index into the episodes of one scene."""

from __future__ import annotations

import dataclasses
import importlib
from typing import Any, ClassVar, Protocol

from robosr.data.decompose import RobosrTrace
from robosr.data.records import Episode
from robosr.errors import ConfigError
from robosr.registry import Registry

UnitEpisodes = list[tuple[Episode, RobosrTrace | None]]


class Source(Protocol):
    name: str

    def unit(self, index: int, rng: Any) -> UnitEpisodes | None:
        """Episodes of one scene for work unit ``index`` (``None``: nothing usable for this unit)."""
        ...


class SourceConfig(Protocol):
    name: ClassVar[str]

    def build(self) -> Source: ...


SOURCES: Registry[type] = Registry("data source")

_BUILTIN = ("procedural", "virtualhome", "behavior", "bddl_activities", "epic", "gsr_cells", "domain")


def _load_builtins() -> None:
    for mod in _BUILTIN:
        importlib.import_module(f"robosr.data.sources.{mod}")


def source_to_json(cfg: Any) -> dict[str, Any]:
    out: dict[str, Any] = {"name": type(cfg).name}
    for f in dataclasses.fields(cfg):
        v = getattr(cfg, f.name)
        if dataclasses.is_dataclass(v) and not isinstance(v, type):
            out[f.name] = dataclasses.asdict(v)
        else:
            out[f.name] = list(v) if isinstance(v, tuple) else v
    return out


def source_from_json(doc: dict[str, Any]) -> Any:
    """A source config from ``{"name": ..., <fields>}``; unknown fields are rejected."""
    _load_builtins()
    if not isinstance(doc, dict) or "name" not in doc:
        raise ConfigError(f"source entry {doc!r} needs a 'name' (one of {SOURCES.names()})")
    cls = SOURCES.get(doc["name"])
    fields = {f.name: f for f in dataclasses.fields(cls)}
    kwargs: dict[str, Any] = {}
    for k, v in doc.items():
        if k == "name":
            continue
        if k not in fields:
            raise ConfigError(f"source {doc['name']!r} has no option {k!r}; known: {sorted(fields)}")
        f = fields[k]
        default = f.default if f.default is not dataclasses.MISSING else (
            f.default_factory() if f.default_factory is not dataclasses.MISSING else None)
        where = f"source {doc['name']!r} option {k!r}"
        if dataclasses.is_dataclass(default) and not isinstance(default, type):
            if not isinstance(v, dict):
                raise ConfigError(f"{where}: expected an object, got {type(v).__name__}")
            sub = {sf.name: getattr(default, sf.name) for sf in dataclasses.fields(default)}
            unknown = sorted(set(v) - set(sub))
            if unknown:
                raise ConfigError(f"{where} has no field(s) {unknown}; known: {sorted(sub)}")
            v = type(default)(**{kk: _typed(f"{where}.{kk}", vv, sub[kk]) for kk, vv in v.items()})
        else:
            v = _typed(where, v, default)
        kwargs[k] = v
    return cls(**kwargs)


def _typed(where: str, v: Any, default: Any) -> Any:
    """``v`` checked against the type of the field's default (JSON lists become tuples)."""
    import math

    if default is None:
        return tuple(v) if isinstance(v, list) else v
    if isinstance(default, tuple):
        if not isinstance(v, list | tuple):
            raise ConfigError(f"{where}: expected a list, got {type(v).__name__}")
        elem = default[0] if default else None
        return tuple(_typed(f"{where}[{i}]", x, elem) for i, x in enumerate(v))
    if isinstance(default, bool):
        ok = isinstance(v, bool)
    elif isinstance(default, int):
        ok = isinstance(v, int) and not isinstance(v, bool)
    elif isinstance(default, float):
        ok = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
        v = float(v) if ok else v
    else:
        ok = isinstance(v, type(default))
    if not ok:
        want = "a finite number" if isinstance(default, float) else type(default).__name__
        raise ConfigError(f"{where}: expected {want}, got {v!r:.60}")
    return v
