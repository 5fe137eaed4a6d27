"""The environment seam: what the closed-loop runner drives.

An :class:`Environment` owns the true world state of one episode and answers
commands with a typed :class:`StepOutcome`.  The symbolic environment applies
robosr's world model; a perceived environment (``robosr.perception``) renders
and perceives what it shows; a ROS environment (``robosr.ros``) talks to a
simulator or robot.  Every one of them uses the same outcome taxonomy:

* the **agent's** outcomes, scored: ``executed``, ``refused`` (a precondition
  failed, ``reason`` says which), ``unparseable`` (no command in the reply),
  ``repeated`` (the repetition guard refused it), ``no_effect`` (accepted,
  nothing moved, no completion signal) and ``timeout`` (accepted, the state
  may have changed, no completion signal);
* failures of the **machinery** (endpoint, transport, a simulator that stops
  publishing) are not outcomes: they raise :class:`~robosr.errors.InfrastructureError`
  and the episode is recorded as unfinished, never scored as the agent's.

``profile`` names the semantics the environment implements (``gsr``: the
benchmark's code, bug for bug; ``robosr``: principled rules; ``domain:<name>``:
a declarative domain); agents are told it at ``reset`` so their predictions
match what they will observe.  A refusal's ``reason`` is a
:class:`~robosr.world.model.Reason` under the built-in profiles and a
:class:`DomainReason` (a code the domain file declares) under a domain.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING, Protocol, runtime_checkable

from robosr.errors import SchemaError
from robosr.schema.graph import SceneGraph

if TYPE_CHECKING:
    from robosr.tasks.task import Task
    from robosr.world.model import Reason


class Outcome(StrEnum):
    """What one agent turn did (the one taxonomy of every environment)."""

    EXECUTED = "executed"
    REFUSED = "refused"
    UNPARSEABLE = "unparseable"
    REPEATED = "repeated"
    NO_EFFECT = "no_effect"
    TIMEOUT = "timeout"

    @property
    def accepted(self) -> bool:
        """The environment took the command (it may still have done nothing)."""
        return self in (Outcome.EXECUTED, Outcome.NO_EFFECT, Outcome.TIMEOUT)


_CODE = re.compile(r"[a-z][a-z0-9_]*")
_UNKNOWN_NAME = frozenset({"unknown_object", "unknown_target"})  # every domain's codes for names not in the scene


@dataclass(frozen=True, slots=True)
class DomainReason:
    """A refusal reason a declarative domain declares (a precondition's ``reason`` code, e.g.
    ``target_closed``).  It reads like :class:`~robosr.world.model.Reason` (``value``, ``rule``,
    ``hallucination``, ``common_sense``) so metrics treat both alike; a code that is also a built-in
    reason (the ``gsr`` and ``robosr`` domains use those) keeps that reason's error category."""

    code: str

    def __post_init__(self) -> None:
        if not isinstance(self.code, str) or not _CODE.fullmatch(self.code):
            raise SchemaError(f"a domain reason code must match [a-z][a-z0-9_]*, got {self.code!r}")

    @property
    def value(self) -> str:
        return self.code

    @property
    def rule(self) -> int | None:
        return None

    @property
    def hallucination(self) -> bool:
        """The command names something that is not in the scene."""
        return self.code in _UNKNOWN_NAME

    @property
    def common_sense(self) -> bool:
        """Physically implausible regardless of the state: only a code that is a built-in common-sense reason."""
        from robosr.world.model import Reason

        return self.code in Reason._value2member_map_ and Reason(self.code).common_sense

    def __str__(self) -> str:
        return self.code


@dataclass(frozen=True, slots=True)
class StepOutcome:
    """The environment's answer to one command; ``graph`` is what is observed after it."""

    status: Outcome
    command: str | None
    graph: SceneGraph
    reason: Reason | DomainReason | None = None
    message: str = ""


@runtime_checkable
class Environment(Protocol):
    """Drives one episode at a time; ``profile`` is ``"gsr"`` or ``"robosr"``."""

    profile: str

    def reset(self, task: Task) -> SceneGraph:
        """Load ``task``'s initial scene and return the first observation."""
        ...

    def observe(self) -> SceneGraph:
        """The current observation (perceived environments may differ from the true state)."""
        ...

    def step(self, command: str) -> StepOutcome:
        """Validate and execute one command (already extracted from the agent's reply)."""
        ...

    def close(self) -> None:
        """Release what the environment holds (nodes, sockets, processes)."""
        ...


__all__ = ["DomainReason", "Environment", "Outcome", "StepOutcome"]
