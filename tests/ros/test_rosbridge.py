"""robosr's rosbridge v2 server and client, against each other and against independent peers
(roslibpy in a subprocess; roslib@1.3.0, the browser simulator's library, under Node)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest

from robosr.agents.base import build_agent
from robosr.bench.runner import run_episode
from robosr.errors import TransportError
from robosr.ros import protocol as P
from robosr.ros.agent_node import AgentNode
from robosr.ros.rosbridge import RosbridgeClient, RosbridgeServer, open_rosbridge
from robosr.ros.sim import SimNode, SimStatus
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from tests.ros.helpers import QUICK_AGENT, QUICK_SIM, key

pytestmark = [pytest.mark.ros, pytest.mark.timeout(60)]
PEERS = Path(__file__).parent / "peers"
ROOT = Path(__file__).resolve().parents[2]


def _wait(pred: Any, timeout: float = 5.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.01)
    return False


def test_server_and_client_exchange_messages_both_ways() -> None:
    server = RosbridgeServer("127.0.0.1", 0)
    client = RosbridgeClient(server.url)
    try:
        at_server: list[Any] = []
        at_client: list[Any] = []
        server.subscribe(P.INSTRUCTION, at_server.append)
        client.subscribe(P.AGENT_TRIGGER, at_client.append)
        assert _wait(lambda: server.subscribers(P.AGENT_TRIGGER) == 1)
        assert client.subscribers(P.AGENT_TRIGGER) == 1  # /rosapi/subscribers over the bridge
        client.publish(P.INSTRUCTION, "move a in b")
        server.publish(P.AGENT_TRIGGER, True)
        assert _wait(lambda: at_server == ["move a in b"] and at_client == [True])
    finally:
        client.close()
        server.close()


def test_bad_frames_get_a_status_and_the_connection_survives() -> None:
    from websockets.sync.client import connect

    server = RosbridgeServer("127.0.0.1", 0)
    try:
        with connect(server.url) as ws:
            for frame in ("not json", "[1]", json.dumps({"op": "publish", "topic": P.INSTRUCTION, "msg": 3}),
                          json.dumps({"op": "advertise", "topic": P.AGENT_TRIGGER, "type": "std_msgs/String"}),
                          json.dumps({"op": "fly"})):
                ws.send(frame)
                reply = json.loads(ws.recv(timeout=5))
                assert reply["op"] == "status" and reply["level"] in ("error", "warning"), reply
            ws.send(json.dumps({"op": "advertise", "topic": "/camera", "type": "sensor_msgs/msg/Image"}))
            ws.send(json.dumps({"op": "call_service", "id": "c1", "service": "/rosapi/topics"}))
            reply = json.loads(ws.recv(timeout=5))
            assert reply["op"] == "service_response" and reply["id"] == "c1" and reply["result"] is True
            assert "/camera" in reply["values"]["topics"]  # other topics are brokered as they are
    finally:
        server.close()


def test_client_sees_a_lost_server_and_auto_mode_picks_a_role() -> None:
    server = RosbridgeServer("127.0.0.1", 0)
    client = open_rosbridge(server.url, "auto")
    assert isinstance(client, RosbridgeClient)
    server.close()
    assert _wait(lambda: client.failure is not None)
    with pytest.raises(TransportError, match="down"):
        client.publish(P.INSTRUCTION, "x")
    client.close()
    with pytest.raises(TransportError, match="cannot connect"):
        RosbridgeClient(server.url, connect_timeout=0.5)
    again = open_rosbridge(server.url, "auto", connect_timeout=2)  # nobody there now: it serves
    assert isinstance(again, RosbridgeServer)
    again.close()


def test_roslibpy_agent_drives_the_robosr_simulator(tmp_path: Path) -> None:
    pytest.importorskip("roslibpy")
    tasks = load_gsr_tasks(sample_configs_path())[:3]
    planner = build_agent("planner")
    ref = [run_episode(t, planner) for t in tasks]
    script = tmp_path / "commands.json"
    script.write_text(json.dumps([[s.command for s in r.steps if s.command] for r in ref]))
    server = RosbridgeServer("127.0.0.1", 0)
    sim = SimNode(server, tasks, timing=QUICK_SIM)
    logs: list[Any] = []
    thread = threading.Thread(target=lambda: logs.extend(sim.run()), daemon=True)
    thread.start()
    try:
        out = subprocess.run([sys.executable, str(PEERS / "roslibpy_agent.py"), str(server.port), str(script)],
                             capture_output=True, text=True, timeout=45)
    finally:
        sim.stop()
        thread.join(10)
        server.close()
    assert out.returncode == 0, out.stdout + out.stderr
    lines = [json.loads(ln) for ln in out.stdout.splitlines() if ln.startswith("{")]
    assert [ln["task"] for ln in lines] == [P.task_cmd_text(t.number, t.instruction) for t in tasks]
    for ln, r in zip(lines, ref, strict=True):
        assert (tuple(ln["nodes"]), tuple(ln["edges"])) == (r.final_nodes, r.final_edges)
    assert [s.status for s in logs] == [SimStatus.OVER] * 3


def _roslib_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if shutil.which("node") is None or shutil.which("npm") is None:
        pytest.skip("node/npm are not installed (apt-get install nodejs npm)")
    for cand in (os.environ.get("ROBOSR_ROSLIB_DIR"), str(ROOT / ".ci" / "node")):
        if cand and (Path(cand) / "node_modules" / "roslib" / "package.json").exists():
            return Path(cand)
    d = tmp_path_factory.mktemp("roslib")
    r = subprocess.run(["npm", "install", "--no-audit", "--no-fund", "--silent", "--prefix", str(d), "roslib@1.3.0"],
                       capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        pytest.skip(f"npm install roslib@1.3.0 failed (offline?): {r.stderr.strip()[:200]}")
    return d


def test_roslibjs_simulator_drives_a_robosr_agent_node(tmp_path: Path, tmp_path_factory: pytest.TempPathFactory) -> None:
    """GSR-bench's deployment: the browser simulator (roslib@1.3.0) connects to robosr's bridge at ws://…:9090."""
    modules = _roslib_dir(tmp_path_factory)
    task = load_gsr_tasks(sample_configs_path())[1]
    ref = run_episode(task, build_agent("planner"))
    steps = [s for s in ref.steps if s.command]
    after = [(s.nodes, s.edges) for s in ref.steps[1:]] + [(ref.final_nodes, ref.final_edges)]
    script = {"task_cmd": P.task_cmd_text(task.number, task.instruction),
              "initial": {"nodes": list(ref.steps[0].nodes), "edges": list(ref.steps[0].edges)},
              "steps": [{"command": s.command, "nodes": list(n), "edges": list(e)} for s, (n, e) in zip(steps, after)]}
    path = tmp_path / "script.json"
    path.write_text(json.dumps(script))
    server = RosbridgeServer("127.0.0.1", 0)
    node = AgentNode(server, build_agent("planner"), tasks=[task], timing=QUICK_AGENT)
    env = dict(os.environ, NODE_PATH=str(modules / "node_modules"))
    js = subprocess.Popen(["node", str(PEERS / "roslib_sim.js"), server.url, str(path)], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True, env=env)
    try:
        recs = node.run(episodes=1)
        stdout, stderr = js.communicate(timeout=20)
    finally:
        if js.poll() is None:
            js.kill()
        server.close()
    assert js.returncode == 0, stdout + stderr
    report = json.loads(stdout.strip().splitlines()[-1])
    assert report["received"] == [s.command for s in steps] and report["mismatch"] is None
    assert P.parse_agent_over(report["over"])[1] == P.WireGraph(P.parse_agent_over(report["over"])[1].timestamp,  # type: ignore[union-attr]
                                                                ref.final_nodes, ref.final_edges)
    assert key(recs[0]) == key(ref)
