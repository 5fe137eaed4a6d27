"""The agent interface.

An agent sees an :class:`Observation` (instruction + observed scene graph +
what happened last) and replies with text; the runner extracts the command
(``Action: <command>`` line, GSR style) or ``END``.  Only agents whose config
says ``privileged = True`` get the evaluator's task (goal) in :meth:`reset`;
reports mark them.

Agents are found by name (:func:`agent_class`): a registered name (the
built-in agents), a name that a distribution publishes in the ``robosr.agents``
entry-point group (``[project.entry-points."robosr.agents"] mine =
"my_pkg.agents:MyAgentConfig"``), or a module path ``my_pkg.agents:MyAgentConfig``
(imported on demand, the current directory on the path as a last resort, the
way ``uvicorn`` finds an app).  Both plug-in kinds are registered under the
name they were asked by, so worker processes find them the same way.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Protocol, runtime_checkable

from robosr.registry import Registry
from robosr.schema.graph import SceneGraph

if TYPE_CHECKING:
    from robosr.tasks.task import Task


@dataclass(frozen=True, slots=True)
class Observation:
    task_id: str
    instruction: str
    graph: SceneGraph  # what the agent observes (perturbations included)
    step: int  # commands executed so far
    mode: str  # reference | feedback | perturb
    previous_action: str | None = None
    previous_ok: bool | None = None
    feedback: str | None = None  # refusal message (feedback/perturb modes)
    history: tuple[str, ...] = ()  # executed commands, in order
    # what happened to the previous command: executed | refused | unparseable | repeated | no_effect | timeout
    previous_status: str | None = None
    profile: str = "gsr"  # semantics profile of the environment (robosr.world.profiles)


@runtime_checkable
class Agent(Protocol):
    name: str
    privileged: bool

    def reset(self, instruction: str, graph: SceneGraph, task: Task | None = None) -> None:
        """Start an episode; ``task`` is given only to privileged agents.  Agents whose ``reset``
        also takes a ``profile`` keyword are told the environment's semantics profile (``gsr`` or
        ``robosr``) so that their own predictions match what they will observe."""

    def act(self, obs: Observation) -> str:
        """Reply text containing one command (``Action: ...``) or ``END``."""
        ...


@dataclass(frozen=True)
class AgentConfig:
    """Base of agent configs; subclasses are registered in :data:`AGENTS` and ``build()`` an agent."""

    name: ClassVar[str] = ""
    privileged: ClassVar[bool] = False

    def build(self) -> Agent:  # pragma: no cover - abstract
        raise NotImplementedError


AGENTS: Registry[type[AgentConfig]] = Registry("agent")


def agent_config(name: str, options: Mapping[str, Any] | None = None) -> AgentConfig:
    """The registered config for ``name`` with ``options`` (unknown options are rejected)."""
    import dataclasses

    from robosr.errors import ConfigError

    cls = agent_class(name)
    opts = dict(options or {})
    fields = {f.name for f in dataclasses.fields(cls)}
    unknown = set(opts) - fields
    if unknown:
        raise ConfigError(f"agent {name!r} has no option(s) {sorted(unknown)}; options: {sorted(fields)}")
    return cls(**opts)


def build_agent(name: str, **options: Any) -> Agent:
    """Build a registered agent by name with config options (unknown options are rejected)."""
    return agent_config(name, options).build()


_BUILTIN = ("robosr.agents.planner", "robosr.agents.random", "robosr.agents.llm", "robosr.agents.interpreter",
            "robosr.agents.model", "robosr.agents.goal_planner", "robosr.agents.noop", "robosr.agents.domain")
ENTRY_POINT_GROUP = "robosr.agents"


def agent_class(name: str) -> type[AgentConfig]:
    """The config class for ``name``: registered, an entry point of ``robosr.agents``, or ``module:Class``."""
    from robosr.errors import RegistryError

    _load_builtin_agents()
    if name in AGENTS:
        return AGENTS.get(name)
    if ":" in name:
        cls = _import_config(name)
    else:
        eps = {ep.name: ep for ep in _entry_points()}
        if name not in eps:
            known = sorted(set(AGENTS.names()) | set(eps))
            raise RegistryError(f"unknown agent {name!r}; known: {', '.join(known)} (or a module path "
                                "'my_pkg.agents:MyAgentConfig')")
        try:
            loaded = eps[name].load()
        except Exception as exc:
            raise RegistryError(f"agent entry point {name!r} ({eps[name].value}) failed to load: "
                                f"{type(exc).__name__}: {exc}") from None
        cls = _check_config(loaded, f"entry point {name!r} ({eps[name].value})")
    if name not in AGENTS:  # the module may have registered itself under this very name on import
        AGENTS.add(name, cls)
    return AGENTS.get(name)


def _entry_points() -> list[Any]:
    from importlib.metadata import entry_points

    return list(entry_points(group=ENTRY_POINT_GROUP))


def _import_config(spec: str) -> type[AgentConfig]:
    import importlib
    import os
    import sys

    from robosr.errors import RegistryError

    module, _, attr = spec.partition(":")
    if not module or not attr:
        raise RegistryError(f"agent {spec!r}: a module path is 'package.module:ConfigClass'")
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        top = module.split(".")[0]
        if exc.name is None or exc.name.split(".")[0] != top or os.getcwd() in sys.path:
            raise RegistryError(f"agent {spec!r}: cannot import {module!r}: {exc}") from None
        sys.path.append(os.getcwd())  # a module file in the working directory, as 'python -m' would see it
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as exc2:
            raise RegistryError(f"agent {spec!r}: cannot import {module!r}: {exc2}") from None
    obj: Any = mod
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise RegistryError(f"agent {spec!r}: module {module!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    return _check_config(obj, f"agent {spec!r}")


def _check_config(obj: Any, what: str) -> type[AgentConfig]:
    import dataclasses

    from robosr.errors import RegistryError

    if not (isinstance(obj, type) and issubclass(obj, AgentConfig) and dataclasses.is_dataclass(obj)):
        raise RegistryError(f"{what} is {obj!r}, expected a dataclass subclass of robosr.agents.base.AgentConfig")
    if not obj.name:
        raise RegistryError(f"{what}: the config class needs a non-empty 'name' (ClassVar[str])")
    return obj


def _load_builtin_agents() -> None:
    import importlib

    for mod in _BUILTIN:
        try:
            importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name != mod:
                raise
