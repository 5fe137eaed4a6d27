"""Perception figures (issue 11): speed per frame on one core, accuracy clean / moderate, clutter, closed loop.

* **speed**: a 640 x 480 frame of 20 objects (boxes, a lid box, the cabinet, cubes, mugs, assets; laid
  out by ``robosr.sim.layout``), rendered once; ms per frame of back-projection + cleaning + fits +
  tracking + rules for the ``gsr`` rule set (stride 1 and 2) and the ``full`` set (best of ``--repeat``);
* **accuracy**: ``robosr perceive eval`` figures on the 9 sample configs and on generated tasks
  (initial + reachable states), clean, moderate and heavy (stride 2: clean and moderate), observable
  graph (full-graph recall beside it);
* **clutter**: per-relation F1 of ``adjacent``, ``tilted_against``, ``partially_occluded`` on the
  development scenes (``--clutter-seed``, default 0) and on fresh ones (``--fresh-seed``, default 3:
  scenes never looked at while the rules and fits were developed);
* **closed loop** (``--loop``): the ``interpreter`` agent on the sample configs (feedback and reference
  modes; at most 14 commands; ``SymbolicEnvironment`` under the ``gsr`` profile), its Task Progress
  (official judge, final true state) with symbolic
  observations vs through ``PerceivedEnvironment`` at ``moderate`` and ``heavy`` noise, starting from
  the given initial graph and from perception alone.

Prints a table, then one JSON line ``{"bench": "perception", ...}``.  Options: ``--repeat N``,
``--generate N`` (tasks, default 9), ``--clutter N`` (default 10), ``--fresh N`` (default 20),
``--loop``, ``--quick``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse
import json
import time
from typing import Any

from robosr.perception.camera import default_camera
from robosr.perception.metrics import Summary
from robosr.perception.pipeline import Perceiver
from robosr.perception.rules import RULE_SETS
from robosr.schema.wire import from_wire
from robosr.sim.evaluate import clutter_cases, config_cases, evaluate_case, task_cases
from robosr.sim.layout import layout
from robosr.sim.scene import build_scene, render_scene


def twenty_objects() -> Any:
    nodes = ["table", "red_box", "blue_box", "yellow_lid_box(open)", "short_cabinet",
             "short_cabinet/drawer_low(closed)", "short_cabinet/drawer_middle(open)", "short_cabinet/drawer_high(closed)"]
    edges = ["red_box(on)table", "blue_box(on)table", "yellow_lid_box(on)table", "short_cabinet(on)table"]
    for k in range(1, 5):
        nodes += [f"red_cube{k}", f"blue_cube{k}"]
        edges += [f"red_cube{k}(on)table", f"blue_cube{k}({'in' if k < 3 else 'on'}){'red_box' if k < 3 else 'table'}"]
    for k in range(1, 4):
        nodes += [f"yellow_mug{k}", f"red_mug{k}"]
        edges += [f"yellow_mug{k}(on)table", f"red_mug{k}(in)yellow_lid_box" if k == 1 else f"red_mug{k}(on)table"]
    nodes += ["milk", "popcorn"]
    edges += ["milk(on)table", "popcorn(in)short_cabinet/drawer_middle"]
    return from_wire(nodes, edges)


def speed(repeat: int) -> dict[str, float]:
    graph = twenty_objects()
    objs = layout(graph).objects()
    assert len(objs) == 20, len(objs)
    cam = default_camera()
    t0 = time.perf_counter()
    frame, _ = render_scene(build_scene(objs), cam)
    render_ms = (time.perf_counter() - t0) * 1e3
    out = {"render_ms": render_ms, "objects": len(objs), "instances": len(frame.labels)}
    for key, rules, stride in (("gsr_stride1_ms", "gsr", 1), ("gsr_stride2_ms", "gsr", 2), ("full_ms", "full", 1)):
        best = best_cpu = float("inf")
        for _ in range(repeat):
            p = Perceiver(rules=RULE_SETS.get(rules)().build(), stride=stride)
            t, c = time.perf_counter(), time.process_time()
            p.perceive(frame, cam)
            best = min(best, (time.perf_counter() - t) * 1e3)
            best_cpu = min(best_cpu, (time.process_time() - c) * 1e3)
        out[key] = best
        out[key.replace("_ms", "_cpu_ms")] = best_cpu  # process CPU time: what a loaded machine cannot inflate much
    return out


def accuracy(cases: list[Any], noise: str, stride: int = 1) -> dict[str, Any]:
    s = Summary()
    for k, c in enumerate(cases):
        score, ms, _ = evaluate_case(c, noise=noise, seed=k, stride=stride)
        s.add(score, ms)
    doc = s.to_json("render", noise)
    doc["full_graph_recall"] = s.full_graph_recall()
    return doc


def closed_loop(noise: str, initial: str = "given", max_steps: int = 14, profile: str = "gsr") -> dict[str, float]:
    from robosr.agents.base import Observation
    from robosr.agents.interpreter import InterpreterAgent
    from robosr.bench.env import Outcome
    from robosr.bench.symbolic import SymbolicEnvironment
    from robosr.sim.env import PerceivedEnvironment
    from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
    from robosr.tasks.scoring import score_final
    from robosr.world.commands import extract_command

    result: dict[str, float] = {}
    tasks = load_gsr_tasks(sample_configs_path())
    for label, make in (("symbolic", lambda: SymbolicEnvironment(profile)), ("perceived", lambda: PerceivedEnvironment(
            SymbolicEnvironment(profile), noise=noise, initial=initial))):
        for mode in ("feedback", "reference"):
            progress = []
            for task in tasks:
                env: Any = make()
                inner = env.inner if isinstance(env, PerceivedEnvironment) else env
                graph = env.reset(task)
                agent = InterpreterAgent()
                agent.reset(task.instruction, graph)
                prev, ok, fb, history = None, None, None, []
                for step in range(max_steps):
                    reply = agent.act(Observation(task.id, task.instruction, graph, step, mode, prev, ok, fb,
                                                  tuple(history), profile=profile))
                    cmd = extract_command(reply)
                    if cmd is None:
                        break
                    out = env.step(cmd)
                    graph, prev, ok = out.graph, cmd, out.status is Outcome.EXECUTED
                    fb = out.message if not ok else None
                    if out.status.accepted:
                        history.append(cmd)
                    elif mode == "reference" and out.status is Outcome.REFUSED:
                        break  # the reference protocol ends at a refused command
                progress.append(score_final(task, inner.observe()).official.progress)
            result[f"{label}_{mode}_tp"] = sum(progress) / len(progress)
    return result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--generate", type=int, default=9)
    ap.add_argument("--clutter", type=int, default=10)
    ap.add_argument("--clutter-seed", type=int, default=0)
    ap.add_argument("--fresh", type=int, default=20)
    ap.add_argument("--fresh-seed", type=int, default=3)
    ap.add_argument("--loop", action="store_true")
    ap.add_argument("--quick", action="store_true", help="speed only")
    args = ap.parse_args()
    report: dict[str, Any] = {"bench": "perception", "speed": speed(args.repeat)}
    sp = report["speed"]
    print(f"640x480, {sp['objects']} objects: gsr {sp['gsr_stride1_ms']:.1f} ms (stride 2: {sp['gsr_stride2_ms']:.1f} ms),"
          f" full {sp['full_ms']:.1f} ms per frame (render {sp['render_ms']:.0f} ms); CPU time: gsr "
          f"{sp['gsr_stride1_cpu_ms']:.1f} ms (stride 2: {sp['gsr_stride2_cpu_ms']:.1f}), full {sp['full_cpu_ms']:.1f} ms;"
          f" load average {os.getloadavg()[0]:.1f}")
    if not args.quick:
        import yaml

        from robosr.tasks.generate import generate_tasks
        from robosr.tasks.gsr.configs import sample_configs_path

        raw = yaml.safe_load(sample_configs_path().read_text(encoding="utf-8"))["configs"]
        per_cell = max(1, -(-args.generate // 9))
        sets = {"sample": list(config_cases(raw)),
                "generated": list(task_cases(generate_tasks(per_cell, 0)[: args.generate], walk=2))}
        for name, cases in sets.items():
            for noise, stride in (("clean", 1), ("moderate", 1), ("heavy", 1), ("clean", 2), ("moderate", 2)):
                a = accuracy(cases, noise, stride)
                report[f"{name}_{noise}" + ("" if stride == 1 else f"_stride{stride}")] = a
                print(f"{name:9s} {noise:8s} stride {stride} frames {a['frames']:3d}  exact {a['exact_graph_rate']:.3f}  "
                      f"P/R/F1 {a['edge_precision']:.3f}/{a['edge_recall']:.3f}/{a['edge_f1']:.3f}  states "
                      f"{a['state_accuracy']:.3f}  full recall {a['full_graph_recall']:.3f}  {a['ms_per_frame']:.0f} ms")
        for label, seed, n in (("dev", args.clutter_seed, args.clutter), ("fresh", args.fresh_seed, args.fresh)):
            for noise in ("clean", "moderate", "heavy"):
                a = accuracy(list(clutter_cases(n, seed)), noise)
                report[f"clutter_{label}_{noise}"] = a
                rel = {r: round(a["per_relation"].get(r, {}).get("f1", 0.0), 3)
                       for r in ("adjacent", "tilted_against", "partially_occluded")}
                print(f"clutter {label:5s} seed {seed} {noise:8s} frames {a['frames']:3d}  F1 {a['edge_f1']:.3f}  {rel}")
    if args.loop:
        for noise in ("moderate", "heavy"):
            for initial in ("given", "perceived"):
                report[f"closed_loop_{noise}_{initial}"] = r = closed_loop(noise, initial)
                print(f"closed loop (interpreter, 9 sample configs, {noise} noise, initial={initial}):", r)
    print(json.dumps(report))


if __name__ == "__main__":
    main()
