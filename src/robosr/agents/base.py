"""The agent interface.

An agent sees an :class:`Observation` (instruction + observed scene graph +
what happened last) and replies with text; the runner extracts the command
(``Action: <command>`` line, GSR style) or ``END``.  Only agents whose config
says ``privileged = True`` get the evaluator's task (goal) in :meth:`reset`;
reports mark them.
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

    _load_builtin_agents()
    cls = AGENTS.get(name)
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
            "robosr.agents.model", "robosr.agents.goal_planner")


def _load_builtin_agents() -> None:
    import importlib

    for mod in _BUILTIN:
        try:
            importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name != mod:
                raise
