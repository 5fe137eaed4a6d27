"""The scene picture: a GSR wire graph laid out as nested frames, written as SVG.

Containers and drawers are frames holding their contents, whatever is ``(on)``
something sits above it, the cabinet holds its drawers top to bottom (high,
middle, low), open containers have no top edge and closed ones a lid bar.
Only the wire strings are needed, so the same picture is drawn for any
observation of an episode record.

``assets/scene.js`` is a line-for-line port of :func:`layout` and
:func:`scene_svg` (the browser draws episodes without Python); all geometry is
integer so both produce the same SVG text, and the browser test compares them.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

CH = 7  # px per label character (11 px monospace)
LABEL_H = 16
PAD = 6
GAP = 6
STACK_GAP = 2
LEAF_H = 22
LEAF_MIN_W = 40
CONT_MIN_W = 48
EMPTY_H = 14
ROOT_GAP = 24
MARGIN = 8

_NODE = re.compile(r"^([^()\s]+)(?:\(([a-z_]+)\))?$")
_EDGE = re.compile(r"^([^()\s]+)\(([a-z_]+)\)([^()\s]+)$")
_PART_ORDER = ("high", "top", "upper", "middle", "mid", "low", "bottom", "lower")
_COLOURS = {"red": "#f4a3a3", "yellow": "#f7e08a", "blue": "#9ec5f0", "green": "#a8dca8", "white": "#f7f7f7",
            "orange": "#f8c58c", "black": "#9a9a9a", "purple": "#cdb0e8", "pink": "#f6bfd6", "brown": "#cfae8c"}
_FILL = {"table": "#c8a878", "hand": "#fde9d9", "cabinet": "#dccfbb", "drawer": "#f1e9dc"}
_DEFAULT_FILL = "#e6e0d6"


@dataclass(slots=True)
class Box:
    """One drawn node: its frame (``x, y, w, h``) and the boxes drawn inside it or stacked on it."""

    id: str
    label: str
    kind: str  # table | hand | cabinet | drawer | container | item | missing
    state: str | None
    rel: str | None  # relation to the parent it is drawn in/on (None for roots and drawers)
    x: int = 0
    y: int = 0
    w: int = 0
    h: int = 0
    bw: int = 0  # block: the frame plus everything stacked on it
    bh: int = 0
    inside: list[Box] = field(default_factory=list)
    on: list[Box] = field(default_factory=list)


@dataclass(frozen=True, slots=True)
class Scene:
    roots: tuple[Box, ...]
    width: int
    height: int

    def boxes(self) -> list[Box]:
        """Every box, depth first (frame, then inside, then on)."""
        out: list[Box] = []

        def walk(b: Box) -> None:
            out.append(b)
            for c in b.inside:
                walk(c)
            for c in b.on:
                walk(c)

        for r in self.roots:
            walk(r)
        return out


def _part_rank(name: str, order: list[str]) -> tuple[int, int]:
    short = name.rsplit("/", 1)[1]
    for i, word in enumerate(_PART_ORDER):
        if short.endswith(word) or short.endswith("_" + word):
            return (i, order.index(name))
    return (len(_PART_ORDER), order.index(name))


def layout(nodes: Sequence[str], edges: Sequence[str]) -> Scene:
    """Position every node of a wire graph (unparseable strings are skipped, unknown parents drawn dashed)."""
    names: list[str] = []
    states: dict[str, str | None] = {}
    for s in nodes:
        m = _NODE.match(s)
        if m and m[1] not in states:
            names.append(m[1])
            states[m[1]] = m[2]
    parent: dict[str, tuple[str, str]] = {}
    for s in edges:
        m = _EDGE.match(s)
        if not m or m[2] == "part_of" or m[1] in parent or m[1] == m[3]:
            continue
        if m[3] not in states:
            names.append(m[3])
            states[m[3]] = None
        if m[1] not in states:
            names.append(m[1])
            states[m[1]] = None
        parent[m[1]] = (m[2], m[3])
    known = set(names)
    listed = {m[1] for m in (_NODE.match(s) for s in nodes) if m}
    parts: dict[str, list[str]] = {}
    for n in names:
        head = n.rsplit("/", 1)[0] if "/" in n else None
        if head is not None and head in known and n not in parent:
            parts.setdefault(head, []).append(n)
    part_of = {p for ps in parts.values() for p in ps}
    inside: dict[str, list[str]] = {}
    on: dict[str, list[str]] = {}
    for n in names:  # children in node order
        if n in parent:
            rel, p = parent[n]
            (inside if rel == "in" else on).setdefault(p, []).append(n)

    def kind(n: str) -> str:
        if n == "table":
            return "table"
        if n == "hand":
            return "hand"
        if n not in listed:
            return "missing"
        if n in parts:
            return "cabinet"
        if n in part_of:
            return "drawer"
        if states[n] is not None or n.endswith("box") or n in inside:
            return "container"
        return "item"

    placed: set[str] = set()

    def build(n: str, rel: str | None) -> Box:
        placed.add(n)
        short = n.rsplit("/", 1)[1] if n in part_of else n
        st = states[n]
        b = Box(n, short + (f" ({st})" if st else ""), kind(n), st, rel)
        b.inside = [build(c, None) for c in sorted(parts.get(n, []), key=lambda p: _part_rank(p, names))
                    if c not in placed]
        b.inside += [build(c, "in") for c in inside.get(n, []) if c not in placed]
        b.on = [build(c, parent[c][0]) for c in on.get(n, []) if c not in placed]
        _measure(b)
        return b

    roots: list[Box] = []
    order = (["table"] if "table" in known else []) + [n for n in names if n != "table"]
    for n in order:
        if n not in placed and n not in parent and n not in part_of:
            roots.append(build(n, None))
    for n in names:  # cycles: whatever is still unplaced becomes a root
        if n not in placed:
            roots.append(build(n, None))
    x, height = MARGIN, 0
    for r in roots:
        height = max(height, r.bh)
    for r in roots:
        _place(r, x, MARGIN + height - r.bh)
        x += r.bw + ROOT_GAP
    width = max(x - ROOT_GAP + MARGIN, 2 * MARGIN)
    return Scene(tuple(roots), width, height + 2 * MARGIN)


def _row(boxes: Iterable[Box]) -> tuple[int, int]:
    bs = list(boxes)
    if not bs:
        return 0, 0
    return sum(b.bw for b in bs) + GAP * (len(bs) - 1), max(b.bh for b in bs)


def _measure(b: Box) -> None:
    label_w = len(b.label) * CH + 2 * PAD
    drawers = [c for c in b.inside if c.rel is None]
    contents = [c for c in b.inside if c.rel is not None]
    col_w = max((c.bw for c in drawers), default=0)
    for c in drawers:  # the cabinet's drawers share one width
        c.w = c.bw = col_w
    col_h = sum(c.bh for c in drawers) + GAP * max(len(drawers) - 1, 0)
    row_w, row_h = _row(contents)
    if b.kind in ("cabinet", "drawer", "container", "hand") or b.inside:
        content_w = col_w + row_w + (GAP if drawers and contents else 0)
        content_h = max(col_h, row_h, EMPTY_H)
        b.w = max(label_w, content_w + 2 * PAD, CONT_MIN_W)
        b.h = LABEL_H + content_h + PAD
    else:
        b.w = max(label_w, LEAF_MIN_W)
        b.h = LEAF_H
    on_w, on_h = _row(b.on)
    if b.kind == "table":
        b.w = max(b.w, on_w + 2 * PAD)
    b.bw = max(b.w, on_w)
    b.bh = b.h + (on_h + STACK_GAP if b.on else 0)


def _place(b: Box, x: int, y: int) -> None:
    """Block at ``(x, y)``: the on-row on top, the frame below it, contents sitting on the frame's floor."""
    on_w, on_h = _row(b.on)
    b.x = x + (b.bw - b.w) // 2
    b.y = y + (on_h + STACK_GAP if b.on else 0)
    cx = x + (b.bw - on_w) // 2
    for c in b.on:
        _place(c, cx, y + on_h - c.bh)
        cx += c.bw + GAP
    drawers = [c for c in b.inside if c.rel is None]
    contents = [c for c in b.inside if c.rel is not None]
    cx, cy = b.x + PAD, b.y + LABEL_H
    for c in drawers:
        _place(c, cx, cy)
        cy += c.bh + GAP
    if drawers:
        cx += max(c.bw for c in drawers) + GAP
    floor = b.y + b.h - PAD
    for c in contents:
        _place(c, cx, floor - c.bh)
        cx += c.bw + GAP


def fill(b: Box) -> str:
    """Fill colour: by kind for furniture, else the first colour word in the name."""
    if b.kind in _FILL:
        return _FILL[b.kind]
    for word in b.id.split("_"):
        if word in _COLOURS:
            return _COLOURS[word]
    return _DEFAULT_FILL


def _esc(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")


def _svg_box(b: Box, changed: frozenset[str], out: list[str]) -> None:
    cls = "obj " + b.kind + (" changed" if b.id in changed else "") + (f" {b.state}" if b.state else "")
    rel = f' data-rel="{_esc(b.rel)}"' if b.rel else ""
    out.append(f'<g class="{cls}" data-id="{_esc(b.id)}"{rel}>')
    out.append(f"<title>{_esc(b.id)}{' (' + b.state + ')' if b.state else ''}"
               f"{' ' + b.rel if b.rel else ''}</title>")
    dash = ' stroke-dasharray="4 3"' if b.kind == "missing" or (b.rel not in (None, "in", "on")) else ""
    stroke = ' stroke="#e8590c" stroke-width="3"' if b.id in changed else ' stroke="#444" stroke-width="1"'
    if b.kind in ("container", "drawer") and b.state != "closed":  # open top: no lid line
        out.append(f'<rect x="{b.x}" y="{b.y}" width="{b.w}" height="{b.h}" fill="{fill(b)}" stroke="none"/>')
        out.append(f'<path d="M{b.x} {b.y}V{b.y + b.h}H{b.x + b.w}V{b.y}" fill="none"{stroke}{dash}/>')
    else:
        out.append(f'<rect x="{b.x}" y="{b.y}" width="{b.w}" height="{b.h}" rx="3" fill="{fill(b)}"{stroke}{dash}/>')
    if b.state == "closed":
        out.append(f'<rect x="{b.x}" y="{b.y}" width="{b.w}" height="4" fill="#555"/>')
    ty = b.y + 12 if b.kind not in ("item", "missing") or b.inside else b.y + b.h // 2 + 4
    out.append(f'<text x="{b.x + PAD}" y="{ty}">{_esc(b.label)}</text>')
    if b.inside:
        out.append('<g class="inside">')
        for c in b.inside:
            _svg_box(c, changed, out)
        out.append("</g>")
    if b.on:
        out.append('<g class="on">')
        for c in b.on:
            _svg_box(c, changed, out)
        out.append("</g>")
    out.append("</g>")


STYLE = "text{font:11px monospace;fill:#222}.obj>title{display:none}"


def scene_svg(nodes: Sequence[str], edges: Sequence[str], changed: Iterable[str] = ()) -> str:
    """A standalone SVG document of the scene; ``changed`` nodes get a thick orange outline."""
    scene = layout(nodes, edges)
    ch = frozenset(changed)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" class="scene" width="{scene.width}" height="{scene.height}" '
           f'viewBox="0 0 {scene.width} {scene.height}"><style>{STYLE}</style>']
    for r in scene.roots:
        _svg_box(r, ch, out)
    out.append("</svg>")
    return "".join(out)


def changed_nodes(prev_nodes: Sequence[str], prev_edges: Sequence[str], nodes: Sequence[str],
                  edges: Sequence[str]) -> set[str]:
    """Nodes whose state or location differs between two observations."""
    def loc(es: Sequence[str]) -> dict[str, str]:
        out: dict[str, str] = {}
        for s in es:
            m = _EDGE.match(s)
            if m and m[2] != "part_of" and m[1] not in out:
                out[m[1]] = f"{m[2]}|{m[3]}"
        return out

    def st(ns: Sequence[str]) -> dict[str, str | None]:
        return {m[1]: m[2] for m in (_NODE.match(s) for s in ns) if m}

    a, b = loc(prev_edges), loc(edges)
    sa, sb = st(prev_nodes), st(nodes)
    return ({k for k in set(a) | set(b) if a.get(k) != b.get(k)}
            | {k for k in set(sa) | set(sb) if sa.get(k) != sb.get(k)})
