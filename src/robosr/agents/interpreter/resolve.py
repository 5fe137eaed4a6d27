"""Noun phrases -> scene nodes: descriptions, quantities, destinations, location filters, exclusions.

Every way the interpreter can fail to pin a phrase down is a :class:`FailureReason`
raised as :class:`Fail`; :func:`robosr.agents.interpreter.interpret.interpret`
turns it into a typed outcome.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum

from robosr.agents.interpreter.parse import Group, NounPhrase
from robosr.errors import InstructionError
from robosr.schema.graph import Node, SceneGraph

MAX_CHOICES = 64
CONTAINERS = ("box", "lid_box", "drawer", "cabinet")
NON_ITEMS = ("box", "lid_box", "drawer", "cabinet", "table")


class FailureReason(StrEnum):
    """Why an instruction was not turned into a goal (the interpreter says so instead of guessing)."""

    EMPTY_INSTRUCTION = "empty_instruction"
    UNKNOWN_OBJECT = "unknown_object"  # a noun names nothing the lexicon or the scene knows
    NO_MATCHING_OBJECTS = "no_matching_objects"  # a known description that selects nothing here
    AMBIGUOUS_OBJECT = "ambiguous_object"  # "the red cube" with several red cubes
    TOO_FEW_OBJECTS = "too_few_objects"  # "three mugs" with two mugs
    TOO_MANY_CHOICES = "too_many_choices"
    NO_OBJECTS = "no_objects"  # nothing to move is mentioned
    NO_TARGET = "no_target"  # no destination is mentioned
    UNKNOWN_TARGET = "unknown_target"  # the destination is not in the scene
    AMBIGUOUS_TARGET = "ambiguous_target"
    INVALID_TARGET = "invalid_target"  # e.g. onto a mug, or an object into itself
    CONFLICTING_TARGETS = "conflicting_targets"
    NOT_ENOUGH_TARGETS = "not_enough_targets"  # more groups than distinct containers
    NO_COLOUR_MATCH = "no_colour_match"
    UNSUPPORTED_GROUPING = "unsupported_grouping"  # e.g. "matching colour" drawers (drawers have no colour)
    NEGATION_UNSUPPORTED = "negation_unsupported"
    NOT_OPENABLE = "not_openable"
    UNSUPPORTED_RELATION = "unsupported_relation"  # next to, under, behind: not in the world model
    VAGUE_QUANTITY = "vague_quantity"  # some, several, most
    UNSUPPORTED_PHRASE = "unsupported_phrase"  # a qualifier the reader cannot attach ("of just one colour")



class Fail(InstructionError):
    """Raised inside the interpreter; :func:`interpret` turns it into a typed outcome."""

    def __init__(self, reason: FailureReason, message: str) -> None:
        super().__init__(message)
        self.reason = reason
        self.message = message


@dataclass(frozen=True, slots=True)
class Selection:
    """Objects a group picks: ``fixed`` always, plus one of ``choices`` (for "a cube", "two mugs")."""

    fixed: tuple[str, ...]
    choices: tuple[tuple[str, ...], ...] = ()

    @property
    def all(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(self.fixed + tuple(x for c in self.choices for x in c)))


# -- resolving noun phrases ------------------------------------------------------------
def _colour_ok(node: Node, colour: str, kind: str | None) -> bool:
    if kind in ("cube", "mug"):  # GSR colour families: "yellow mugs" are yellow_mug<k>, not white_yellow_mug
        return node.attr("family") == f"{colour}_{kind}"
    return node.colours == (colour,) or (node.category in ("box", "lid_box") and node.colours[:1] == (colour,))


def _kind_nodes(graph: SceneGraph, kind: str, phrase: NounPhrase) -> list[Node]:
    nodes = list(graph.nodes)
    if kind == "item":
        return [n for n in nodes if n.affordances.movable and n.category not in NON_ITEMS]
    if kind == "box":
        boxes = [n for n in nodes if n.category == "box"]
        lids = [n for n in nodes if n.category == "lid_box"]
        if phrase.lid:
            return lids
        if phrase.plural and phrase.quant in ("all", "def", ""):
            return boxes + lids
        exact = [n for n in boxes if _matches_colours(n, phrase, "box")]
        return boxes if exact or not lids else lids
    return [n for n in nodes if n.category == kind]


def _matches_colours(node: Node, phrase: NounPhrase, kind: str | None) -> bool:
    return not phrase.colours or any(_colour_ok(node, c, kind) for c in phrase.colours)


def describe_nodes(phrase: NounPhrase, graph: SceneGraph) -> list[str]:
    """Every node the phrase's description fits (before quantity)."""
    if phrase.names:
        return list(dict.fromkeys(phrase.names))
    out: list[str] = []
    for kind in dict.fromkeys(phrase.kinds):
        for n in _kind_nodes(graph, kind, phrase):
            if not _matches_colours(n, phrase, kind):
                continue
            if phrase.positions and not any(n.id.endswith(f"drawer_{p}") for p in phrase.positions):
                continue
            out.append(n.id)
    return list(dict.fromkeys(out))


def quantify(phrase: NounPhrase, matches: Sequence[str], what: str) -> Selection:
    if phrase.names:
        return Selection(tuple(matches))
    if not matches:
        raise Fail(FailureReason.NO_MATCHING_OBJECTS, f"nothing in the scene matches {what} {phrase.text!r}")
    n = len(matches)
    if phrase.count is not None:
        k = phrase.count
        if k > n:
            raise Fail(FailureReason.TOO_FEW_OBJECTS, f"{phrase.text!r} asks for {k}, but the scene has only {n}: "
                                                       f"{', '.join(matches)}")
        if k == n or phrase.quant == "all":
            return Selection(tuple(matches))
        combos = tuple(itertools.combinations(matches, k))
        if len(combos) > MAX_CHOICES:
            raise Fail(FailureReason.TOO_MANY_CHOICES, f"{phrase.text!r} leaves {len(combos)} ways to choose")
        return Selection((), combos)
    if phrase.plural or phrase.quant == "all":
        return Selection(tuple(matches))
    if n == 1:
        return Selection(tuple(matches))
    if phrase.quant == "any":
        return Selection((), tuple((m,) for m in matches))
    raise Fail(FailureReason.AMBIGUOUS_OBJECT, f"{phrase.text!r} could be any of {', '.join(matches)}; "
                                                "say which one, or 'all'")


def check_head(phrase: NounPhrase, role: str) -> None:
    if phrase.unknown_head is not None:
        reason = FailureReason.UNKNOWN_OBJECT if role == "object" else FailureReason.UNKNOWN_TARGET
        raise Fail(reason, f"I do not know what {phrase.unknown_head!r} is: no object in the scene is called that")


# -- destinations ------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Dest:
    nodes: tuple[str, ...]
    relation: str  # in | on
    plural: bool
    group: Group


def resolve_dest(group: Group, graph: SceneGraph, evidence: list[str], distributive: bool = False) -> Dest | None:
    """``distributive``: a grouping cue makes 'the box (of its colour)' range over every box."""
    nodes: list[str] = []
    plural = False
    for p in group.phrases:
        check_head(p, "target")
        if p.pronoun:
            return None
        found = describe_nodes(p, graph)
        expanded: list[str] = []
        for nid in found:
            node = graph.node(nid)
            if node.category == "cabinet":  # "in the cabinet" means one of its drawers
                expanded += [d for d in graph.parts_of(nid) if graph.node(d).category == "drawer"]
            else:
                expanded.append(nid)
        if not expanded:
            if p.possessive:
                return None
            raise Fail(FailureReason.UNKNOWN_TARGET, f"there is no {p.text!r} in the scene to put things "
                                                      f"{group.prep} (found {_summary(graph)})")
        many = p.plural or p.quant in ("any", "all") or len(p.names) > 1 or any(graph.node(x).category == "cabinet"
                                                                        for x in found)
        if not many and len(expanded) > 1:
            if p.possessive or distributive:
                many = True
            else:
                raise Fail(FailureReason.AMBIGUOUS_TARGET,
                            f"{p.text!r} could be any of {', '.join(expanded)}; say which one")
        plural = plural or many
        nodes += expanded
    nodes = list(dict.fromkeys(nodes))
    if len(group.phrases) > 1 and not group.disjunctive and not distributive:
        raise Fail(FailureReason.AMBIGUOUS_TARGET, f"'{group.prep} {group.text}': into which one? say "
                                                   f"'{' or '.join(p.text for p in group.phrases)}' if either will do")
    for nid in nodes:
        node = graph.node(nid)
        if node.category in ("cube", "mug") or "cube" in nid or "mug" in nid:
            raise Fail(FailureReason.INVALID_TARGET, f"nothing can be put {group.prep} {nid!r}: it is a "
                                                      f"{node.category}")
    rel = group.role
    if rel == "to" or rel == "at":
        rel = "in" if all(graph.node(n).affordances.container for n in nodes) else "on"
    if nodes == ["table"] or (len(nodes) == 1 and nodes[0] == "table"):
        rel = "on"
    if rel == "in" and not all(graph.node(n).affordances.container for n in nodes):
        evidence.append(f"'{group.prep}' {', '.join(nodes)} read as 'on' (not a container)")
        rel = "on"
    return Dest(tuple(nodes), rel, plural, group)


def _summary(graph: SceneGraph) -> str:
    cont = [n.id for n in graph.nodes if n.category in ("box", "lid_box", "drawer", "table", "plate", "bowl")]
    return "destinations: " + ", ".join(cont)


# -- objects ------------------------------------------------------------------------------
def _location_filter(groups: Sequence[Group], graph: SceneGraph) -> set[str] | None:
    """Objects located at any of the filter groups' nodes (None: no filter)."""
    allowed: set[str] | None = None
    for g in groups:
        places: set[str] = set()
        for p in g.phrases:
            check_head(p, "target")
            for nid in describe_nodes(p, graph):
                places.add(nid)
                if graph.node(nid).category == "cabinet":
                    places.update(graph.parts_of(nid))
        if not places:
            raise Fail(FailureReason.UNKNOWN_TARGET, f"there is no {g.text!r} in the scene")
        here = {n.id for n in graph.nodes
                if (loc := graph.location(n.id)) is not None and loc.object in places
                and (g.role in ("from", "at") or loc.relation == g.role or g.role == "to")}
        allowed = here if allowed is None else allowed & here
    return allowed


def resolve_objects(group: Group, filters: Sequence[Group], excepts: Sequence[Group], dest: Dest | None,
                     graph: SceneGraph, previous: Selection | None) -> Selection:
    allowed = _location_filter(filters, graph)
    excluded: set[str] = set()
    for g in excepts:
        for p in g.phrases:
            check_head(p, "object")
            excluded.update(describe_nodes(p, graph))
    fixed: list[str] = []
    choices: tuple[tuple[str, ...], ...] = ()
    dest_nodes = set(dest.nodes) if dest else set()
    for p in group.phrases:
        check_head(p, "object")
        if p.pronoun:
            if previous is None:
                raise Fail(FailureReason.AMBIGUOUS_OBJECT, f"{p.text!r} refers to nothing mentioned before")
            fixed += previous.fixed
            choices = choices or previous.choices
            continue
        matches = [m for m in describe_nodes(p, graph)
                   if graph.node(m).affordances.movable and m not in excluded
                   and (allowed is None or m in allowed) and (p.names or m not in dest_nodes)]
        for m in p.names:
            if not graph.node(m).affordances.movable:
                raise Fail(FailureReason.INVALID_TARGET, f"{m!r} is fixed in place and cannot be moved")
        sel = quantify(p, matches, "the description")
        fixed += sel.fixed
        if sel.choices:
            if choices:
                raise Fail(FailureReason.TOO_MANY_CHOICES, "only one 'a ...'/'N ...' choice per instruction")
            choices = sel.choices
    return Selection(tuple(dict.fromkeys(fixed)), choices)


