"""``robosr view`` (HTML report of one or two runs) and ``robosr draw`` (scene picture as SVG/PNG)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer


def register(app: typer.Typer) -> None:
    app.command("view")(view)
    app.command("draw")(draw)


def view(
    runs: Annotated[list[Path], typer.Argument(help="one run folder, or two to compare side by side")],
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="HTML file (default RUN_DIR/report.html, or compare.html for two runs)")] = None,  # noqa: UP045
    serve: Annotated[bool, typer.Option("--serve", help="also serve the report on http://127.0.0.1:PORT until interrupted")] = False,
    port: Annotated[int, typer.Option("--port", help="port for --serve")] = 8765,
) -> None:
    """Write a self-contained HTML report (table, filters, step timelines with scene pictures)."""
    from robosr.errors import ConfigError
    from robosr.viewer import build_report

    if not 1 <= len(runs) <= 2:
        raise ConfigError(f"robosr view takes one run folder or two to compare, got {len(runs)}")
    if out is None:
        out = runs[0] / ("report.html" if len(runs) == 1 else f"compare-{runs[1].name or 'b'}.html")
    path = build_report(runs, out)
    typer.echo(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB); open it in a browser: file://{path.resolve()}")
    if serve:
        from robosr.viewer.serve import serve_file

        serve_file(path, port)


def draw(
    graph: Annotated[Optional[Path], typer.Argument(help="scene graph JSON (robosr or GSR wire form)")] = None,  # noqa: UP045
    out: Annotated[Path, typer.Option("--out", "-o", help="scene.svg or scene.png")] = Path("scene.svg"),
    configs: Annotated[Optional[Path], typer.Option("--configs", help="saved_configs.yaml: draw config --number N")] = None,  # noqa: UP045
    number: Annotated[Optional[int], typer.Option("--number", "-n", help="config number in --configs")] = None,  # noqa: UP045
    rgb: Annotated[Optional[Path], typer.Option("--rgb", help="camera image: overlay instance masks on it (PNG out)")] = None,  # noqa: UP045
    masks: Annotated[Optional[Path], typer.Option("--masks", help="with --rgb: instance-id PNG (+ .json labels)")] = None,  # noqa: UP045
) -> None:
    """Draw a scene graph as nested frames (containers hold contents, stacks, drawers in order).

    With --rgb and --masks: the perception output over the image instead (GRAPH.json optional: its
    relations are listed beside it).
    """
    from robosr.viewer.draw import load_scene, write_picture

    if rgb is not None or masks is not None:
        from robosr.viewer.overlay import overlay_args, write_overlay

        args = overlay_args(rgb, masks, out)
        edges = load_scene(graph, None, None)[1] if graph is not None else []
        typer.echo(f"wrote {write_overlay(edges=edges, **args)}")
        return
    nodes, edges = load_scene(graph, configs, number)
    if graph is not None:  # configs are validated as they load; a lone graph is drawn even when invalid, with a warning
        from robosr.schema.jsonio import load_any
        from robosr.schema.validate import validate

        report = validate(load_any(graph))
        if not report.ok:
            typer.echo(f"warning: {graph} is not a valid scene graph (drawn as written): "
                       + "; ".join(str(p) for p in report.problems[:5]), err=True)
    path = write_picture(nodes, edges, out)
    typer.echo(f"wrote {path}")
