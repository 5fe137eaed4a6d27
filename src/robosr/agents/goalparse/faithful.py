"""Does a parsed goal account for what the instruction says?  A check on a model's answer.

A small model can write a goal that parses and grounds yet ignores part of the instruction: it copies
the container's colour onto the objects ("the red bin gets the white blocks" -> ``every red cube in
red_box``) or writes a state nobody asked for.  Grammar-constrained decoding cannot see that; this
check can, from closed-class words only (no scene names, no sentence patterns):

- every colour word must be reflected in the goal: a colour some named, selected or target object has,
  or a selector's colour or colour exclusion;
- every word for a kind of movable thing (cube, cup, book; synonyms included) must be reflected by a
  goal object of that kind, and every word for a box, drawer, cabinet or table by a place in the goal
  of that kind, or one it is part of or has as a part ("the cabinet's top drawer");
- a colour word on a container ("the blue tray") must be a target's colour, one on an object ("the red
  cups") a colour of what moves, and one after an exclusion ("but not the red ones") must not be the
  colour of anything moved;
- a selector's colour (``every blue mug``) must be one the instruction gives to objects, or match its
  target's when the instruction gives that colour to no container ("the box of its colour"); and
  where every mention of a kind has colours ("the red blocks"), what moves of it must have them;
- a drawer picked by level ("the top drawer", "the third drawer from the bottom") must be in the goal;
- a plural means all of them ("the blue blocks" is every blue cube, not one by name; "the white ones"
  every white thing of the kind last named), unless a number, a partitive, a vague quantity, an
  exclusion or a restriction after the noun says otherwise; and a number says how many ("the six
  mugs"), where every mention of that kind has one;
- where the goal sends things to places of two kinds (boxes and drawers), each must be spoken of;
- a state condition (``drawer_low closed``) needs an open/close word in the instruction, and an
  open/close request ("and close it afterwards") needs a state condition.

Words inside a multi-word asset phrase of the scene ("pudding cup") are not read as kind words
(:mod:`~robosr.agents.goalparse.reading` reads the words).  The
check never refuses by itself: :class:`~robosr.agents.goalparse.model.ModelGoalParser` uses it to
choose among beam-search alternatives, keeping its greedy answer when none passes.
"""

from __future__ import annotations

from collections.abc import Iterator
from itertools import pairwise

from robosr.agents.goalparse.reading import (
    _EXCEPT,
    _POSTMODIFIERS,
    _STATE_PHRASES,
    _STATE_STEMS,
    _TARGET_KINDS,
    _content_words,
    _drawer_position,
    _excepted,
    _excluded_from,
    _goal_sides,
    _kind_after,
    _kind_of,
    _levels,
    _one_swap,
    _selectors,
    _spelled,
    _toggle_request,
)
from robosr.agents.interpreter.lexicon import (
    COLOUR_NOUNS,
    COLOURS,
    CONTAINER_KINDS,
    DETERMINERS,
    KINDS,
    MODIFIERS,
    NUMBERS,
    VAGUE_QUANTITIES,
    scene_phrases,
    tokenize,
)
from robosr.schema.graph import SceneGraph
from robosr.world.goals import AnyOf, Assignment, Goal, Located

# words that put things apart, each somewhere else: the goal needs a distinct assignment (:func:`_apart`)
_DISTINCT = frozenset({"different", "separate", "separately", "separated", "apart", "apiece", "split", "distinct",
                       "distribute"})


def _apart(words: list[str]) -> bool:
    """Whether the instruction puts things apart: "in different drawers", "split ... across", "no two
    together", "a drawer each", "each in its own box" (not "apart from", an exclusion)."""
    for i, w in enumerate(words):
        nxt, prev = words[i + 1:i + 2], words[max(0, i - 1):i]
        if (w in _DISTINCT and (w != "apart" or nxt != ["from"])) or (prev + [w]) in (["no", "two"], ["never", "two"]):
            return True
        place = KINDS.get(w, ("", False))[0] in _TARGET_KINDS
        if place and ((prev in (["a"], ["one"]) and nxt == ["each"]) or prev == ["own"]):
            return True
    return False


def _has_distinct(goal: Goal) -> bool:
    return any((isinstance(c, Assignment) and c.distinct) or (isinstance(c, AnyOf) and any(map(_has_distinct,
               c.alternatives))) for c in goal.conditions)


def _loose_drawers(words: list[str], goal: Goal) -> list[str]:
    """Where the instruction picks drawers by level ("the centre drawer"), a choice of drawers in the
    goal (``x in one of {drawer_low, ...}``) holds only those; unless it excludes ("any drawer but the
    top one")."""
    levels = _levels(words)
    if not levels or any(w in _EXCEPT or w in ("but", "other") for w in words):
        return []
    out = []
    for c in goal.conditions:
        if isinstance(c, Located) and isinstance(c.target, tuple):
            loose = [t for t in c.target if "drawer_" in t and t.rsplit("drawer_", 1)[-1] not in levels]
            if loose:
                out.append(f"the goal lets things go to {', '.join(loose)}, but the instruction names the "
                           f"{'/'.join(sorted(levels))} drawer")
    return out


def _colour_bound(words: list[str], graph: SceneGraph, moved: set[str]) -> list[str]:
    """Where every mention of a kind of movable thing carries colours ("the red blocks", "the red and
    blue cups"), what moves of that kind must have one of them: ``every cube`` is not the red blocks."""
    mentions: dict[str, list[set[str]]] = {}
    for i, w in enumerate(words):
        kind = _antecedent(words, i) if w == "ones" else KINDS.get(w, ("", False))[0]
        if not kind or kind == "item" or kind in CONTAINER_KINDS or _excepted(words, i):
            continue
        found: set[str] = set()
        j = i - 1
        while j >= 0 and (words[j] in COLOURS or words[j] in MODIFIERS or words[j] in DETERMINERS
                          or words[j] in ("and", "or", ",")):
            found |= {COLOURS[words[j]]} if words[j] in COLOURS else set()
            j -= 1
        if w == "ones":  # "looking at the blocks, ... the blue ones": the bare mention was the topic
            if not found:
                continue
            seen = mentions.get(kind, [])
            if seen and not seen[-1]:
                seen.pop()
        mentions.setdefault(kind, []).append(found)
    out = []
    for kind, sets in mentions.items():
        if not all(sets):
            continue
        allowed = set().union(*sets)
        stray = sorted(n for n in moved if n in graph and _kind_of(graph.node(n)) == kind and not set(graph.node(n).colours) & allowed)
        if stray:
            out.append(f"{', '.join(stray)} moves, but only {'/'.join(sorted(allowed))} {kind}s are named")
    return out


# words that make a plural mention less than all of its kind ("two of the cubes", "any blue mugs", "the
# other cups"); a number, a vague quantity or an exclusion does too
_PARTIAL = frozenset({"of", "any", "other", "remaining", "rest", "either"}) | VAGUE_QUANTITIES | set(NUMBERS)
_THINGS = frozenset({"things", "items", "objects"})  # "the red things": every red thing that is no container


def _plural_mentions(words: list[str]) -> Iterator[tuple[str, set[str]]]:
    """Each mention of a kind of movable thing that means all of it ("the blue blocks", "cubes and
    mugs", "every red mug", "all of the cups"), with the colours it carries.  Partitives ("two of the
    cubes"), numbers, vague quantities, "other" and excluded mentions are left out, and so is a bare
    kind after a coloured one ("the red cubes and mugs": are the mugs red?).  "Things" count only with
    a colour, as kind ``item``: "the red things" are every red thing but containers (and, as for every
    plural, but objects named by an asset phrase: the benchmark's red things are its cubes and mugs)."""
    for i, w in enumerate(words):
        kind, plural = KINDS.get(w, ("", False))
        if w == "ones":  # "the white ones": the kind last spoken of, when a colour says which
            kind = _antecedent(words, i)
        if not kind or (kind == "item" and w not in _THINGS) or kind in CONTAINER_KINDS or _excepted(words, i):
            continue
        found: set[str] = set()
        partial, every, j = False, False, i - 1
        while j >= 0 and not partial:
            x = words[j]
            if x == "of":  # "all of the", "each of the", "every (last) one of the"; else a partitive
                before = words[max(0, j - 2):j]
                every = before[-1:] in (["all"], ["each"], ["both"]) or (before[-1:] == ["one"] and before[0] in
                                                                         ("every", "each", "last"))
                partial = not every
                break
            if x in _PARTIAL or x.isdigit():
                partial = True
            elif x in KINDS:  # the mention before, joined by "and": ambiguous if it carries colours
                partial = not found and any(y in COLOURS for y in words[max(0, j - 3):j])
                break
            elif x in COLOURS:
                found.add(COLOURS[x])
            elif x in ("all", "every", "each", "both"):
                every = True
            elif not (x in MODIFIERS or x in DETERMINERS or x in ("and", "or", ",")):
                break
            j -= 1
        after = words[i + 1:i + 2]
        if (w == "ones" or kind == "item") and not found:
            continue  # "the ones on the table", "the things": which, the scene decides
        if not partial and (plural or every) and not (after and after[0] in _POSTMODIFIERS) \
                and (w == "ones" or "ones" not in words[i + 1:]):
            yield kind, found


def _every(words: list[str], i: int) -> bool:
    """ "every drawer", "all the drawers", "each of the drawers" (not "all cups -> drawer_high")."""
    j = i - 1
    while j >= 0 and (words[j] in DETERMINERS or words[j] in MODIFIERS or words[j] == "of"):
        j -= 1
    return j >= 0 and words[j] in ("every", "each", "all")


def _antecedent(words: list[str], i: int) -> str:
    """The kind of movable thing last named before ``words[i]`` ("of the blocks, ... the white ones")."""
    for w in reversed(words[:i]):
        kind = KINDS.get(w, ("", False))[0]
        if kind and kind != "item" and kind not in CONTAINER_KINDS:
            return kind
    return ""


def _counted(words: list[str], graph: SceneGraph, moved: set[str]) -> list[str]:
    """A number on a kind of movable thing ("the six mugs", "all 3 yellow cups", "two of the blocks")
    is how many of them move, where every mention of that kind carries one and the scene has that many;
    "one" is left alone (it is also a pronoun)."""
    need: dict[tuple[str, frozenset[str]], int] = {}
    uncounted: set[str] = set()
    restricted: set[str] = set()  # "five cups which are yellow": counted over the kind, whatever the colour
    for i, w in enumerate(words):
        kind = KINDS.get(w, ("", False))[0]
        if not kind or kind == "item" or kind in CONTAINER_KINDS or _excepted(words, i):
            continue
        n, cols, j = 0, set(), i - 1
        while j >= 0 and (words[j] in COLOURS or words[j] in MODIFIERS or words[j] in DETERMINERS or words[j] in
                          NUMBERS or words[j].isdigit() or words[j] in ("of", "all", "and", ",")):
            x = words[j]
            if x in COLOURS:
                cols.add(COLOURS[x])
            elif x in NUMBERS or x.isdigit():
                n = NUMBERS[x] if x in NUMBERS else int(x)  # the outermost: "two of the three cubes" is two
            j -= 1
        if n >= 2:
            need[kind, frozenset(cols)] = need.get((kind, frozenset(cols)), 0) + n
            if words[i + 1:i + 2] and words[i + 1] in _POSTMODIFIERS:
                restricted.add(kind)
        else:
            uncounted.add(kind)
    for kind in restricted:
        total = sum(n for (k, _), n in need.items() if k == kind)
        need = {key: n for key, n in need.items() if key[0] != kind} | {(kind, frozenset()): total}
    out = []
    for (kind, want), n in need.items():
        if kind in uncounted:
            continue
        pool = [x.id for x in graph.nodes if x.affordances.movable and _kind_of(x) == kind
                and (not want or set(x.colours) & want)]
        m = sum(1 for x in pool if x in moved)
        if len(pool) >= n and m != n:
            out.append(f"{n} {'/'.join(sorted(want))} {kind}s are asked for, but {m} move".replace("  ", " "))
    return out


def _matches_colours(words: list[str]) -> bool:
    """ "The box of its colour", "matching boxes", "the same-coloured box" (a box word and a matching
    word; "every drawer gets the cubes of one colour" groups by colour, matching no box)."""
    boxes = any(KINDS.get(w, ("", False))[0] == "box" for w in words)
    return boxes and bool(COLOUR_NOUNS & set(words) or {"matching", "matches", "match", "same"} & set(words))


def _maximal(words: list[str], goal: Goal, graph: SceneGraph, moved: set[str]) -> dict[str, list[str]]:
    """A plural mention means all of them: "the blue blocks" is every blue cube, not one by name.  Not
    checked where the goal picks from a place (``every cube in red_box``: "the cubes in the red box"),
    the instruction excludes anything, or matches colours."""
    if any(s.located for s, _ in _selectors(goal)) or any(w in _EXCEPT or w == "but" for w in words):
        return {}
    if _matches_colours(words):
        return {}  # "each cube in the box of its colour": those without a box of theirs stay
    phrased = {n for p, n in scene_phrases(graph).items() if len(p) > 1}  # "the red mugs" and the red coffee mug?
    out = {}
    for kind, cols in _plural_mentions(words):
        left = sorted(n.id for n in graph.nodes if n.affordances.movable
                      and (_kind_of(n) == kind or (kind == "item" and _kind_of(n) not in CONTAINER_KINDS))
                      and (not cols or set(n.colours) & cols) and n.id not in moved and n.id not in phrased)
        if left:
            what = f"{'/'.join(sorted(cols))} {'thing' if kind == 'item' else kind}s" if cols else f"{kind}s"
            out[f"all the {what} are named, but {', '.join(left)} do not move"] = left
    return out


def left_out(instruction: str, goal: Goal, graph: SceneGraph) -> list[str]:
    """The objects a plural of the instruction asks for ("the cubes") that ``goal`` does not move: what
    :func:`robosr.agents.goalparse.repair.completed` adds to an answer that forgot one."""
    sides = _goal_sides(goal, graph)
    if sides is None:
        return []
    found = _maximal(_content_words(instruction, graph), goal, graph, sides["moved"])
    return list(dict.fromkeys(n for left in found.values() for n in left))


def _unspoken_places(words: list[str], graph: SceneGraph, targets: set[str]) -> list[str]:
    """Where the goal sends things to places of more than one kind (boxes and drawers), each of them
    must be spoken of: by its kind ("crate", "compartment"; a drawer by its cabinet), a colour of its
    (the lexicon does not know every container noun: "the blue tub"), its level or its name.  "Every
    drawer should get ..." is not half boxes."""
    kinds = {_kind_of(graph.node(t)) for t in targets if t in graph}
    if len(kinds) < 2:
        return []
    spoken = {KINDS[w][0] for w in words if w in KINDS}
    spoken |= {"drawer"} if "cabinet" in spoken else set()
    levels = _levels(words)
    named, said = set(words), {COLOURS[w] for w in words if w in COLOURS}
    out = []
    for t in sorted(targets):
        if t not in graph:
            continue
        node = graph.node(t)
        if _kind_of(node) in spoken or set(node.colours) & said or t.rsplit("/", 1)[-1] in named \
                or any(t.endswith(f"drawer_{lv}") for lv in levels):
            continue
        out.append(f"the goal sends things to {t}, which the instruction does not speak of")
    return out


def _named(instruction: str, graph: SceneGraph) -> set[str]:
    """The nodes the instruction names: by id ("yellow_case", "drawer_low") or asset phrase ("the
    ketchup bottle", "chocolate pudding")."""
    tokens = [_spelled(w) for w in tokenize(instruction)]
    phrases = scene_phrases(graph)
    vocab = {w for p in phrases for w in p}

    def mend(w: str) -> str:  # "orange jucie"
        near = [] if w in vocab or len(w) < 4 else [v for v in vocab if _one_swap(w, v)]
        return near[0] if len(near) == 1 else w

    split = [mend(p) for w in tokens for p in w.replace("/", "_").split("_") if p]
    out = {n for n in graph.ids if n in tokens or n.rsplit("/", 1)[-1] in tokens}
    for phrase, node in phrases.items():
        k = len(phrase)
        if any(tuple(split[i:i + k]) == phrase for i in range(len(split) - k + 1)):
            out.add(node)
    return out


def _unasked(words: list[str], graph: SceneGraph, named: set[str], sides: dict[str, set[str]]) -> list[str]:
    """The other way round: what moves must be of a kind the instruction speaks of, or named ("the
    ketchup and the pudding" is not ``every item``); unless it speaks of things in general ("the red
    things", "everything").  And a place named by id ("yellow_case") must be in the goal."""
    kinds = {KINDS[w][0] for w in words if w in KINDS and w not in ("one", "ones")}
    out = []
    if "item" not in kinds:
        stray = sorted(n for n in sides["moved"] if n in graph and n not in named and _kind_of(graph.node(n)) not in kinds)
        if stray:
            out.append(f"{', '.join(stray)} moves, but the instruction names neither it nor its kind")
    places = sides["target"] | sides["source"] | sides["state"]
    parents = {graph.parent_of(p) for p in places}  # "the cabinet" named, its drawer in the goal
    for n in sorted(named - places - sides["subject"]):
        node = graph.node(n)
        if not node.affordances.movable and _kind_of(node) in _TARGET_KINDS and n not in parents:
            out.append(f"{n} is named, but the goal has no place for it")
    return out


def unaccounted(instruction: str, goal: Goal, graph: SceneGraph) -> tuple[str, ...]:
    """What ``goal`` leaves unexplained in ``instruction`` (empty: it accounts for every checked word)."""
    sides = _goal_sides(goal, graph)
    if sides is None:  # a selector naming what the scene lacks: grounding reports that, not this check
        return ()

    def colours(names: set[str]) -> set[str]:
        return {c for n in names if n in graph for c in graph.node(n).colours}

    selected = {c for s, _ in _selectors(goal) for c in (s.colour, *s.exclude_colours) if c}
    excluded = {c for s, _ in _selectors(goal) for c in s.exclude_colours}
    subject_colours = colours(sides["subject"]) | selected
    target_colours = colours(sides["target"] | sides["source"])
    all_colours = subject_colours | target_colours | colours(sides["state"])
    moved_single = {graph.node(n).colours[0] for n in sides["moved"] if len(graph.node(n).colours) == 1}
    kinds = {_kind_of(graph.node(n)) for side in sides.values() for n in side if n in graph}
    places = {m for n in sides["target"] | sides["source"] | sides["state"] if n in graph
              for m in (n, graph.parent_of(n), *graph.parts_of(n)) if m}  # "the cabinet's drawer": both
    place_kinds = {_kind_of(graph.node(n)) for n in places}
    present_places = {_kind_of(n) for n in graph.nodes}
    present = {_kind_of(n) for n in graph.nodes if n.affordances.movable}
    words = _content_words(instruction, graph)
    # "each cube and mug in the box of its colour", where no cube has a box of its colour: none moves
    matching = _matches_colours(words)
    box_colours = {c for n in graph.nodes if _kind_of(n) == "box" for c in n.colours}
    boxed = {_kind_of(n) for n in graph.nodes if n.affordances.movable and set(n.colours) & box_colours}
    missing: list[str] = []
    object_colours: set[str] = set()  # colours the instruction gives to what moves ...
    place_colours: set[str] = set()  # ... and to containers
    for i, w in enumerate(words):
        colour = COLOURS.get(w)
        if colour:
            kind = _kind_after(words, i)
            (place_colours if kind in _TARGET_KINDS else object_colours).add(colour)
            if _excepted(words, i) and kind not in _TARGET_KINDS:
                if colour not in excluded and colour in moved_single:  # "all cubes but not the red ones"
                    missing.append(f"{w!r} objects are excluded but moved")
                head = _excluded_from(words, i)
                rest = {n.id for n in graph.nodes if n.affordances.movable and n.colours != (colour,)
                        and (head == "item" or _kind_of(n) == head)}
                if head and not rest <= sides["moved"]:  # ... and all the others are
                    missing.append(f"not all the {head}s but the {w} ones move")
            elif colour not in all_colours:
                missing.append(f"colour word {w!r}")
            elif kind in _TARGET_KINDS and colour not in target_colours:
                missing.append(f"{w!r} {kind} is not a target")
            elif kind and kind not in _TARGET_KINDS | CONTAINER_KINDS and kind != "item" \
                    and colour not in subject_colours:
                missing.append(f"{w!r} {kind} is not what moves")
        kind = KINDS.get(w, ("", False))[0]
        if kind and kind != "item" and kind not in CONTAINER_KINDS and kind not in kinds and kind in present \
                and not (matching and kind not in boxed):
            missing.append(f"kind word {w!r}")
        elif kind in _TARGET_KINDS and kind in present_places and kind not in place_kinds and not _excepted(words, i):
            missing.append(f"no {kind} in the goal for {w!r}")
        if kind == "drawer" and _every(words, i) and not _excepted(words, i):
            left = {n.id for n in graph.nodes if n.category == "drawer"} - places
            if left:  # "every drawer should get ...": each of them is in the goal
                missing.append(f"every drawer is spoken of, but {', '.join(sorted(left))} is not in the goal")
        level = _drawer_position(words, i)
        drawers = [n for n in graph.ids if n.endswith(f"drawer_{level}")] if level else []
        if drawers and not (set(drawers) & (sides["target"] | sides["source"] | sides["state"])):
            missing.append(f"the {level} drawer")
    # a selector's colour comes from a colour word on the objects, or from matching its target's colour
    # ("each cube in the box of its colour"), never from a colour the instruction gives a container alone
    # ("the red bin gets the blocks" is not every red block)
    for s, targets in _selectors(goal):
        c = s.colour
        if c and c not in object_colours and (c in place_colours or c not in colours(set(targets))):
            missing.append(f"a {c} selection no object word asks for")
    pairs = set(pairwise(words))
    missing += _loose_drawers(words, goal)
    if _apart(words) and not _has_distinct(goal):
        missing.append("a placement apart ('different', 'separate', 'no two') the goal does not make")
    missing += _colour_bound(words, graph, sides["moved"])
    missing += _maximal(words, goal, graph, sides["moved"])
    missing += _counted(words, graph, sides["moved"])
    missing += _unspoken_places(words, graph, sides["target"])
    missing += _unasked(words, graph, _named(instruction, graph), sides)
    if sides["state"] and not any(w.startswith(_STATE_STEMS) for w in words) and not pairs & set(_STATE_PHRASES):
        missing.append("a state condition no open/close word asks for")
    if not sides["state"] and _toggle_request([_spelled(w) for w in tokenize(instruction)], graph):
        missing.append("an open/close request no state condition answers")
    return tuple(dict.fromkeys(missing))
