"""Words for objects: how instructions may refer to scene nodes.

Shared by the GSR evaluator's instruction reader and the interpreter agent so
both agree on what "the middle drawer" or "the blue box" names.
"""

from __future__ import annotations

import re

from robosr.schema.graph import SceneGraph
from robosr.schema.vocab import COLOURS

COLOUR_WORDS: dict[str, str] = {c: c for c in COLOURS} | {
    "colour": "", "black": "black", "colored": "", "coloured": "",
}
COLOUR_WORDS = {k: v for k, v in COLOUR_WORDS.items() if v}

KIND_WORDS: dict[str, str] = {
    "cube": "cube", "cubes": "cube", "block": "cube", "blocks": "cube",
    "mug": "mug", "mugs": "mug", "cup": "mug", "cups": "mug",
    "box": "box", "boxes": "box", "bin": "box", "bins": "box", "crate": "box", "crates": "box",
    "drawer": "drawer", "drawers": "drawer",
    "book": "book", "books": "book", "bowl": "bowl", "bowls": "bowl", "plate": "plate", "plates": "plate",
}

_DRAWER_SYNONYMS = {
    "low": ("low", "lower", "bottom", "lowest", "first"),
    "middle": ("middle", "mid", "center", "centre", "second"),
    "high": ("high", "higher", "top", "upper", "highest", "third"),
}


def normalise(text: str) -> str:
    """Lower-case, dashes and punctuation to spaces, underscores kept inside names."""
    s = text.lower().replace("—", " - ").replace("–", " - ")
    s = re.sub(r"[^a-z0-9_/\s-]", " ", s)
    s = re.sub(r"(?<!\w)-|-(?!\w)", " ", s)
    return re.sub(r"\s+", " ", s).strip()


def node_aliases(graph: SceneGraph) -> dict[str, str]:
    """Phrase -> node id for every way an instruction may name a node (unambiguous phrases only)."""
    cands: dict[str, set[str]] = {}

    def add(phrase: str, node_id: str) -> None:
        cands.setdefault(normalise(phrase), set()).add(node_id)

    by_category: dict[str, list[str]] = {}
    for n in graph.nodes:
        add(n.id, n.id)
        add(n.id.replace("_", " "), n.id)
        by_category.setdefault(n.category, []).append(n.id)
        if "/" in n.id:
            _parent, part = n.id.rsplit("/", 1)
            add(part, n.id)
            add(part.replace("_", " "), n.id)
            m = re.match(r"drawer_(\w+)$", part)
            if m and m.group(1) in _DRAWER_SYNONYMS:
                for syn in _DRAWER_SYNONYMS[m.group(1)]:
                    for form in (f"{syn} drawer", f"{syn} layer", f"{syn} level", f"drawer {syn}",
                                 f"{syn} drawer of the cabinet", f"{syn} shelf"):
                        add(form, n.id)
        if n.category in ("box", "lid_box") and n.colours:
            c = n.colours[0]
            # "blue box" means blue_box when there is one, not an ambiguous phrase
            if n.category == "box" or graph.get(f"{c}_box") is None:
                add(f"{c} box", n.id)
                add(f"{c} bin", n.id)
                add(f"{c} container", n.id)
            if n.category == "lid_box":
                add(f"{c} lid box", n.id)
                add(f"{c} box with lid", n.id)
                add(f"{c} box with a lid", n.id)
                add(f"{c} lidded box", n.id)
        if n.category == "cabinet":
            add("cabinet", n.id)
    for cat, ids in by_category.items():
        if len(ids) == 1 and cat not in ("cube", "mug", "item"):
            add(cat, ids[0])
            add(cat.replace("_", " "), ids[0])
    return {p: next(iter(ids)) for p, ids in cands.items() if len(ids) == 1}


def find_mentions(text: str, aliases: dict[str, str]) -> list[tuple[int, int, str]]:
    """Non-overlapping ``(start, end, node_id)`` spans of ``text`` (normalised), longest first."""
    s = normalise(text)
    spans: list[tuple[int, int, str]] = []
    taken = [False] * (len(s) + 1)
    for phrase in sorted(aliases, key=len, reverse=True):
        for m in re.finditer(rf"(?<![\w/]){re.escape(phrase)}s?(?![\w/])", s):
            if any(taken[m.start():m.end()]):
                continue
            for k in range(m.start(), m.end()):
                taken[k] = True
            spans.append((m.start(), m.end(), aliases[phrase]))
    return sorted(spans)
