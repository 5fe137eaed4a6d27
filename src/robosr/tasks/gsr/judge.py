"""GSR-bench's official judges (FORMAT.md §5), reproduced exactly, and the evaluator's goal.

:func:`read_instruction` classifies a ``task_query`` the way the official judge
does (move-all, colour-box, distinct-drawer, colour-per-drawer) and resolves
its selection on the initial scene.  :func:`official_score` scores a final
scene graph with the official rules, flaws included (``(on)`` the target
counts as in it; colour is not checked per drawer; an empty selection is a
success).  :func:`evaluator_goal` gives the precise goal that the strict
scorer checks and the planner solves.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from robosr.errors import InstructionError, SchemaError
from robosr.schema.graph import SceneGraph
from robosr.schema.jsonio import _check_keys
from robosr.tasks.lexicon import COLOUR_WORDS, KIND_WORDS, find_mentions, node_aliases, normalise
from robosr.world.goals import Assignment, Goal, Located, NotLocated, Selector

CONTAINER_CATEGORIES = ("box", "lid_box", "drawer", "cabinet")
_GSR_CM = re.compile(r"^(?P<c>[a-z]+)_(?:cube|mug)\d+$")
_PREPS = {"into": "in", "in": "in", "inside": "in", "onto": "on", "on": "on", "upon": "on", "to": "to"}
_ITEM_WORDS = ("item", "items", "object", "objects", "thing", "things", "everything")


class JudgeKind(StrEnum):
    MOVE_ALL = "move_all"
    COLOUR_BOX = "colour_box"
    DISTINCT_DRAWER = "distinct_drawer"
    COLOUR_PER_DRAWER = "colour_per_drawer"


@dataclass(frozen=True, slots=True)
class JudgeSpec:
    """What the official judge checks, resolved on the initial scene."""

    kind: JudgeKind
    objects: tuple[str, ...]  # selected / named / colour-sorted objects
    target: str | None = None  # move-all destination
    relation: str = "in"  # as instructed: in | on
    drawers: tuple[str, ...] = ()
    selection: str = ""  # how the objects were selected, for reports
    # "all items on table": the official judge rebuilds the selection from the *final* scene (J1)
    from_final: bool = False

    def to_json(self) -> dict[str, Any]:
        return {"kind": self.kind.value, "objects": list(self.objects), "target": self.target,
                "relation": self.relation, "drawers": list(self.drawers), "selection": self.selection,
                "from_final": self.from_final}

    @classmethod
    def from_json(cls, doc: Any, path: str = "$") -> JudgeSpec:
        d = _check_keys(doc, path, {"kind", "objects", "target", "relation", "drawers", "selection"},
                        optional={"from_final"})
        try:
            kind = JudgeKind(d["kind"])
        except ValueError:
            raise SchemaError(f"unknown judge kind {d['kind']!r}; expected one of {[k.value for k in JudgeKind]}",
                              path=f"{path}.kind") from None
        from_final = d.get("from_final", False)
        if not isinstance(from_final, bool):
            raise SchemaError(f"expected true or false, got {from_final!r}", path=f"{path}.from_final")
        return cls(kind, tuple(d["objects"]), d["target"], d["relation"], tuple(d["drawers"]), d["selection"],
                   from_final)


@dataclass(frozen=True, slots=True)
class Score:
    """A judge's verdict; ``progress`` is ``None`` where the judge's ratio is undefined (0 of 0)."""

    progress: float | None
    success: bool
    detail: str = ""


# -- reading the instruction ---------------------------------------------------------
def _drawers(graph: SceneGraph) -> tuple[str, ...]:
    return tuple(n.id for n in graph.nodes if n.category == "drawer")


def _gsr_cubes_mugs(graph: SceneGraph) -> tuple[str, ...]:
    return tuple(n.id for n in graph.nodes if _GSR_CM.match(n.id))


def _colour_of(name: str) -> str:
    m = _GSR_CM.match(name)
    return m["c"] if m else ""


def read_instruction(text: str, graph: SceneGraph) -> JudgeSpec:
    """Classify ``text`` like the official judge; raises :class:`InstructionError` if it cannot."""
    s = normalise(text)
    words = set(re.split(r"[\s_]+", s))
    has_colour_word = bool(words & {"color", "colour", "colors", "colours", "colored", "coloured"})
    drawers = _drawers(graph)
    if words & {"drawer", "drawers", "drawer_low", "drawer_middle", "drawer_high"} or "drawer" in s:
        if has_colour_word and words & {"per", "each", "one", "by"}:
            objs = _gsr_cubes_mugs(graph)
            return JudgeSpec(JudgeKind.COLOUR_PER_DRAWER, objs, None, "in", drawers, "cubes and mugs by colour")
        if words & {"different", "separate", "distinct", "each", "individual"}:
            aliases = node_aliases(graph)
            items = []
            for _, _, nid in find_mentions(s, aliases):
                node = graph.node(nid)
                if node.category not in CONTAINER_CATEGORIES and node.affordances.movable and nid not in items:
                    items.append(nid)
            if not items:
                # "put each mug into drawer_low" names one destination: a move-all task after all
                try:
                    return _read_move_all(text, s, graph)
                except InstructionError:
                    raise InstructionError(f"instruction {text!r} names no items to spread over the drawers") from None
            return JudgeSpec(JudgeKind.DISTINCT_DRAWER, tuple(items), None, "in", drawers, "named items")
    if words & {"corresponding", "matching", "respective"} or (has_colour_word and words & {"boxes", "box"}):
        objs = tuple(n for n in _gsr_cubes_mugs(graph) if graph.get(f"{_colour_of(n)}_box") is not None)
        return JudgeSpec(JudgeKind.COLOUR_BOX, objs, None, "in", (), "cubes and mugs into same-colour boxes")
    return _read_move_all(text, s, graph)


def _read_move_all(text: str, s: str, graph: SceneGraph) -> JudgeSpec:
    aliases = node_aliases(graph)
    mentions = find_mentions(s, aliases)
    target = prep = None
    cut = len(s)
    for start, _end, nid in reversed(mentions):
        before = s[:start].split()
        while before and before[-1] in ("the", "a", "an", "of"):
            before.pop()
        if before and before[-1] in _PREPS and graph.node(nid).category not in ("cube", "mug"):
            target, prep = nid, _PREPS[before[-1]]
            cut = s.rfind(before[-1], 0, start)
            break
    if target is None:
        raise InstructionError(f"instruction {text!r}: no destination ('into/in/on/to <object>') found")
    node = graph.node(target)
    if prep == "to":
        prep = "in" if node.affordances.container and node.category != "table" else "on"
    if target == "table":
        prep = "on"
    phrase = s[:cut]
    try:
        sel = _selection(phrase, graph, aliases, target)
    except InstructionError as exc:
        raise InstructionError(f"instruction {text!r}: {exc}") from None
    objs = sel.resolve(graph)
    from_final = sel.located == ("on", "table") and sel.colour is None
    return JudgeSpec(JudgeKind.MOVE_ALL, objs, target, prep or "in", (), sel.describe(), from_final)


def _selection(phrase: str, graph: SceneGraph, aliases: dict[str, str], target: str) -> Selector:
    tokens = re.split(r"[\s_]+", phrase)
    if any(t in _ITEM_WORDS for t in tokens):
        m = re.search(r"\b(?:on|from)\s+(?:the\s+)?table\b", phrase)
        located = ("on", "table") if m else None
        # "all yellow objects": a colour given as a word of its own (not inside a name like red_box)
        item_colours = {COLOUR_WORDS[w] for w in phrase.split() if w in COLOUR_WORDS}
        colour = item_colours.pop() if len(item_colours) == 1 else None
        return Selector(colour=colour, located=located, exclude=(target,), exclude_categories=CONTAINER_CATEGORIES)
    colours = [COLOUR_WORDS[t] for t in tokens if t in COLOUR_WORDS]
    kinds = [KIND_WORDS[t] for t in tokens if t in KIND_WORDS and KIND_WORDS[t] in ("cube", "mug")]
    if kinds:
        kinds = list(dict.fromkeys(kinds))
        if colours:
            if len(kinds) == 1 and len(set(colours)) == 1:
                return Selector(family=f"{colours[0]}_{kinds[0]}")
            # pair each kind with the colours written before it: "red cubes and blue mugs"
            fams: set[str] = set()
            cats: set[str] = set()
            pending: list[str] = []
            for t in tokens:
                if t in COLOUR_WORDS:
                    pending.append(COLOUR_WORDS[t])
                elif t in KIND_WORDS and KIND_WORDS[t] in ("cube", "mug"):
                    if pending:
                        fams.update(f"{c}_{KIND_WORDS[t]}" for c in pending)
                    else:
                        cats.add(KIND_WORDS[t])
                    pending = []
            names = tuple(n.id for n in graph.nodes
                          if n.attr("family") in fams or (n.category in cats and n.affordances.movable))
            return Selector(names=names)
        return Selector(categories=tuple(kinds))
    named = [nid for _, _, nid in find_mentions(phrase, aliases) if nid != target]
    if named:
        return Selector(names=tuple(dict.fromkeys(named)))
    if colours:
        return Selector(colour=colours[0], exclude_categories=CONTAINER_CATEGORIES)
    raise InstructionError(f"cannot tell which objects {phrase.strip()!r} selects")


# -- official scoring ------------------------------------------------------------------
def _first_loc(graph: SceneGraph, x: str) -> str | None:
    for e in graph.edges:
        if e.subject == x and e.relation in ("in", "on"):
            return e.object
    return None


def _first_edge(graph: SceneGraph, x: str) -> tuple[str, str] | None:
    for e in graph.edges:
        if e.subject == x and e.relation in ("in", "on"):
            return e.relation, e.object
    return None


def _final_items(spec: JudgeSpec, final: SceneGraph) -> tuple[str, ...]:
    """J1: the non-container items still ``(on)table`` in ``final`` plus the items at the target."""
    out = []
    for node in final.nodes:
        if node.id == "table" or node.category in CONTAINER_CATEGORIES or node.id == spec.target:
            continue
        loc = _first_edge(final, node.id)
        if loc is not None and (loc == ("on", "table") or loc[1] == spec.target):
            out.append(node.id)
    return tuple(out)


def official_score(spec: JudgeSpec, final: SceneGraph) -> Score:
    """Score ``final`` exactly as GSR-bench's judges do (flaws included)."""
    if spec.kind is JudgeKind.MOVE_ALL:
        objects = _final_items(spec, final) if spec.from_final else spec.objects
        n = len(objects)
        if n == 0:
            return Score(None, True, "0/0 selected objects: empty selection, counted a success; progress undefined")
        at = sum(1 for x in objects if _first_loc(final, x) == spec.target)
        return Score(at / n, at == n, f"{at}/{n} at {spec.target}")
    if spec.kind is JudgeKind.COLOUR_BOX:
        correct = 0
        for x in spec.objects:
            m = _GSR_CM.match(x)
            if m and _first_loc(final, x) == f"{m['c']}_box":
                correct += 1
        return Score(min(1.0, correct / 6), correct >= 6, f"{correct}/6 in their colour's box")
    contents: dict[str, list[str]] = {d: [] for d in spec.drawers}
    for node in final.nodes:
        where = _first_loc(final, node.id)
        if where in contents:
            contents[where].append(node.id)
    if spec.kind is JudgeKind.DISTINCT_DRAWER:
        items = set(spec.objects)
        per = {d: [x for x in xs if x in items] for d, xs in contents.items()}
        others = {d: [x for x in xs if x not in items] for d, xs in contents.items()}
        stray = [x for xs in others.values() for x in xs]
        if stray:  # J2: one unrelated object in or on any drawer zeroes the whole score
            return Score(0.0, False, f"0/3 drawer points (unrelated items in drawers: {', '.join(stray)})")
        full = [d for d, xs in per.items() if len(xs) == len(items)]
        if len(items) > 1 and full:
            points = 0.0 if others[full[0]] else 0.8
        else:
            points = sum(0.0 if others[d] else (1.0 if len(xs) == 1 else 0.5 if len(xs) > 1 else 0.0)
                         for d, xs in per.items())
        ok = points == 3 and len(spec.drawers) == 3
        return Score(points / 3, ok, f"{points:g}/3 drawer points")
    cm = set(spec.objects)
    points = 0
    for xs in contents.values():
        if any(x not in cm and ("cube" not in x and "mug" not in x) for x in xs):
            continue
        k = sum(1 for x in xs if "cube" in x or "mug" in x)
        points += 2 if k == 2 else 1 if k == 1 else 0
    all_in = all(_first_loc(final, x) in contents for x in cm)
    return Score(points / 6, points == 6 and all_in, f"{points}/6 drawer points")


# -- the evaluator's goal ------------------------------------------------------------
def evaluator_goal(spec: JudgeSpec, graph: SceneGraph, instruction: str = "") -> Goal:
    """The precise goal behind ``spec`` (what the strict scorer checks and the planner solves)."""
    if spec.kind is JudgeKind.MOVE_ALL:
        assert spec.target is not None
        return Goal((Located(Selector(names=spec.objects), spec.relation, spec.target),), instruction)
    if spec.kind is JudgeKind.COLOUR_BOX:
        by_box: dict[str, list[str]] = {}
        for x in spec.objects:
            m = _GSR_CM.match(x)
            assert m is not None
            by_box.setdefault(f"{m['c']}_box", []).append(x)
        return Goal(tuple(Located(Selector(names=tuple(xs)), "in", box) for box, xs in by_box.items()), instruction)
    if spec.kind is JudgeKind.DISTINCT_DRAWER:
        others = Selector(exclude=spec.objects, exclude_categories=("drawer", "cabinet"))
        conds: list[Any] = [Assignment(tuple(spec.objects), "in", spec.drawers, distinct=True)]
        conds += [NotLocated(others, "at", d) for d in spec.drawers]
        return Goal(tuple(conds), instruction)
    groups: dict[str, list[str]] = {}
    for x in spec.objects:
        m = _GSR_CM.match(x)
        assert m is not None
        groups.setdefault(m["c"], []).append(x)
    others = Selector(exclude=spec.objects, exclude_categories=("drawer", "cabinet"))
    conds = [Assignment(tuple(Selector(names=tuple(xs)) for xs in groups.values()), "in", spec.drawers, True)]
    conds += [NotLocated(others, "at", d) for d in spec.drawers]
    return Goal(tuple(conds), instruction)
