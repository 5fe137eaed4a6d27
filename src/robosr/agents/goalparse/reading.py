"""How the answer check reads an instruction: its words (typos mended, asset phrases set aside), the
kind after a colour, exclusions, drawer levels, open/close requests; and a goal's sides (what moves,
what it is about, where things go).  Shared by :mod:`~robosr.agents.goalparse.faithful` and
:mod:`~robosr.agents.goalparse.repair`."""

from __future__ import annotations

import functools
from collections.abc import Iterator

from robosr.agents.interpreter.lexicon import (
    COLOURS,
    CONTAINER_KINDS,
    DETERMINERS,
    DRAWER_POSITIONS,
    KINDS,
    LID_WORDS,
    MODIFIERS,
    scene_phrases,
    tokenize,
)
from robosr.errors import GoalError
from robosr.schema.graph import Node, SceneGraph
from robosr.world.goals import AnyOf, Assignment, Goal, HasState, Located, NotLocated, Selector, Subject

_STATE_STEMS = ("open", "clos", "shut", "unclos", "unshut")
_STATE_PHRASES = (("push", "in"), ("pushes", "in"), ("pushing", "in"), ("pull", "out"), ("pulls", "out"),
                  ("pulling", "out"), ("slide", "in"), ("slide", "out"))  # drawers: close / open
_CATEGORY_KIND = {"lid_box": "box"}  # node categories under the lexicon's kind names
_TARGET_KINDS = frozenset({"box", "drawer", "cabinet", "table"})  # never moved: a colour on one names a target
# words that put a following colour outside the selection ("but not the red ones", "other than the blue")
_EXCEPT = frozenset({"except", "excluding", "exclude", "apart", "than", "not", "without"})
_ORDINALS = {"first": 1, "1st": 1, "second": 2, "2nd": 2, "third": 3, "3rd": 3}
_LEVELS = ("low", "middle", "high")  # drawers, bottom to top


def _kind_of(node: Node) -> str:
    """A node's category under the lexicon's kind names (a lidded box is a box)."""
    return _CATEGORY_KIND.get(node.category, node.category)


def _selectors(goal: Goal) -> Iterator[tuple[Selector, tuple[str, ...]]]:
    """Every selector with the targets of its condition."""
    for c in goal.conditions:
        if isinstance(c, Located | NotLocated) and isinstance(c.subject, Selector):
            yield c.subject, (c.target,) if isinstance(c.target, str) else c.target
        elif isinstance(c, Assignment):
            yield from ((g, c.targets) for g in c.groups if isinstance(g, Selector))
        elif isinstance(c, AnyOf):
            for a in c.alternatives:
                yield from _selectors(a)


def _sides(goal: Goal, graph: SceneGraph, out: dict[str, set[str]]) -> None:
    """Names by role: ``moved`` (what must end up somewhere), ``subject`` (anything a condition is
    about, exclusions included), ``target`` (where things go or must not go), ``source`` (where a
    selector picks from: "the cubes in the red box"), ``state``."""
    def subject(s: Subject, positive: bool) -> None:
        picked = {s} if isinstance(s, str) else set(s.resolve(graph))
        out["subject"].update(picked, () if isinstance(s, str) else s.exclude)
        if isinstance(s, Selector) and s.located:
            out["source"].add(s.located[1])
        if positive:
            out["moved"].update(picked)

    for c in goal.conditions:
        if isinstance(c, Located | NotLocated):
            subject(c.subject, isinstance(c, Located))
            out["target"].update((c.target,) if isinstance(c.target, str) else c.target)
        elif isinstance(c, Assignment):
            for g in c.groups:
                subject(g, True)
            out["target"].update(c.targets)
        elif isinstance(c, HasState):
            out["state"].add(c.obj)
        else:
            for a in c.alternatives:
                _sides(a, graph, out)


def _goal_sides(goal: Goal, graph: SceneGraph) -> dict[str, set[str]] | None:
    """:func:`_sides` of ``goal``; ``None`` when a selector names what the scene lacks (grounding
    reports that, not the check)."""
    sides: dict[str, set[str]] = {k: set() for k in ("moved", "subject", "target", "source", "state")}
    try:
        _sides(goal, graph, sides)
    except GoalError:
        return None
    return sides


def _one_swap(a: str, b: str) -> bool:
    """``a`` is ``b`` with two neighbouring letters swapped ("whtie", "clsoe"); substitutions are not
    mended, as they turn real words into checked ones ("place" is not "plate")."""
    if len(a) != len(b) or a == b:
        return False
    diff = [k for k in range(len(a)) if a[k] != b[k]]
    return len(diff) == 2 and diff[1] == diff[0] + 1 and a[diff[0]] == b[diff[1]] and a[diff[1]] == b[diff[0]]


@functools.cache
def _vocabulary() -> tuple[str, ...]:
    return tuple(sorted(set(COLOURS) | set(KINDS) | _TOGGLE_VERBS | _EXCEPT | {w for w in _POSTMODIFIERS if w.isalpha()}
                        | {"excluding", "closed", "opened"}))


@functools.cache
def _spelled(word: str) -> str:
    """``word``, or the one checked word it is a small typo of ("whtie" -> "white", "clsoe" ->
    "close"): a misspelt colour must still count, or a right answer would look wrong."""
    if len(word) < 4 or word in COLOURS or word in KINDS or not word.isalpha():
        return word
    near = [v for v in _vocabulary() if _one_swap(word, v)]
    return near[0] if len(near) == 1 else word


def _content_words(instruction: str, graph: SceneGraph) -> list[str]:
    """The instruction's words, ``red_cubes`` split at ``_`` and small typos of checked words mended,
    less those inside a multi-word phrase naming a scene object ("pudding cup" is not a cup)."""
    words = [_spelled(p) for w in tokenize(instruction) for p in w.replace("/", "_").split("_") if p]
    phrases = sorted((p for p in scene_phrases(graph) if len(p) > 1), key=len, reverse=True)
    keep = [True] * len(words)
    for p in phrases:
        for i in range(len(words) - len(p) + 1):
            if tuple(words[i:i + len(p)]) == p:
                keep[i:i + len(p)] = [False] * len(p)
    return [w for w, k in zip(words, keep) if k]


def _levels(words: list[str]) -> set[str]:
    """The drawer levels the instruction picks ("the top drawer", "the third drawer from the bottom")."""
    return {lv for i in range(len(words)) if (lv := _drawer_position(words, i))}


def _kind_after(words: list[str], i: int) -> str:
    """The kind word right after position ``i`` (modifiers and "lidded" skipped), or ``""``."""
    for w in words[i + 1:i + 4]:
        if w in MODIFIERS or w in LID_WORDS:
            continue
        return KINDS.get(w, ("", False))[0]
    return ""


_TOGGLE_VERBS = frozenset({"open", "opens", "close", "closes", "shut", "shuts"})
_TOGGLE_OBJECTS = DETERMINERS | {"it", "them", "both", "all", "every", "each"}


def _toggle_request(words: list[str], graph: SceneGraph) -> bool:
    """An open/close verb with an object ("close it", "shut the top drawer", "push in drawer_low");
    "the open drawer" is an adjective, not a request."""
    names = {p for n in graph.ids for p in (n, n.rsplit("/", 1)[-1])}
    for i, w in enumerate(words[:-1]):
        nxt = words[i + 2] if (w, words[i + 1]) in _STATE_PHRASES and i + 2 < len(words) else words[i + 1]
        if (w in _TOGGLE_VERBS or (w, words[i + 1]) in _STATE_PHRASES) and (nxt in _TOGGLE_OBJECTS or nxt in names):
            return True
    return False


def _excepted(words: list[str], i: int) -> bool:
    """Whether an exclusion word shortly before ``words[i]`` governs it ("but not the red ones"); a
    "not" counts only before a noun phrase ("why don't you put ..." is no exclusion)."""
    for j in range(max(0, i - 4), i):
        if words[j] in _EXCEPT and (words[j] != "not" or words[j + 1] in DETERMINERS or words[j + 1] in COLOURS
                                    or words[j + 1] in ("any", "all")):
            return True
    return False


def _excluded_from(words: list[str], i: int) -> str:
    """The plural kind an exclusion before ``words[i]`` takes from ("all the blocks except the red
    ones" -> ``cube``; "things" -> ``item``), or ``""`` when there is none or it is singular."""
    j = next((j for j in range(i - 1, max(-1, i - 5), -1) if words[j] in _EXCEPT), None)
    if j is None:
        return ""
    for w in reversed(words[max(0, j - 4):j]):
        kind, plural = KINDS.get(w, ("", False))
        if kind:
            return kind if plural and kind not in CONTAINER_KINDS else ""
    return ""


def _drawer_position(words: list[str], i: int) -> str:
    """The drawer level word ``i`` picks: "top drawer", "third drawer from the bottom"; else ``""``."""
    w = words[i]
    if w in _ORDINALS:
        tail = words[i + 1:i + 6]
        if "from" in tail:
            end = next((DRAWER_POSITIONS.get(x, "") for x in tail[tail.index("from") + 1:]
                        if DRAWER_POSITIONS.get(x) in ("low", "high")), "")
            if end:
                n = _ORDINALS[w]
                return _LEVELS[n - 1] if end == "low" else _LEVELS[len(_LEVELS) - n] if n <= len(_LEVELS) else ""
        return ""
    if w in DRAWER_POSITIONS and _kind_after(words, i) == "drawer" and words[i - 1:i] != ["from"] \
            and words[max(0, i - 2):i] != ["from", "the"]:
        return DRAWER_POSITIONS[w]
    return ""


# a restriction after the noun ("the cubes that are red", "the cups whose colour is blue", "the blocks?
# ... the white ones"): the plural alone does not say which
_POSTMODIFIERS = frozenset({"that", "which", "whose", "who", "coloured", "colored", "having", "with", "?", ":"})
