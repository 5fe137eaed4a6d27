"""Repairs of a model's answer that :mod:`~robosr.agents.goalparse.faithful` finds wanting.

:class:`~robosr.agents.goalparse.model.ModelGoalParser` tries them in order once the greedy answer and
its beam alternatives fail: a grammar narrowed to the places and colours the instruction names
(:func:`named_targets`, :func:`named_colours`), then answers mended without the model: one that forgot
an object a plural asks for gets it in the group of its colour (:func:`completed`: "the cubes and mugs
of one colour" with the blue cube left out), and one that does not ground loses the line that fails
(:func:`pruned`: ``red_tray in red_tray`` written for a colour with nothing to move).  A mended answer
is taken only when it passes the check.
"""

from __future__ import annotations

from collections.abc import Sequence

from robosr.agents.goalparse.faithful import left_out
from robosr.agents.goalparse.reading import (
    _TARGET_KINDS,
    _content_words,
    _drawer_position,
    _excepted,
    _kind_after,
    _kind_of,
)
from robosr.agents.interpreter.lexicon import COLOURS, KINDS, LID_WORDS, MODIFIERS
from robosr.prompts.goals import scene_roles
from robosr.schema.graph import SceneGraph
from robosr.world.goal_text import only_conditions
from robosr.world.goals import Assignment, Condition, Goal, Located, Selector, Subject


def _members(s: Subject) -> tuple[str, ...] | None:
    """The names a subject lists (``milk``, ``{a, b}``); ``None`` for a selection by properties."""
    if isinstance(s, str):
        return (s,)
    return None if s.filtered or s.names is None else s.names


def _colour(s: Subject, graph: SceneGraph) -> tuple[str, ...] | None:
    """The one colour of everything ``s`` picks (a list of names, or a selector by colour), else ``None``."""
    m = _members(s)
    if m is None:
        return (s.colour,) if isinstance(s, Selector) and s.colour else None
    found = {graph.node(x).colours for x in m if x in graph}
    return found.pop() if len(found) == 1 and len(m) == len([x for x in m if x in graph]) else None


def _by_colour(subjects: Sequence[Subject], graph: SceneGraph) -> bool:
    """Whether ``subjects`` sort things by colour: two or more, each of one colour, no two alike."""
    found = [_colour(s, graph) for s in subjects]
    return len(found) >= 2 and None not in found and len(set(found)) == len(found)


def _with(s: Subject, name: str) -> Selector:
    members = _members(s) or ()
    return Selector(names=(*members, name))


def completed(instruction: str, goal: Goal, graph: SceneGraph) -> Goal | None:
    """``goal`` with each object it leaves out of a plural (:func:`~robosr.agents.goalparse.faithful.left_out`)
    added where the other objects of its one colour go: where the goal sorts by colour, the group of
    that colour in an assignment whose groups each have a colour of their own, or the listed subject of
    that colour among located conditions that do; otherwise the one listed subject of its colour and
    kind ("the yellow cups" answered by one yellow mug).  ``None`` when nothing is left out or some left-out
    object has no such place (none, or more than one)."""
    missing = left_out(instruction, goal, graph)
    if not missing:
        return None
    conds: list[Condition] = list(goal.conditions)
    for name in missing:
        colours = graph.node(name).colours if name in graph else ()
        if len(colours) != 1:
            return None
        located = [c.subject for c in conds if isinstance(c, Located)]
        spots: list[tuple[int, int | None]] = []
        kind = _kind_of(graph.node(name))
        if _by_colour(located, graph):
            spots += [(k, None) for k, c in enumerate(conds) if isinstance(c, Located)
                      and _colour(c.subject, graph) == colours and _members(c.subject)]
        else:  # or the one listed subject of its colour and kind ("the yellow cups" answered by one of them)
            spots += [(k, None) for k, c in enumerate(conds) if isinstance(c, Located)
                      and _colour(c.subject, graph) == colours
                      and {_kind_of(graph.node(x)) for x in _members(c.subject) or ("",) if x in graph} == {kind}]
        spots += [(k, j) for k, c in enumerate(conds) if isinstance(c, Assignment) and _by_colour(c.groups, graph)
                  for j, g in enumerate(c.groups) if _colour(g, graph) == colours]
        if len(spots) != 1:
            return None
        k, j = spots[0]
        c = conds[k]
        if isinstance(c, Located):
            conds[k] = Located(_with(c.subject, name), c.relation, c.target)
        elif isinstance(c, Assignment) and j is not None:
            new = Assignment(tuple(_with(g, name) if i == j else g for i, g in enumerate(c.groups)), c.relation,
                             c.targets, c.distinct)
            conds[k] = new
            only = only_conditions(c) if c.distinct else []
            if only and conds[k + 1:k + 1 + len(only)] == only:  # "only": the new member may be there too
                conds[k + 1:k + 1 + len(only)] = only_conditions(new)
    return Goal(tuple(conds), goal.description)


def retargeted(instruction: str, goal: Goal, graph: SceneGraph) -> Goal | None:
    """``goal`` with its places swapped for those the instruction names, when it sends things only to
    places the instruction never names: "every drawer should get the cubes of one colour" answered with
    one box per colour.  What goes together stays together: one place named, everything goes there; k
    places used and at least k named, each group goes to a different one of them (a distinct
    assignment).  ``None`` when the goal has other kinds of conditions or uses a named place already."""
    conds = goal.conditions
    if not conds or not all(isinstance(c, Located) and isinstance(c.target, str) for c in conds):
        return None
    places = list(dict.fromkeys(c.target for c in conds if isinstance(c, Located) and isinstance(c.target, str)))
    named = named_targets(instruction, graph, scene_roles(graph)[1])
    relations = {c.relation for c in conds if isinstance(c, Located)}
    if not named or set(places) & set(named) or len(relations) != 1:
        return None
    rel = relations.pop()
    if len(named) == 1:
        return Goal(tuple(Located(c.subject, rel, named[0]) for c in conds if isinstance(c, Located)),
                    goal.description)
    if not 2 <= len(places) <= len(named):
        return None
    groups = []
    for place in places:
        members = [x for c in conds if isinstance(c, Located) and c.target == place
                   for x in ((c.subject,) if isinstance(c.subject, str) else c.subject.resolve(graph))]
        groups.append(Selector(names=tuple(dict.fromkeys(members))))
    return Goal((Assignment(tuple(groups), rel, tuple(named), True),), goal.description)


def pruned(text: str) -> list[str]:
    """``text`` less one of its lines, each way round, for an answer that does not ground: the model
    sometimes writes a clause about nothing (``red_tray in red_tray``) next to the right ones."""
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if len(lines) < 2:
        return []
    return ["\n".join(lines[:i] + lines[i + 1:]) for i in range(len(lines))]


def named_targets(instruction: str, graph: SceneGraph, targets: Sequence[str]) -> list[str]:
    """The ``targets`` the instruction names by colour ("the blue tub"), drawer level ("the third
    drawer from the top") or kind alone ("every drawer": all the drawers); empty when it names none
    that way or all of them.  A last narrowing of
    the decoding grammar, for when neither the greedy answer nor a beam alternative passes."""
    words = _content_words(instruction, graph)
    named: set[str] = set()
    for i, w in enumerate(words):
        colour, kind = COLOURS.get(w), _kind_after(words, i)
        if colour and kind in ("box", "table") and not _excepted(words, i):
            named |= {n.id for n in graph.nodes if n.colours[:1] == (colour,) and _kind_of(n) == kind}
        level = _drawer_position(words, i)
        if level:
            named |= {n for n in graph.ids if n.endswith(f"drawer_{level}")}
        elif (kind := KINDS.get(w, ("", False))[0]) in _TARGET_KINDS and not colour and not _excepted(words, i) \
                and not _picked(words, i):
            # a place kind with no colour or level of its own ("every drawer", "the cabinet"): all of them
            kinds = {"drawer"} if kind == "cabinet" else {kind}
            named |= {n.id for n in graph.nodes if _kind_of(n) in kinds}
    kept = [t for t in targets if t in named]
    return kept if 0 < len(kept) < len(targets) else []


def _picked(words: list[str], i: int) -> bool:
    """Whether the place word ``words[i]`` has a colour or level of its own ("the red lidded box")."""
    j = i - 1
    while j >= 0 and (words[j] in MODIFIERS or words[j] in LID_WORDS):
        j -= 1
    return j >= 0 and (words[j] in COLOURS or bool(_drawer_position(words, j)))


def named_colours(instruction: str, graph: SceneGraph) -> list[str]:
    """The colours the instruction gives to objects, not to containers ("the red bin is where the
    yellow mugs go" -> yellow), in order: the other half of that last narrowing."""
    words = _content_words(instruction, graph)
    return list(dict.fromkeys(COLOURS[w] for i, w in enumerate(words)
                              if w in COLOURS and _kind_after(words, i) not in _TARGET_KINDS))
