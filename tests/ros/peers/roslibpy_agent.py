"""A scripted agent written against roslibpy (an independent rosbridge client), driving robosr's simulator.

Usage: python roslibpy_agent.py PORT COMMANDS.json — for each task: wait for /task_cmd, then for each command
publish /instruction and wait for /agent_trigger, then /agent_over; prints one JSON line per task with the last
graph seen.  Exit status 2 on timeout.
"""

import json
import sys
import threading
import time

import roslibpy

port = int(sys.argv[1])
with open(sys.argv[2], encoding="utf-8") as fh:
    script = json.load(fh)
ros = roslibpy.Ros(host="127.0.0.1", port=port)
ros.run(timeout=10)
task_ev, trig_ev = threading.Event(), threading.Event()
box: dict = {}


def on_task(m: dict) -> None:
    box["task"] = m["data"]
    task_ev.set()


def on_graph(m: dict) -> None:
    box["graph"] = json.loads(m["data"])


roslibpy.Topic(ros, "/task_cmd", "std_msgs/String").subscribe(on_task)
roslibpy.Topic(ros, "/scene_graph", "std_msgs/String").subscribe(on_graph)
roslibpy.Topic(ros, "/agent_trigger", "std_msgs/Bool").subscribe(lambda m: trig_ev.set())
instr = roslibpy.Topic(ros, "/instruction", "std_msgs/String")
over = roslibpy.Topic(ros, "/agent_over", "std_msgs/String")
instr.advertise()
over.advertise()
time.sleep(0.3)
for commands in script:
    if not task_ev.wait(10):
        print(json.dumps({"error": "no /task_cmd"}), flush=True)
        sys.exit(2)
    task_ev.clear()
    task = box["task"]
    for c in commands:
        trig_ev.clear()
        t0 = time.time() * 1000
        instr.publish(roslibpy.Message({"data": c}))
        if not trig_ev.wait(10):
            print(json.dumps({"error": f"no trigger after {c!r}"}), flush=True)
            sys.exit(2)
        deadline = time.time() + 5  # a graph stamped after the command
        while box["graph"]["timestamp"] < t0 - 50 and time.time() < deadline:
            time.sleep(0.01)
    final = box["graph"]
    over.publish(roslibpy.Message({"data": "done\n\nCurrent Scene Graph: Current scene graph: " + json.dumps(final)}))
    print(json.dumps({"task": task, "nodes": final["nodes"], "edges": final["edges"]}), flush=True)
time.sleep(0.3)
ros.terminate()
