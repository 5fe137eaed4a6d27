"""Real ROS 2: the protocol's topics through rclpy (PyPI wheels ``ros-rclpy``, ``ros-std-msgs``,
``ros-rmw-fastrtps-cpp``).

The wheels' ``ros_wheels_bootstrapper`` (a ``.pth`` file) re-executes the
interpreter once with ``LD_LIBRARY_PATH`` pointing at the wheels' ``ros_*.libs``
folders; :func:`ros_environment` computes the same variables for processes
robosr starts itself (and for a shell: ``robosr ros env``).  Each transport has
its own rclpy context, node and executor thread, so a simulator node and an
agent node can live in one process and still talk through DDS.  QoS is
GSR-bench's: reliable, volatile, keep-last 10 (``/scene_graph_init``: 1).

DDS discovers peers by multicast; :func:`netns_command` wraps a command in a
loopback-only network namespace (``unshare -n``, ``ip link set lo up``,
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``) so tests never send a packet off
the machine.
"""

from __future__ import annotations

import contextlib
import os
import shlex
import shutil
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

from robosr.errors import ConfigError, TransportError
from robosr.ros.protocol import BOOL, TOPICS, spec
from robosr.ros.transport import Callback

NETNS_FLAG = "ROBOSR_NETNS"


def ros_environment(base: dict[str, str] | None = None) -> dict[str, str]:
    """``base`` (default ``os.environ``) plus the library path the ROS wheels need, localhost discovery."""
    env = dict(os.environ if base is None else base)
    site = Path(sys.prefix) / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages"
    parts = [str(p.resolve()) for p in sorted(site.glob("ros_*.libs")) if p.is_dir()]
    parts.append(str(Path(sys.prefix) / "lib"))
    old = [p for p in env.get("LD_LIBRARY_PATH", "").split(os.pathsep) if p]
    env["LD_LIBRARY_PATH"] = os.pathsep.join(dict.fromkeys(parts + old))
    env["_ROS_WHEELS_BOOTSTRAP_COMPLETE"] = "1"
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    return env


def netns_available() -> str | None:
    """``None`` if a loopback-only namespace can be made here, else why not."""
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        return "unshare or ip (util-linux, iproute2) is not installed"
    try:
        r = subprocess.run(["unshare", "-n", "sh", "-c", "ip link set lo up"], capture_output=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"unshare failed: {exc}"
    if r.returncode != 0:
        return f"unshare -n is not permitted here: {r.stderr.decode(errors='replace').strip()[:200]}"
    return None


def netns_command(argv: list[str]) -> list[str]:
    """``argv`` run inside a fresh loopback-only network namespace."""
    inner = "ip link set lo up && exec " + " ".join(shlex.quote(a) for a in argv)
    return ["unshare", "-n", "sh", "-c", inner]


def reexec_in_netns() -> None:
    """Re-run this very command inside a loopback-only namespace (once: ``ROBOSR_NETNS`` marks the inner run)."""
    if os.environ.get(NETNS_FLAG) or "pytest" in sys.modules:  # in-process callers set up their own namespace
        return
    why = netns_available()
    if why is not None:
        raise ConfigError(f"--transport rclpy runs its nodes in a loopback-only network namespace, but {why}")
    env = ros_environment()
    env[NETNS_FLAG] = "1"
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    sys.stdout.flush()
    sys.stderr.flush()
    argv = netns_command([sys.executable, *sys.orig_argv[1:]])
    os.execvpe(argv[0], argv, env)


def _rclpy() -> Any:
    try:
        import rclpy
        import rclpy.executors
        import rclpy.qos
        from std_msgs.msg import Bool, String
    except (ModuleNotFoundError, ImportError) as exc:
        raise ConfigError("the rclpy transport needs the ROS 2 wheels: pip install 'robosr[ros2]' "
                          f"(ros-rclpy, ros-std-msgs, ros-rmw-fastrtps-cpp); import failed: {exc}") from exc
    return rclpy, String, Bool


class RclpyTransport:
    """One ROS 2 node with its own context and executor thread."""

    name = "rclpy"

    def __init__(self, node_name: str = "robosr") -> None:
        rclpy, self._String, self._Bool = _rclpy()
        self._rclpy = rclpy
        self._context = rclpy.Context()
        try:
            rclpy.init(context=self._context)
            self.node = rclpy.create_node(node_name, context=self._context)
        except Exception as exc:
            raise TransportError(f"cannot start ROS 2 node {node_name!r}: {type(exc).__name__}: {exc}") from exc
        self._lock = threading.Lock()
        self._pubs: dict[str, Any] = {}
        self._subs: dict[str, Any] = {}
        self._callbacks: dict[str, list[Callback]] = {}
        self._closed = False
        self._executor = rclpy.executors.SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, name=f"rclpy-{node_name}", daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        with contextlib.suppress(Exception):  # shutdown while spinning
            self._executor.spin()

    def _qos(self, topic: str) -> Any:
        q = self._rclpy.qos
        return q.QoSProfile(reliability=q.ReliabilityPolicy.RELIABLE, durability=q.DurabilityPolicy.VOLATILE,
                            history=q.HistoryPolicy.KEEP_LAST, depth=spec(topic).depth if topic in TOPICS else 10)

    def _msg_type(self, topic: str) -> Any:
        return self._Bool if topic in TOPICS and spec(topic).type == BOOL else self._String

    @property
    def failure(self) -> str | None:
        if self._closed:
            return "closed"
        return None if self._context.ok() else "the rclpy context was shut down"

    def _publisher(self, topic: str) -> Any:
        with self._lock:
            pub = self._pubs.get(topic)
            if pub is None:
                pub = self._pubs[topic] = self.node.create_publisher(self._msg_type(topic), topic, self._qos(topic))
            return pub

    def advertise(self, topic: str) -> None:
        self._publisher(topic)

    def publish(self, topic: str, data: Any) -> None:
        if self.failure is not None:
            raise TransportError(f"ROS 2 node is down: {self.failure}")
        msg = self._msg_type(topic)()
        msg.data = data
        self._publisher(topic).publish(msg)

    def subscribe(self, topic: str, callback: Callback) -> None:
        with self._lock:
            cbs = self._callbacks.setdefault(topic, [])
            cbs.append(callback)
            if topic in self._subs:
                return

        def deliver(msg: Any) -> None:
            for cb in list(cbs):
                cb(msg.data)

        self._subs[topic] = self.node.create_subscription(self._msg_type(topic), topic, deliver, self._qos(topic))

    def subscribers(self, topic: str) -> int:
        return int(self._publisher(topic).get_subscription_count())

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self._executor.shutdown(timeout_sec=2)
            self.node.destroy_node()
        finally:
            if self._context.ok():
                self._rclpy.shutdown(context=self._context)
            self._thread.join(timeout=5)


__all__ = ["NETNS_FLAG", "RclpyTransport", "netns_available", "netns_command", "ros_environment"]
