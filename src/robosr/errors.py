"""One exception root with precise subclasses.

Every error robosr raises on bad input derives from :class:`RobosrError`, so a
caller can catch everything robosr-specific with one clause, and messages name
the offending object or field and what was expected.
"""

from __future__ import annotations


class RobosrError(Exception):
    """Root of every robosr error."""


class SchemaError(RobosrError):
    """A serialised document (JSON, YAML, JSONL) does not match its schema."""

    def __init__(self, message: str, *, path: str | None = None) -> None:
        self.path = path
        super().__init__(f"{path}: {message}" if path else message)


class UnknownKeyError(SchemaError):
    """A document carries a key the schema does not define."""


class VersionError(SchemaError):
    """A document declares a format version this robosr cannot read."""


class SceneGraphError(RobosrError):
    """A scene graph is malformed."""


class SceneGraphInvalid(SceneGraphError):
    """Validation found problems; ``problems`` lists every one of them."""

    def __init__(self, problems: list[object]) -> None:
        self.problems = problems
        lines = "\n".join(f"  - {p}" for p in problems)
        super().__init__(f"scene graph has {len(problems)} problem(s):\n{lines}")


class WireFormatError(SceneGraphError):
    """A GSR-bench node or edge string cannot be parsed."""


class DiffConflictError(SceneGraphError):
    """A scene diff does not apply to the graph it was applied to."""


class CommandParseError(RobosrError):
    """A text command is not in the GSR-bench command language."""

    def __init__(self, text: str, reason: str) -> None:
        self.text = text
        self.reason = reason
        super().__init__(f"cannot parse command {text!r}: {reason}")


class GoalError(RobosrError):
    """A goal refers to objects or relations that do not exist, or is malformed."""


class GsrFormatError(SchemaError):
    """A GSR-bench ``saved_configs.yaml`` file is malformed."""


class InstructionError(RobosrError):
    """An instruction cannot be interpreted into a goal."""


class PlanningError(RobosrError):
    """The planner was asked something it cannot answer (not: no plan exists)."""


class RegistryError(RobosrError):
    """A registry lookup or registration failed (unknown or duplicate name)."""


class ConfigError(RobosrError):
    """A configuration value is missing or out of range."""


class DataError(RobosrError):
    """A dataset sample or shard is malformed or fails verification."""


class BackendError(RobosrError):
    """An external backend (LLM endpoint, planner engine, simulator) failed."""


class InfrastructureError(BackendError):
    """The machinery failed (endpoint down after retries, transport lost, a simulator that stops
    publishing): the turn is not the agent's and the episode is left unfinished, to be resumed."""


class EndpointConfigError(ConfigError):
    """An endpoint rejected the request itself (HTTP 400/401/403/404): the run stops at once."""


class TransportError(InfrastructureError):
    """A middleware transport (rosbridge WebSocket, ROS 2 node) could not connect, or lost its peer."""


class ProtocolError(InfrastructureError):
    """A peer sent a message that breaks the topic protocol (malformed JSON, wrong type, missing field)."""


class PerceptionError(RobosrError):
    """Perception input or output is unusable (the message names the image, field or object)."""


class CameraError(PerceptionError):
    """A camera description (``camera.json``) is missing a field or holds an impossible value."""


class FrameError(PerceptionError):
    """An RGB-D frame is inconsistent: mismatched image sizes, NaN depth, empty or unlabelled masks."""


class DomainError(SchemaError):
    """A declarative domain or domain task file is malformed (names the file, the path and what was expected)."""


class FileAccessError(RobosrError):
    """A path cannot be written (or a folder made): it is a directory, sits under a file, or is not writable."""
class MissingDependencyError(ConfigError):
    """An optional extra this command needs is not installed; the message names the extra to install."""
