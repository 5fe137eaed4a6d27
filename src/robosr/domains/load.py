"""Reading domain files: YAML or JSON, schema-checked, compiled; shipped domains by name."""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from robosr.domains.spec import Domain, compile_domain
from robosr.domains.validate import check_document
from robosr.errors import DomainError
from robosr.schema.graph import SceneGraph

if TYPE_CHECKING:
    from robosr.domains.world import DomainWorld
    from robosr.world.model import World

PREFIX = "domain:"


class _Loader(yaml.SafeLoader):
    """YAML with YAML 1.2 booleans: ``on``/``off``/``yes``/``no`` stay strings (``on`` is a relation)."""


_Loader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:bool"]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver("tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                              list("tTfF"))


def read_document(path: str | Path) -> Any:
    """A YAML/JSON document; read errors become :class:`DomainError` naming the file."""
    from robosr.textio import parse_json, parse_yaml, read_text

    p = Path(path)
    text = read_text(p, DomainError)  # a folder, a path under a file, bytes that are not UTF-8
    if p.suffix == ".json":
        return parse_json(text, str(p), DomainError)
    return parse_yaml(text, str(p), DomainError, loader_class=_Loader)  # depth, alias bombs, huge ints


def shipped_domains() -> tuple[str, ...]:
    lib = resources.files("robosr.domains").joinpath("library")
    return tuple(sorted(f.name[:-5] for f in lib.iterdir() if f.name.endswith(".yaml")))


def shipped_path(name: str) -> Path:
    return Path(str(resources.files("robosr.domains").joinpath("library", f"{name}.yaml")))


def shipped_tasks(name: str) -> Path:
    """The folder of example task files of a shipped domain."""
    return Path(str(resources.files("robosr.domains").joinpath("library", name)))


def domain_from_document(doc: Any, source: str) -> Domain:
    check_document(doc, "domain", source)
    return compile_domain(doc, source)


_LOADED: dict[str, Domain] = {}  # profile -> the domain of that name loaded last in this process


def load_domain(spec: str | Path) -> Domain:
    """A domain from a file path, a shipped name (``household``) or a profile name (``domain:household``).

    A profile name first finds the domain of that name loaded last in this process (a user's file:
    agents told ``domain:sorting`` at reset find the domain the environment runs), then a shipped one."""
    s = str(spec)
    if s.startswith(PREFIX) and s in _LOADED:
        return _LOADED[s]
    domain = _load(s)
    _LOADED[domain.profile] = domain
    return domain


def domain_ref(domain: Domain) -> str:
    """What a sample records to load ``domain`` again: its shipped name, else its file (absolute)."""
    if domain.name in shipped_domains() and Path(domain.source) == shipped_path(domain.name):
        return domain.name
    p = Path(domain.source)
    return str(p.resolve()) if p.exists() else domain.source


_BY_REF: dict[str, Domain] = {}


def domain_by_ref(ref: str) -> Domain:
    """:func:`load_domain` memoised by reference (samples, rewards and checks load one domain many times)."""
    hit = _BY_REF.get(ref)
    if hit is None:
        if len(_BY_REF) > 64:
            _BY_REF.clear()
        hit = _BY_REF[ref] = load_domain(ref)
    return hit


def _load(s: str) -> Domain:
    name = s[len(PREFIX):] if s.startswith(PREFIX) else s
    p = Path(s)
    if not p.exists() and "/" not in name and not name.endswith((".yaml", ".yml", ".json")):
        if name not in shipped_domains():
            raise DomainError(f"{s}: no such domain file and no shipped domain of that name "
                              f"(shipped: {list(shipped_domains())})")
        p = shipped_path(name)
    return domain_from_document(read_document(p), str(p))


def world_for_profile(profile: str, graph: SceneGraph) -> World | DomainWorld:
    """The world model a semantics profile names: ``gsr``/``robosr`` (built in) or ``domain:<file or name>``."""
    if profile.startswith(PREFIX):
        from robosr.domains.world import DomainWorld

        return DomainWorld(load_domain(profile), graph)
    from robosr.world.model import World

    return World(graph, profile)


__all__ = ["PREFIX", "domain_by_ref", "domain_ref", "world_for_profile", "domain_from_document", "load_domain", "read_document", "shipped_domains", "shipped_tasks"]
