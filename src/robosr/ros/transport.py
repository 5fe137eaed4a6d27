"""The transport seam: what a node needs from its middleware, whichever it is.

A node publishes and subscribes the protocol's topics (:mod:`robosr.ros.protocol`)
with plain ``data`` values (``str`` for ``std_msgs/String``, ``bool`` for
``std_msgs/Bool``); the transport owns the wire.  Two implementations:
``rosbridge`` (:mod:`robosr.ros.rosbridge`: rosbridge v2 JSON over WebSocket,
as client or server, no ROS install) and ``rclpy`` (:mod:`robosr.ros.rclpy_transport`:
real ROS 2 from the PyPI wheels).  Callbacks run on the transport's thread and
must only hand the value over (nodes put it on a queue).  :attr:`Transport.failure`
says why the transport is dead (``None`` while it works), so a node waiting for
a message can tell a quiet peer from a lost one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

from robosr.errors import ConfigError

Callback = Callable[[Any], None]

TRANSPORTS = ("rosbridge", "rclpy")
BRIDGE_MODES = ("auto", "serve", "connect")
DEFAULT_URL = "ws://127.0.0.1:9090"


@runtime_checkable
class Transport(Protocol):
    name: str

    @property
    def failure(self) -> str | None:
        """Why the transport no longer works (peer gone, connection lost), or ``None``."""
        ...

    def advertise(self, topic: str) -> None:
        """Declare a topic this node publishes (DDS needs time to match peers before the first message)."""

    def publish(self, topic: str, data: Any) -> None:
        """Publish ``data`` on a protocol topic (advertising it first if needed)."""

    def subscribe(self, topic: str, callback: Callback) -> None:
        """Call ``callback(data)`` for every message on ``topic`` (raw ``data``: nodes type-check it)."""

    def subscribers(self, topic: str) -> int | None:
        """How many peers subscribe ``topic`` now (``None``: this transport cannot tell)."""
        ...

    def close(self) -> None:
        """Release sockets, threads and nodes (idempotent)."""


@dataclass(frozen=True, slots=True)
class TransportConfig:
    """How a node reaches its peer: ``rosbridge`` (``bridge`` serve/connect/auto at ``url``) or ``rclpy``."""

    kind: str = "rosbridge"
    url: str = DEFAULT_URL
    bridge: str = "auto"
    connect_timeout: float = 5.0
    node_name: str = "robosr"

    def __post_init__(self) -> None:
        if self.kind not in TRANSPORTS:
            raise ConfigError(f"unknown transport {self.kind!r}; expected one of {list(TRANSPORTS)}")
        if self.bridge not in BRIDGE_MODES:
            raise ConfigError(f"unknown rosbridge mode {self.bridge!r}; expected one of {list(BRIDGE_MODES)}")
        if self.connect_timeout <= 0:
            raise ConfigError(f"connect_timeout must be > 0, got {self.connect_timeout}")

    def build(self) -> Transport:
        if self.kind == "rclpy":
            from robosr.ros.rclpy_transport import RclpyTransport

            return RclpyTransport(self.node_name)
        from robosr.ros.rosbridge import open_rosbridge

        return open_rosbridge(self.url, self.bridge, connect_timeout=self.connect_timeout)


__all__ = ["BRIDGE_MODES", "DEFAULT_URL", "TRANSPORTS", "Callback", "Transport", "TransportConfig"]
