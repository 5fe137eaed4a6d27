"""``robosr perceive frame|eval`` and ``robosr gsr render``: RGB-D perception and its evaluation."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

perceive_app = typer.Typer(help="RGB-D perception: frames to scene graphs, and evaluation against ground truth.",
                           no_args_is_help=True)


def register(app: typer.Typer) -> None:
    from robosr.cli.core import gsr_app

    app.add_typer(perceive_app, name="perceive")
    gsr_app.command("render")(gsr_render)


def _objects_json(objs: Any) -> list[dict[str, Any]]:
    return [{"name": o.name, "category": o.category, "colour": o.colour, "centre": list(o.centre),
             "half_extents": list(o.half), "yaw": o.yaw, "tilt": o.tilt, "state": o.state,
             "keypoints": {k: list(v) for k, v in o.keypoints}, "score": o.score, "pixels": o.pixels} for o in objs]


@perceive_app.command("frame")
def perceive_frame(
    depth: Annotated[Path, typer.Option("--depth", help="depth image: .npy (camera z) or 16-bit .png")],
    masks: Annotated[Path, typer.Option("--masks", help="instance-id PNG with a .json label sidecar")],
    camera: Annotated[Path, typer.Option("--camera", help="camera.json")],
    out: Annotated[Path, typer.Option("--out", "-o", help="graph.json to write (objects.json beside it)")],
    rgb: Annotated[Path | None, typer.Option("--rgb", help="RGB image (optional)")] = None,
    rules: Annotated[str, typer.Option("--rules", help="rule set: gsr | full")] = "gsr",
    stride: Annotated[int, typer.Option("--stride", help="pixel stride")] = 1,
) -> None:
    """Perceive one RGB-D frame: scene graph (GSR wire form) and per-object geometry (yaw, keypoints)."""
    import numpy as np

    from robosr.fsio import atomic_write_json
    from robosr.perception.camera import Camera
    from robosr.perception.frame import Frame, load_depth, load_masks
    from robosr.perception.pipeline import Perceiver
    from robosr.perception.rules import RULE_SETS
    from robosr.schema.wire import to_wire

    cam = Camera.load(camera)
    ids, labels = load_masks(masks)
    image = None
    if rgb is not None:
        from PIL import Image

        image = np.asarray(Image.open(rgb).convert("RGB"))
    frame = Frame(load_depth(depth, cam), ids, labels, image)
    p = Perceiver(rules=RULE_SETS.get(rules)().build(), stride=stride).perceive(frame, cam)
    nodes, edges = to_wire(p.graph)
    atomic_write_json(out, {"nodes": nodes, "edges": edges})
    atomic_write_json(out.with_name("objects.json"), {"objects": _objects_json(p.objects), "ms": p.ms})
    typer.echo(f"{len(p.objects)} objects, {len(edges)} edges in {p.ms:.1f} ms -> {out}")


def gsr_render(
    configs: Annotated[Path, typer.Argument(help="GSR-bench saved_configs.yaml")],
    number: Annotated[int, typer.Option("--number", "-n", help="config number to render")],
    out: Annotated[Path, typer.Option("--out", "-o", help="folder for rgb.png, depth.npy, masks.png, camera.json, "
                                                              "graph.json")],
    width: Annotated[int, typer.Option("--width")] = 640,
    height: Annotated[int, typer.Option("--height")] = 480,
    noise: Annotated[str, typer.Option("--noise", help="clean | moderate | heavy")] = "clean",
    seed: Annotated[int, typer.Option("--seed")] = 0,
) -> None:
    """Render one config at its poses: RGB, depth (camera z), instance masks (+ labels), camera and true graph."""
    import numpy as np
    from PIL import Image

    from robosr.errors import GsrFormatError
    from robosr.fsio import atomic_write_json
    from robosr.perception.camera import default_camera
    from robosr.perception.frame import save_masks
    from robosr.perception.gsr import config_objects
    from robosr.perception.rules import RULE_SETS
    from robosr.schema.wire import to_wire
    from robosr.sim.noise import apply_noise
    from robosr.sim.scene import build_scene, render_scene
    from robosr.tasks.gsr.configs import load_configs

    cfg = next((c for c in load_configs(configs) if c.number == number), None)
    if cfg is None:
        raise GsrFormatError(f"{configs}: no config number {number}")
    objs, notes = config_objects(cfg.raw)
    cam = default_camera(width, height)
    frame, _ = render_scene(build_scene(objs), cam)
    frame = apply_noise(frame, noise, seed)
    out.mkdir(parents=True, exist_ok=True)
    assert frame.rgb is not None
    Image.fromarray(frame.rgb).save(out / "rgb.png")
    np.save(out / "depth.npy", frame.depth)
    save_masks(out / "masks.png", frame.masks, frame.labels)
    cam.save(out / "camera.json")
    nodes, edges = to_wire(RULE_SETS.get("gsr")().build().graph(objs))
    atomic_write_json(out / "graph.json", {"nodes": nodes, "edges": edges})
    for n in notes:
        typer.echo(f"note: {n}", err=True)
    typer.echo(f"rendered config {number} ({len(objs)} objects, {width}x{height}, {noise}) -> {out}")


@perceive_app.command("eval")
def perceive_eval(
    out: Annotated[Path, typer.Option("--out", "-o", help="folder for summary.json and frames.jsonl")],
    configs: Annotated[Path | None, typer.Option("--configs", help="GSR-bench saved_configs.yaml")] = None,
    generate: Annotated[int | None, typer.Option("--generate", help="N generated tasks (plus walk states)")] = None,
    clutter: Annotated[int | None, typer.Option("--clutter", help="N clutter scenes (full rule set)")] = None,
    source: Annotated[str, typer.Option("--from", help="render | poses")] = "render",
    noise: Annotated[str, typer.Option("--noise", help="clean | moderate | heavy")] = "clean",
    workers: Annotated[int, typer.Option("--workers", help="processes")] = 1,
    walk: Annotated[int, typer.Option("--walk", help="reachable states per generated task beyond the initial")] = 2,
    seed: Annotated[int, typer.Option("--seed")] = 0,
    stride: Annotated[int, typer.Option("--stride", help="pixel stride of the perceiver")] = 1,
) -> None:
    """Render, perceive and score against the observable ground-truth graph; writes summary.json."""
    from robosr.errors import ConfigError
    from robosr.fsio import atomic_write_json
    from robosr.perception.metrics import Summary
    from robosr.sim.evaluate import Case, clutter_cases, config_cases, task_cases
    from robosr.sim.noise import noise_level

    if sum(x is not None for x in (configs, generate, clutter)) != 1:
        raise ConfigError("give exactly one of --configs FILE.yaml, --generate N, --clutter N")
    if source not in ("render", "poses"):
        raise ConfigError(f"--from must be render or poses, got {source!r}")
    noise_level(noise)
    if source == "poses" and noise != "clean":
        raise ConfigError(f"--noise {noise} needs rendered frames (--from render); --from poses applies the rules "
                          "to the true poses, where there is no sensor noise")
    cases: list[Case]
    if configs is not None:
        from robosr.tasks.gsr.configs import load_configs

        cases = list(config_cases([dict(c.raw) for c in load_configs(configs)]))
    elif generate is not None:
        from robosr.tasks.generate import generate_tasks

        per_cell = max(1, -(-generate // 9))
        cases = list(task_cases(generate_tasks(per_cell, seed)[:generate], walk=walk, seed=seed))
    else:
        cases = list(clutter_cases(int(clutter or 0), seed))
    out.mkdir(parents=True, exist_ok=True)
    frames = out / "frames.jsonl"
    frames.write_text("", encoding="utf-8")
    summary = Summary()
    from rich.progress import track

    jobs = [(c, source, noise, seed + k, stride) for k, c in enumerate(cases)]
    if workers > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(workers) as pool:
            results = list(track(pool.map(_run_case, jobs), total=len(jobs), description="perceive"))
    else:
        results = [_run_case(j) for j in track(jobs, description="perceive")]
    with frames.open("a", encoding="utf-8") as fh:
        for score, ms, rec in results:
            summary.add(score, ms)
            fh.write(json.dumps(rec) + "\n")
    doc = summary.to_json(source, noise)
    atomic_write_json(out / "summary.json", doc)
    atomic_write_json(out / "full_graph.json", {"full_graph_recall": summary.full_graph_recall()})
    typer.echo(json.dumps(doc, indent=2))
    typer.echo(f"full-graph recall {summary.full_graph_recall():.4f} (observable figures above)")


def _run_case(job: tuple[Any, str, str, int, int]) -> tuple[Any, float, dict[str, Any]]:
    from robosr.sim.evaluate import evaluate_case

    case, source, noise, seed, stride = job
    return evaluate_case(case, source=source, noise=noise, seed=seed, stride=stride)
