"""Paraphrases of GSR task instructions, for robustness studies of instruction-following agents.

The templates and synonyms here are deliberately *different* from the ones the
interpreter agent was developed against (the generator's own phrasings): other
verbs (gather, stash, stow, carry, spread), other nouns (crate, compartment,
block, cup) and other constructions ("so each drawer gets one colour", "one
per drawer").  Paraphrases are rendered from the task's official judge
reading, so they say exactly what the evaluator checks; a seed picks the
template, deterministically.
"""

from __future__ import annotations

import random
import re
from collections.abc import Iterable

from robosr.errors import InstructionError
from robosr.schema.graph import SceneGraph
from robosr.tasks.gsr.judge import JudgeKind
from robosr.tasks.task import Task

_KIND = {"cube": ("blocks", "cubes", "blocks"), "mug": ("cups", "mugs", "cups")}
_POSITION = {"low": ("bottom", "lowest"), "middle": ("middle", "centre"), "high": ("top", "uppermost")}
_ITEM = {"yellow_book": "yellow book", "orange_juice": "orange juice", "chocolate_pudding": "chocolate pudding"}

_MOVE_TEMPLATES = (
    "Gather up the {sel} and drop them inside the {tgt}.",
    "I'd like the {sel} stashed in the {tgt}, please.",
    "Could you carry all {sel} over to the {tgt}?",
    "Stow each of the {sel} within the {tgt}.",
    "Relocate the {sel} into the {tgt}, thanks.",
    "Grab all the {sel} and put them in the {tgt}.",
)
_COLOUR_BOX_TEMPLATES = (
    "Drop each cup and block into the crate of its own colour.",
    "Every cube and mug belongs in the box with the same colour as it.",
    "Sort the blocks and cups by colour into the boxes.",
    "Put each mug and each cube in the box whose colour matches.",
)
_DISTINCT_TEMPLATES = (
    "Spread the {a}, {b} and {c} across the drawers, one per drawer.",
    "Put {a}, {b} and {c} into separate compartments of the cabinet.",
    "Stash the {a}, the {b} and the {c} in different drawers.",
)
_PER_DRAWER_TEMPLATES = (
    "Sort the blocks and cups into the cabinet drawers so each drawer gets one colour.",
    "Organize every cube and mug by colour, using one drawer per colour.",
    "Group the cups and blocks by colour in the drawers of the cabinet.",
)

# Style "b": written after style "a" had been used to improve the interpreter, and never tuned
# against, so it stays a held-out measurement.
_STYLE_B = {
    "move": (
        "Would you mind moving the {sel} to the {tgt}?",
        "All {sel} should go into the {tgt}.",
        "The {tgt} is where the {sel} belong; put them there.",
        "Please get every last one of the {sel} into the {tgt}.",
        "Fill the {tgt} with the {sel}.",
    ),
    "colour_box": (
        "Return every mug and cube to the box that has its colour.",
        "Colour-match the cups and cubes with the boxes: each goes in the box of its colour.",
        "Put the red things in the red box, the yellow things in the yellow box and the blue things in the blue box.",
    ),
    "distinct": (
        "Give the {a}, the {b} and the {c} a drawer each.",
        "Each of the {a}, {b} and {c} gets its own drawer in the cabinet.",
        "Put the {a}, the {b} and the {c} away in the cabinet, no two in the same drawer.",
    ),
    "per_drawer": (
        "Use the three drawers to separate the cubes and mugs by colour.",
        "File the cups and cubes into the drawers colour by colour.",
        "Every drawer should end up with the cubes and mugs of just one colour.",
    ),
}
STYLES = ("a", "b")


def _target_words(graph: SceneGraph, target: str, rng: random.Random) -> str:
    node = graph.node(target)
    if target == "table":
        return "table"
    if node.category == "drawer":
        m = re.search(r"drawer_(low|middle|high)$", target)
        pos = rng.choice(_POSITION[m.group(1)]) if m else ""
        return f"{pos} {rng.choice(('drawer', 'shelf', 'compartment'))} of the cabinet".strip()
    colour = node.colours[0] if node.colours else ""
    if node.category == "lid_box":
        return f"{colour} {rng.choice(('lidded box', 'box with a lid', 'lidded crate'))}".strip()
    if node.category == "box":
        return f"{colour} {rng.choice(('crate', 'container', 'bin'))}".strip()
    return target.replace("_", " ")


def _selection_words(task: Task, rng: random.Random) -> str:
    assert task.judge is not None
    graph = task.graph
    objs = set(task.judge.objects)
    if not objs:
        raise InstructionError(f"task {task.id!r} selects no objects; there is nothing to paraphrase")
    families = {graph.node(o).attr("family") for o in objs}
    cats = {graph.node(o).category for o in objs}
    if len(families) == 1:
        fam = next(iter(families)) or ""
        m = re.fullmatch(r"([a-z]+)_(cube|mug)", fam)
        if m and objs == {n.id for n in graph.nodes if n.attr("family") == fam}:
            return f"{m.group(1)} {rng.choice(_KIND[m.group(2)])}"
    if len(cats) == 1 and next(iter(cats)) in _KIND:
        cat = next(iter(cats))
        if objs == {n.id for n in graph.nodes if n.category == cat}:
            return rng.choice(_KIND[cat])
    if task.judge.selection.startswith("every object initially on table"):
        return "things sitting on the table"
    names = [_ITEM.get(o, o.replace("_", " ")) for o in task.judge.objects]
    return ", ".join(names[:-1]) + " and " + names[-1] if len(names) > 1 else names[0]


def paraphrase(task: Task, seed: int = 0, style: str = "a") -> str:
    """An instruction that means what ``task``'s judge checks, in wording of its own (``style`` a or b)."""
    if task.judge is None:
        raise InstructionError(f"task {task.id!r} has no official judge reading to paraphrase")
    if style not in STYLES:
        raise InstructionError(f"unknown paraphrase style {style!r}; styles: {list(STYLES)}")
    rng = random.Random(f"robosr.paraphrase:{seed}:{style}:{task.id}")
    spec = task.judge
    b = _STYLE_B if style == "b" else None
    if spec.kind is JudgeKind.MOVE_ALL:
        assert spec.target is not None
        templates = b["move"] if b else _MOVE_TEMPLATES
        return rng.choice(templates).format(sel=_selection_words(task, rng),
                                            tgt=_target_words(task.graph, spec.target, rng))
    if spec.kind is JudgeKind.COLOUR_BOX:
        return rng.choice(b["colour_box"] if b else _COLOUR_BOX_TEMPLATES)
    if spec.kind is JudgeKind.DISTINCT_DRAWER:
        if len(spec.objects) != 3:
            raise InstructionError(f"task {task.id!r}: distinct-drawer paraphrases need 3 items, got "
                                   f"{len(spec.objects)}")
        x, y, z = (_ITEM.get(o, o.replace("_", " ")) for o in spec.objects)
        return rng.choice(b["distinct"] if b else _DISTINCT_TEMPLATES).format(a=x, b=y, c=z)
    return rng.choice(b["per_drawer"] if b else _PER_DRAWER_TEMPLATES)


def paraphrase_map(tasks: Iterable[Task], seed: int = 0, style: str = "a") -> dict[int, str]:
    """Config number -> paraphrase (the ``--instructions`` file format of ``bench gsr``)."""
    out: dict[int, str] = {}
    for t in tasks:
        if t.number is None:
            raise InstructionError(f"task {t.id!r} has no config number")
        out[t.number] = paraphrase(t, seed, style)
    return out
