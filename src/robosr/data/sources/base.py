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

_BUILTIN = ("procedural", "virtualhome", "behavior", "bddl_activities", "epic", "gsr_cells")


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
        if dataclasses.is_dataclass(default) and not isinstance(default, type) and isinstance(v, dict):
            v = type(default)(**{kk: tuple(vv) if isinstance(vv, list) else vv for kk, vv in v.items()})
        elif isinstance(v, list):
            v = tuple(v)
        kwargs[k] = v
    return cls(**kwargs)
