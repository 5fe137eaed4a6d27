"""Instruction + observed scene graph -> a robosr :class:`Goal`, or a typed reason why not.

Non-privileged: only the instruction text and the scene graph are read.  The
parse (:mod:`.parse`) gives role groups; here noun phrases are resolved against
the scene (names, kinds, colours, drawer positions, location filters, "except"),
destinations are chosen, grouping cues become colour-matched locations or
distinct assignments, and every selection is fixed to node names on the
initial scene.  Anything the reader cannot pin down (unknown words in a noun
slot, no destination, an ambiguous "the box", contradictory targets,
negation) is a :class:`FailureReason`, never a silent guess.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from robosr.agents.interpreter.parse import Clause, Cue, Group, NounPhrase, Parse, parse
from robosr.agents.interpreter.resolve import (
    CONTAINERS,
    Dest,
    Fail,
    FailureReason,
    Selection,
    check_head,
    describe_nodes,
    quantify,
    resolve_dest,
    resolve_objects,
)
from robosr.schema.graph import SceneGraph
from robosr.world.goal_io import goal_to_json
from robosr.world.goals import AnyOf, Assignment, Condition, Goal, HasState, Located, NotLocated, Selector

__all__ = ["FailureReason", "GoalKind", "Interpretation", "interpret"]

INTERPRETATION_FORMAT = "robosr.interpretation"
INTERPRETATION_VERSION = 1


class GoalKind(StrEnum):
    MOVE = "move"  # selected objects to one destination (or any of several)
    COLOUR_MATCH = "colour_match"  # each object into the container of its colour
    COLOUR_GROUPS = "colour_groups"  # one colour per container
    DISTINCT = "distinct"  # each object into a different container
    STATE = "state"  # open / close
    COMPOSITE = "composite"  # several clauses of different kinds


@dataclass(frozen=True, slots=True)
class Interpretation:
    """The interpreter's reading: a goal, or a failure reason with a message; ``evidence`` says why."""

    instruction: str
    goal: Goal | None
    kind: GoalKind | None
    failure: FailureReason | None
    message: str
    evidence: tuple[str, ...] = ()
    objects: tuple[str, ...] = ()
    targets: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        return self.failure is None

    def to_json(self) -> dict[str, Any]:
        return {"format": INTERPRETATION_FORMAT, "version": INTERPRETATION_VERSION,
                "instruction": self.instruction, "ok": self.ok,
                "goal": goal_to_json(self.goal) if self.goal is not None else None,
                "kind": self.kind.value if self.kind else None,
                "failure": self.failure.value if self.failure else None, "message": self.message,
                "evidence": list(self.evidence), "objects": list(self.objects), "targets": list(self.targets)}


# -- clauses -> conditions ----------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class _Reading:
    conditions: tuple[Condition, ...]
    kind: GoalKind
    objects: tuple[str, ...]
    targets: tuple[str, ...]
    selection: Selection


def _split_mixed(groups: Sequence[Group], graph: SceneGraph) -> list[Group]:
    """'X into A and Y into B': a destination group whose later phrases are movable things splits."""
    out: list[Group] = []
    for g in groups:
        if g.role in ("in", "on", "to") and len(g.phrases) > 1:
            for i, p in enumerate(g.phrases[1:], 1):
                nodes = describe_nodes(p, graph) if p.unknown_head is None else []
                if nodes and all(graph.node(n).affordances.movable and graph.node(n).category not in CONTAINERS
                                 for n in nodes):
                    out.append(Group(g.role, g.prep, g.directional, g.filter_mark, g.phrases[:i]))
                    out.append(Group("object", "", False, False, g.phrases[i:]))
                    break
            else:
                out.append(g)
        else:
            out.append(g)
    return out


def _check_of(group: Group, graph: SceneGraph) -> None:
    """'of the cabinet' qualifies drawers and 'all of them' points back at the objects: both add nothing;
    any other 'of ...' is not understood."""
    for p in group.phrases:
        if p.pronoun and not (p.kinds or p.colours or p.names):
            continue
        nodes = describe_nodes(p, graph) if p.unknown_head is None else []
        if not nodes or not all(graph.node(n).category in ("cabinet", "table") for n in nodes):
            raise Fail(FailureReason.UNSUPPORTED_PHRASE, f"I cannot tell what 'of {p.text}' restricts")


def _fill_with(groups: list[Group], graph: SceneGraph, evidence: list[str]) -> list[Group]:
    """'Fill the blue bin with the red cubes': the container is the destination, the with-group the objects.
    Other with-groups ('match them with the boxes') add nothing and are dropped."""
    withs = [g for g in groups if g.role == "with"]
    if not withs:
        return groups
    rest = [g for g in groups if g.role != "with"]
    objects = [g for g in rest if g.role == "object"]
    has_dest = any(g.role in ("in", "on", "to", "at") for g in rest)
    if not has_dest and len(objects) == 1:
        nodes = [n for p in objects[0].phrases for n in describe_nodes(p, graph)]
        if nodes and all(graph.node(n).category in CONTAINERS for n in nodes):
            evidence.append(f"'{objects[0].text}' is the container being filled with '{withs[0].text}'")
            dest = Group("in", "into", True, False, objects[0].phrases)
            others = [g for g in rest if g is not objects[0]]
            return [dest] + [Group("object", "", False, False, g.phrases) for g in withs] + others
    evidence.append("ignored: " + "; ".join(f"with {g.text}" for g in withs))
    return rest


def _clause_readings(clause: Clause, cues: frozenset[Cue], graph: SceneGraph, evidence: list[str],
                     previous: Selection | None, implicit: str | None = None,
                     last_targets: tuple[str, ...] = ()) -> tuple[list[_Reading], Selection | None]:
    """Conditions of one clause: pair each object group with its destination (the next one, else the
    previous one), turning static 'on/in X' right after the objects into a filter when another
    destination exists.  A clause with objects but no destination hands its selection to the next
    clause ("pick up the cubes and put them in the box")."""
    if clause.toggle is not None:
        return _toggle_reading(clause, graph, last_targets), previous
    groups = _fill_with(_split_mixed(clause.groups, graph), graph, evidence)
    for g in groups:
        if g.role == "of":
            _check_of(g, graph)
    groups = [g for g in groups if g.role != "of"]
    possessive_objs = [g for g in groups if g.role == "object" and all(p.possessive for p in g.phrases)]
    if possessive_objs and len(possessive_objs) < sum(g.role == "object" for g in groups):
        groups = [g for g in groups if g not in possessive_objs]  # "X gets its own drawer"
    anaphoric = [g for g in groups if g.role in ("in", "on", "to") and all(p.possessive for p in g.phrases)]
    if anaphoric and len(anaphoric) < sum(g.role in ("in", "on", "to") for g in groups):
        groups = [g for g in groups if g not in anaphoric]  # "in the cabinet, each in its own drawer"
    objects_idx = [i for i, g in enumerate(groups) if g.role == "object"]
    dest_idx = [i for i, g in enumerate(groups) if g.role in ("in", "on", "to", "at")]
    filters: dict[int, list[Group]] = {i: [] for i in objects_idx}
    excepts: dict[int, list[Group]] = {i: [] for i in objects_idx}
    dests: dict[int, int] = {}

    def owner(i: int) -> int | None:
        before = [j for j in objects_idx if j < i]
        return before[-1] if before else (objects_idx[0] if objects_idx else None)

    # static "on/in X" right after an object group is a filter when another destination exists
    real_dest = []
    for i in dest_idx:
        g = groups[i]
        o = owner(i)
        others = [j for j in dest_idx if j != i and owner(j) == o]  # same object group only
        if o is not None and ((g.filter_mark and others) or (i == o + 1 and not g.directional and others
                                                 and any(groups[j].directional or j > i for j in others))):
            filters[o].append(g)
            evidence.append(f"'{g.prep} {g.text}' filters which objects are meant")
        else:
            real_dest.append(i)
    for i, g in enumerate(groups):
        if g.role == "from" and (o := owner(i)) is not None:
            filters[o].append(g)
        elif g.role == "except" and (o := owner(i)) is not None:
            excepts[o].append(g)
    for o in objects_idx:
        after = [j for j in real_dest if j > o and not any(o < k < j for k in objects_idx)]
        before = [j for j in real_dest if j < o]
        if after:
            if len({_dest_key(groups[j], graph) for j in after}) > 1:
                raise Fail(FailureReason.CONFLICTING_TARGETS, "the same objects are sent to "
                           + " and to ".join(repr(groups[j].text) for j in after))
            dests[o] = after[-1]
        elif before:
            dests[o] = before[-1]
    if not objects_idx:
        if previous is not None and real_dest:  # "... then into the box"
            objects_idx = [-1]
        else:
            raise Fail(FailureReason.NO_OBJECTS, "the instruction does not say which objects to move")
    readings: list[_Reading] = []
    sel: Selection | None = previous
    distributive = bool(cues & {Cue.COLOUR_MATCH, Cue.COLOUR_GROUPS, Cue.DISTINCT})
    for o in objects_idx:
        dest = None
        if o in dests:
            dest = resolve_dest(groups[dests[o]], graph, evidence, distributive)
        elif o == -1:
            dest = resolve_dest(groups[real_dest[-1]], graph, evidence, distributive)
        if o == -1:
            assert previous is not None
            sel = previous
        else:
            sel = resolve_objects(groups[o], filters[o], excepts[o], dest, graph, previous)
        if dest is None and implicit is not None:  # "sort them by colour, one drawer per colour"
            phrase = NounPhrase((implicit,), kinds=(implicit,), quant="all", plural=True)
            dest = resolve_dest(Group("in", "into", True, False, (phrase,)), graph, evidence, distributive)
            evidence.append(f"destination taken from the grouping phrase: every {implicit}")
            if o != -1:
                sel = resolve_objects(groups[o], filters[o], excepts[o], dest, graph, previous)
        if dest is None:
            if len(objects_idx) == 1:
                return [], sel  # objects only: the next clause may say where ("pick up X and put it in Y")
            raise Fail(FailureReason.NO_TARGET, f"no destination is given for {groups[o].text!r}")
        readings.append(_build(sel, dest, cues, graph, evidence))
    return readings, sel


def _dest_key(group: Group, graph: SceneGraph) -> tuple[str, ...]:
    return tuple(sorted(x for p in group.phrases for x in describe_nodes(p, graph)))


def _toggle_reading(clause: Clause, graph: SceneGraph, last_targets: tuple[str, ...]) -> list[_Reading]:
    """'open the top drawer', 'close it' (it: the last destination that can be closed)."""
    conds: list[Condition] = []
    names: list[str] = []
    for g in clause.groups:
        for p in g.phrases:
            check_head(p, "object")
            if p.pronoun:
                nodes = [t for t in last_targets if graph.node(t).affordances.openable]
                if len(nodes) != 1:
                    raise Fail(FailureReason.AMBIGUOUS_OBJECT, f"'{p.text}' does not point to one thing to "
                                                               f"{'open' if clause.toggle == 'open' else 'close'}")
                conds.append(HasState(nodes[0], "open" if clause.toggle == "open" else "closed"))
                names.append(nodes[0])
                continue
            nodes = describe_nodes(p, graph)
            nodes = [n for n in nodes if graph.node(n).affordances.openable] or nodes
            sel = quantify(p, nodes, "the description")
            if sel.choices:
                raise Fail(FailureReason.AMBIGUOUS_OBJECT, f"say which {p.text!r} to {clause.toggle}")
            for n in sel.fixed:
                if not graph.node(n).affordances.openable:
                    raise Fail(FailureReason.NOT_OPENABLE, f"{n!r} cannot be opened or closed")
                conds.append(HasState(n, "open" if clause.toggle == "open" else "closed"))
                names.append(n)
    if not conds:
        raise Fail(FailureReason.NO_OBJECTS, f"say what to {clause.toggle}")
    return [_Reading(tuple(conds), GoalKind.STATE, tuple(names), (), Selection(tuple(names)))]


def _colour_of(graph: SceneGraph, nid: str) -> str | None:
    cs = graph.node(nid).colours
    return cs[0] if len(cs) == 1 else None


def _others(graph: SceneGraph, objs: Sequence[str]) -> tuple[str, ...]:
    keep = set(objs)
    return tuple(n.id for n in graph.nodes if n.affordances.movable and n.id not in keep)


def _build(sel: Selection, dest: Dest, cues: frozenset[Cue], graph: SceneGraph, evidence: list[str]) -> _Reading:
    objs = sel.all
    for x in objs:
        if x in dest.nodes:
            raise Fail(FailureReason.INVALID_TARGET, f"{x!r} cannot be put {dest.group.prep} itself")
    colour_cue = Cue.COLOUR_MATCH in cues or Cue.COLOUR_GROUPS in cues
    coloured_boxes = all(graph.node(n).category in ("box", "lid_box") and graph.node(n).colours for n in dest.nodes)
    if colour_cue or (Cue.SORTING_VERB in cues and dest.plural and coloured_boxes and len(dest.nodes) > 1):
        if sel.choices:
            raise Fail(FailureReason.UNSUPPORTED_GROUPING, "colour grouping needs definite objects ('all ...')")
        if coloured_boxes:
            boxes = dest.nodes
            if len(dest.nodes) == 1 and Cue.COLOUR_MATCH in cues:  # "into the box of its colour": every box
                boxes = tuple(n.id for n in graph.nodes if n.category == graph.node(dest.nodes[0]).category)
            by_colour = {graph.node(b).colours[0]: b for b in boxes}
            conds: list[Condition] = []
            placed: list[str] = []
            for b in boxes:
                c = graph.node(b).colours[0]
                xs = tuple(x for x in objs if _colour_of(graph, x) == c)
                if xs:
                    conds.append(Located(Selector(names=xs), "in", b))
                    placed += xs
            left = [x for x in objs if x not in placed]
            if left:
                evidence.append(f"no box matches the colour of {', '.join(left)}; left where they are")
            if not conds:
                raise Fail(FailureReason.NO_COLOUR_MATCH,
                            f"none of {', '.join(objs)} has a box of its colour ({', '.join(by_colour)})")
            return _Reading(tuple(conds), GoalKind.COLOUR_MATCH, tuple(placed), tuple(boxes), sel)
        if Cue.COLOUR_MATCH in cues and Cue.COLOUR_GROUPS not in cues:
            raise Fail(FailureReason.UNSUPPORTED_GROUPING,
                        f"'matching colour' needs coloured containers; {', '.join(dest.nodes)} have no colour")
        groups: dict[str, list[str]] = {}
        for x in objs:
            col = _colour_of(graph, x)
            if col is None:
                raise Fail(FailureReason.UNSUPPORTED_GROUPING, f"{x!r} has no single colour to sort it by")
            groups.setdefault(col, []).append(x)
        if len(groups) > len(dest.nodes):
            raise Fail(FailureReason.NOT_ENOUGH_TARGETS, f"{len(groups)} colours ({', '.join(groups)}) but only "
                                                          f"{len(dest.nodes)} places: {', '.join(dest.nodes)}")
        assign = Assignment(tuple(Selector(names=tuple(xs)) for xs in groups.values()), "in", dest.nodes, True)
        conds2: list[Condition] = [assign]
        conds2 += [NotLocated(Selector(names=_others(graph, objs)), "at", d) for d in dest.nodes]
        evidence.append(f"one colour per place: {', '.join(groups)} over {', '.join(dest.nodes)}")
        return _Reading(tuple(conds2), GoalKind.COLOUR_GROUPS, objs, dest.nodes, sel)
    if Cue.DISTINCT in cues and len(dest.nodes) > 1:
        if sel.choices:
            raise Fail(FailureReason.UNSUPPORTED_GROUPING, "'different' places need definite objects")
        if len(objs) > len(dest.nodes):
            raise Fail(FailureReason.NOT_ENOUGH_TARGETS, f"{len(objs)} objects cannot go to different ones of "
                                                          f"{len(dest.nodes)} places ({', '.join(dest.nodes)})")
        conds3: list[Condition] = [Assignment(objs, "in", dest.nodes, True)]
        conds3 += [NotLocated(Selector(names=_others(graph, objs)), "at", d) for d in dest.nodes]
        evidence.append(f"each of {', '.join(objs)} in a different one of {', '.join(dest.nodes)}")
        return _Reading(tuple(conds3), GoalKind.DISTINCT, objs, dest.nodes, sel)
    target: str | tuple[str, ...] = dest.nodes[0] if len(dest.nodes) == 1 else dest.nodes
    if sel.choices:
        alts = tuple(Goal((Located(Selector(names=sel.fixed + c), dest.relation, target),)) for c in sel.choices)
        evidence.append(f"any {len(sel.choices[0])} of {', '.join(sel.all)} will do")
        return _Reading((AnyOf(alts),), GoalKind.MOVE, objs, dest.nodes, sel)
    if not objs:
        raise Fail(FailureReason.NO_MATCHING_OBJECTS, "the selection is empty")
    return _Reading((Located(Selector(names=objs), dest.relation, target),), GoalKind.MOVE, objs, dest.nodes, sel)


def _check_conflicts(readings: Sequence[_Reading]) -> None:
    where: dict[str, tuple[str, ...]] = {}
    for r in readings:
        if r.kind is GoalKind.STATE:
            continue
        for x in r.objects:
            if x in where and where[x] != r.targets:
                raise Fail(FailureReason.CONFLICTING_TARGETS,
                            f"{x!r} is sent both to {' / '.join(where[x])} and to {' / '.join(r.targets)}")
            where[x] = r.targets


def interpret(instruction: str, graph: SceneGraph) -> Interpretation:
    """Read ``instruction`` against ``graph`` (the observed initial scene)."""
    evidence: list[str] = []
    try:
        if not instruction.strip():
            raise Fail(FailureReason.EMPTY_INSTRUCTION, "the instruction is empty")
        p: Parse = parse(instruction, graph)
        if p.negations:
            raise Fail(FailureReason.NEGATION_UNSUPPORTED,
                        f"the instruction contains a negation ({', '.join(p.negations)}); I only follow positive "
                        "instructions ('put ... into ...', 'everything except ...')")
        if p.spatial:
            raise Fail(FailureReason.UNSUPPORTED_RELATION,
                        f"'{p.spatial[0]}' is a spatial relation I cannot act on; objects can only go in or on "
                        "a box, a drawer or the table")
        if p.vague:
            raise Fail(FailureReason.VAGUE_QUANTITY, f"'{p.vague[0]}' does not say how many objects; say 'all', "
                                                      "a number, or name them")
        if p.cues:
            evidence.append("cues: " + ", ".join(sorted(c.value for c in p.cues)))
        readings: list[_Reading] = []
        previous: Selection | None = None
        pending = False
        for clause in p.clauses:
            last = readings[-1].targets if readings else ()
            rs, previous = _clause_readings(clause, p.cues, graph, evidence, previous, p.implicit_target, last)
            pending = not rs and clause.toggle is None
            readings += rs
        if pending or not readings:
            if previous is None:
                raise Fail(FailureReason.NO_OBJECTS, "the instruction does not say which objects to move")
            raise Fail(FailureReason.NO_TARGET, "the instruction does not say where to put "
                                                 f"{', '.join(previous.all)} (no 'into/onto/to ...')")
        _check_conflicts(readings)
    except Fail as f:
        return Interpretation(instruction, None, None, f.reason, f.message, tuple(evidence))
    kinds = {r.kind for r in readings}
    kind = kinds.pop() if len(kinds) == 1 else GoalKind.COMPOSITE
    conds = tuple(c for r in readings for c in r.conditions)
    objects = tuple(dict.fromkeys(x for r in readings for x in r.objects))
    targets = tuple(dict.fromkeys(x for r in readings for x in r.targets))
    goal = Goal(conds, instruction)
    return Interpretation(instruction, goal, kind, None, _summary_line(readings),
                          tuple(evidence), objects, targets)


def _summary_line(readings: Sequence[_Reading]) -> str:
    return "; ".join(c.describe() for r in readings for c in r.conditions)
