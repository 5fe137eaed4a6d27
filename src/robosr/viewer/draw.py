"""``robosr draw``: the scene picture of a graph file or a GSR config, as SVG (pure Python) or PNG (matplotlib)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from robosr.errors import ConfigError
from robosr.viewer.scene import PAD, Box, fill, layout, scene_svg


def load_scene(graph: Path | None, configs: Path | None, number: int | None) -> tuple[list[str], list[str]]:
    """Wire ``(nodes, edges)`` of a graph JSON file, or of config ``number`` in a ``saved_configs.yaml``."""
    from robosr.schema.wire import to_wire

    if (graph is None) == (configs is None):
        raise ConfigError("give a GRAPH.json or --configs FILE.yaml --number N (one of them)")
    if graph is not None:
        from robosr.schema.jsonio import load_any

        return to_wire(load_any(graph))
    if number is None:
        raise ConfigError("--configs needs --number N (the config's number)")
    from robosr.tasks.gsr.configs import load_gsr_tasks

    assert configs is not None
    tasks = load_gsr_tasks(configs)
    for t in tasks:
        if t.number == number:
            return to_wire(t.graph)
    raise ConfigError(f"{configs} has no config number {number}; numbers: {sorted(t.number for t in tasks if t.number)[:20]}")


def write_picture(nodes: Sequence[str], edges: Sequence[str], out: Path) -> Path:
    from robosr.fsio import atomic_write_text

    suffix = out.suffix.lower()
    if suffix == ".svg":
        atomic_write_text(out, scene_svg(nodes, edges))
    elif suffix == ".png":
        write_png(nodes, edges, out)
    else:
        raise ConfigError(f"--out must end in .svg or .png, got {out.name!r}")
    return out


def write_png(nodes: Sequence[str], edges: Sequence[str], out: Path, *, dpi: int = 150) -> None:
    """The same layout drawn with matplotlib patches (1 layout px = 1/96 inch)."""
    try:
        import matplotlib
    except ModuleNotFoundError:
        raise ConfigError("PNG output needs matplotlib (pip install 'robosr[bench]'); .svg works without it") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    scene = layout(nodes, edges)
    fig = plt.figure(figsize=(scene.width / 96, scene.height / 96))
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, scene.width)
    ax.set_ylim(scene.height, 0)
    ax.axis("off")
    for b in scene.boxes():
        _draw_box(ax, b, Rectangle)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)


def _draw_box(ax: Any, b: Box, rect: Any) -> None:
    dashed = b.kind == "missing" or b.rel not in (None, "in", "on")
    style = "--" if dashed else "-"
    open_top = b.kind in ("container", "drawer") and b.state != "closed"
    ax.add_patch(rect((b.x, b.y), b.w, b.h, facecolor=fill(b), edgecolor="none" if open_top else "#444",
                      linewidth=0.8, linestyle=style))
    if open_top:
        ax.plot([b.x, b.x, b.x + b.w, b.x + b.w], [b.y, b.y + b.h, b.y + b.h, b.y], color="#444",
                linewidth=0.8, linestyle=style)
    if b.state == "closed":
        ax.add_patch(rect((b.x, b.y), b.w, 4, facecolor="#555", edgecolor="none"))
    framed = b.kind not in ("item", "missing") or bool(b.inside)
    ty = b.y + 12 if framed else b.y + b.h // 2 + 4
    ax.text(b.x + PAD, ty, b.label, fontsize=8.25, family="monospace", va="baseline")
