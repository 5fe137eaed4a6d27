"""Procedural task families: a goal over a random scene plus many phrasings of its instruction.

Far more families than GSR-bench's nine cells: placing, stacking, unstacking, sorting by colour or
kind, gathering, emptying, swapping, nested containers, lid boxes, drawers (including the drawer
rule), open/close and tidying.  Goals are name-explicit (selectors resolved on the initial scene)
so they mean the same at every step of a trajectory; the instructions keep the quantified wording
("every red cube"), i.e. two equivalent goal forms of one task.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass

from robosr.schema.graph import SceneGraph
from robosr.world.goals import Assignment, Condition, Goal, HasState, Located, NotLocated, Selector

SMALL = ("cube", "mug", "item", "book", "bowl", "plate")
RECEPTACLE = ("box", "lid_box", "drawer")
_PUT = ("put", "place", "move", "set", "drop")
_IN = ("in", "into", "inside")
_ON = ("on", "onto", "on top of")
_POLITE = ("{}.", "Please {}.", "Could you {}?", "I'd like you to {}.", "{}, please.", "Robot, {}.")
_KIND_PLURAL = {"cube": "cubes", "mug": "mugs", "item": "items", "book": "books", "bowl": "bowls"}


@dataclass(frozen=True, slots=True)
class FamilyTask:
    family: str
    goal: Goal
    instructions: tuple[str, ...]


def _small(g: SceneGraph) -> list[str]:
    return [n.id for n in g.nodes if n.category in SMALL and n.affordances.movable]


def _storable(g: SceneGraph) -> list[str]:
    """Small movable objects that go into drawers and lid boxes (cubes, mugs, items, books)."""
    return [x for x in _small(g) if g.node(x).category in ("cube", "mug", "item", "book")]


def _of(g: SceneGraph, cats: tuple[str, ...]) -> list[str]:
    return [n.id for n in g.nodes if n.category in cats]


def _located(g: SceneGraph, x: str) -> tuple[str, str] | None:
    loc = g.location(x)
    return (loc.relation, loc.object) if loc else None


def refs(g: SceneGraph, x: str) -> list[str]:
    """Unambiguous ways to name ``x``: by id, by colour + kind, by kind, by position or drawer level."""
    node = g.node(x)
    out = [x, f"the {x}"]
    kind = "lid box" if node.category == "lid_box" else node.category if node.category != "item" else x
    same_kind = [n for n in g.nodes if n.category == node.category]
    colours = node.colours
    if colours and len([n for n in same_kind if n.colours == colours]) == 1:
        out.append(f"the {' and '.join(colours)} {kind}")
        if node.category == "box":
            out += [f"the {colours[0]} bin", f"the {colours[0]} crate"]
        if node.category == "cube":
            out.append(f"the {colours[0]} block")
    if len(same_kind) == 1 and node.category not in ("item",):
        out.append(f"the {kind}")
    if node.category == "drawer":
        level = x.rsplit("_", 1)[-1]
        words = {"low": ("low", "bottom", "lowest"), "middle": ("middle", "centre"), "high": ("top", "upper", "high")}
        out += [f"the {w} drawer" for w in words.get(level, (level,))]
    loc = g.location(x)
    if loc is not None and loc.object != "table" and len([e for e in g.edges_to(loc.object, loc.relation)]) == 1 \
            and node.category != "item":
        out.append(f"the {kind} {'inside' if loc.relation == 'in' else 'on'} the {loc.object.replace('_', ' ')}")
    return out


_IMPERATIVE = {"put", "place", "move", "set", "drop", "store", "gather", "collect", "sort", "match", "separate",
               "unstack", "take", "clear", "remove", "empty", "swap", "exchange", "nest", "distribute", "open", "pull",
               "close", "shut", "leave", "tidy", "make"}


def _say(rng: random.Random, core: str) -> str:
    """Wrap an imperative core politely; statements just end with a period.  Names stay verbatim."""
    first = core.split(" ", 1)[0]
    s = rng.choice(_POLITE).format(core) if first in _IMPERATIVE else f"{core}."
    return s[0].upper() + s[1:] if s.split(" ", 1)[0].isalpha() else s


def _phrase_move(g: SceneGraph, rng: random.Random, xs: list[str], rel: str, y: str, n: int) -> tuple[str, ...]:
    out: set[str] = set()
    for _ in range(n * 3):
        xr = " and ".join(rng.choice(refs(g, x)) for x in xs)
        yr = rng.choice(refs(g, y)) if y != "table" else rng.choice(("the table", "table"))
        prep = rng.choice(_IN if rel == "in" else _ON)
        form = rng.random()
        if form < 0.6:
            core = f"{rng.choice(_PUT)} {xr} {prep} {yr}"
        elif form < 0.8:
            core = f"{yr} should {'contain' if rel == 'in' else 'carry'} {xr}"
        else:
            core = f"make sure {xr} {'end up' if len(xs) > 1 else 'ends up'} {prep} {yr}"
        out.add(_say(rng, core))
        if len(out) >= n:
            break
    return tuple(sorted(out))


def _phrases(rng: random.Random, cores: list[str], n: int) -> tuple[str, ...]:
    return tuple(sorted({_say(rng, rng.choice(cores)) for _ in range(n * 2)}))[:n]


Builder = Callable[[SceneGraph, random.Random, int], FamilyTask | None]


def place_in(g: SceneGraph, rng: random.Random, n: int) -> FamilyTask | None:
    xs = [x for x in _small(g) if g.node(x).category not in ("bowl", "plate")]
    ys = _of(g, RECEPTACLE)
    pairs = [(x, y) for x in xs for y in ys if _located(g, x) != ("in", y)]
    if not pairs:
        return None
    x, y = rng.choice(pairs)
    return FamilyTask("place_in", Goal((Located(x, "in", y),)), _phrase_move(g, rng, [x], "in", y, n))


def place_on(g: SceneGraph, rng: random.Random, n: int) -> FamilyTask | None:
    xs = _storable(g)
    ys = [y for y in _of(g, ("box", "lid_box", "book"))]
    pairs = [(x, y) for x in xs for y in ys if x != y and _located(g, x) != ("on", y)]
    if not pairs:
        return None
    x, y = rng.choice(pairs)
    return FamilyTask("stack_on", Goal((Located(x, "on", y),)), _phrase_move(g, rng, [x], "on", y, n))


def pair_place(g: SceneGraph, rng: random.Random, n: int) -> FamilyTask | None:
    xs = [x for x in _small(g) if g.node(x).category in ("cube", "mug", "item")]
    ys = _of(g, RECEPTACLE)
    if len(xs) < 2 or not ys:
        return None
    a, b = rng.sample(xs, 2)
    y = rng.choice(ys)
    if _located(g, a) == ("in", y) and _located(g, b) == ("in", y):
        return None
    goal = Goal((Located(a, "in", y), Located(b, "in", y)))
    return FamilyTask("rearrange_pair", goal, _phrase_move(g, rng, [a, b], "in", y, n))


def _colour_groups(g: SceneGraph, kinds: tuple[str, ...]) -> dict[str, list[str]]:
    groups: dict[str, list[str]] = {}
    for n in g.nodes:
        if n.category in kinds and len(n.colours) == 1:
            groups.setdefault(n.colours[0], []).append(n.id)
    return groups


def gather_colour(g: SceneGraph, rng: random.Random, n: int) -> FamilyTask | None:
    groups = {c: xs for c, xs in _colour_groups(g, ("cube",)).items() if len(xs) >= 2}
    ys = _of(g, RECEPTACLE)
    if not groups or not ys:
        return None
    c = rng.choice(sorted(groups))
    y = rng.choice(ys)
    xs = groups[c]
    if all(_located(g, x) == ("in", y) for x in xs):
        return None
    yr = refs(g, y)
    cores = [f"{rng.choice(_PUT)} every {c} cube {rng.choice(_IN)} {rng.choice(yr)}",
             f"{rng.choice(_PUT)} all the {c} {rng.choice(('cubes', 'blocks'))} {rng.choice(_IN)} {rng.choice(yr)}",
             f"gather the {c} cubes in {rng.choice(yr)}", f"collect all {c} blocks into {rng.choice(yr)}"]
    return FamilyTask("gather_colour", Goal(tuple(Located(x, "in", y) for x in xs)), _phrases(rng, cores, n))


def gather_kind(g: SceneGraph, rng: random.Random, n: int) -> FamilyTask | None:
    kind = rng.choice(("cube", "mug"))
    xs = _of(g, (kind,))
    ys = _of(g, RECEPTACLE)
    if len(xs) < 2 or not ys:
        return None
    y = rng.choice(ys)
    if all(_located(g, x) == ("in", y) for x in xs):
        return None
    p = _KIND_PLURAL[kind]
    cores = [f"{rng.choice(_PUT)} all the {p} {rng.choice(_IN)} {rng.choice(refs(g, y))}",
             f"every {kind} goes {rng.choice(_IN)} {rng.choice(refs(g, y))}",
             f"collect the {p} in {rng.choice(refs(g, y))}"]
    return FamilyTask("gather_kind", Goal(tuple(Located(x, "in", y) for x in xs)), _phrases(rng, cores, n))


def sort_colour(g: SceneGraph, rng: random.Random, n: int) -> FamilyTask | None:
    groups = _colour_groups(g, ("cube", "mug"))
    boxes = {g.node(b).colours[0]: b for b in _of(g, ("box", "lid_box")) if g.node(b).colours}
    matched = {c: xs for c, xs in groups.items() if c in boxes}
    if len(matched) < 2:
        return None
    conds = tuple(Located(x, "in", boxes[c]) for c, xs in sorted(matched.items()) for x in xs)
    cores = ["sort the objects by colour into the boxes of the same colour",
             "put each cube and mug into the box that matches its colour",
             "match colours: every object goes into the same-coloured box",
             "sort by colour, " + ", ".join(f"{c} things into the {c} box" for c in sorted(matched))]
    return FamilyTask("sort_colour", Goal(conds), _phrases(rng, cores, n))


def sort_kind(g: SceneGraph, rng: random.Random, n: int) -> FamilyTask | None:
    cubes, others = _of(g, ("cube",)), [x for x in _small(g) if g.node(x).category in ("mug", "item", "book")]
    ys = _of(g, RECEPTACLE)
    if not cubes or not others or len(ys) < 2:
        return None
    a, b = rng.sample(ys, 2)
    conds = tuple(Located(x, "in", a) for x in cubes) + tuple(Located(x, "in", b) for x in others)
    ra, rb = rng.choice(refs(g, a)), rng.choice(refs(g, b))
    cores = [f"sort by kind: cubes {rng.choice(_IN)} {ra}, everything else {rng.choice(_IN)} {rb}",
             f"put the cubes in {ra} and the other objects in {rb}",
             f"separate the blocks from the rest: blocks into {ra}, the rest into {rb}"]
    return FamilyTask("sort_kind", Goal(conds), _phrases(rng, cores, n))


def unstack(g: SceneGraph, rng: random.Random, n: int) -> FamilyTask | None:
    stacked = [b for b in _of(g, ("box", "lid_box")) if _located(g, b) not in (("on", "table"), None)]
    if not stacked:
        return None
    conds = tuple(Located(b, "on", "table") for b in stacked)
    cores = ["unstack the boxes so that every box stands on the table", "take the stacked box down to the table",
             "no box should sit on another box; put them on the table",
             f"put {' and '.join(stacked)} on the table"]
    return FamilyTask("unstack", Goal(conds), _phrases(rng, cores, n))


def clear_top(g: SceneGraph, rng: random.Random, n: int) -> FamilyTask | None:
    tops = [(e.subject, e.object) for e in g.edges if e.relation == "on" and e.object != "table"
            and g.get(e.object) is not None and g.node(e.object).category in ("box", "lid_box")]
    if not tops:
        return None
    x, y = rng.choice(tops)
    ry = rng.choice(refs(g, y))
    cores = [f"clear the top of {ry}", f"take everything off {ry}", f"nothing should be on top of {ry}",
             f"remove {rng.choice(refs(g, x))} from {ry}"]
    return FamilyTask("clear_top", Goal((NotLocated(Selector(names=(x,)), "on", y),)), _phrases(rng, cores, n))


def empty_container(g: SceneGraph, rng: random.Random, n: int) -> FamilyTask | None:
    full = [y for y in _of(g, RECEPTACLE + ("bowl",)) if g.edges_to(y, "in")]
    if not full:
        return None
    y = rng.choice(full)
    contents = tuple(e.subject for e in g.edges_to(y, "in"))
    ry = rng.choice(refs(g, y))
    cores = [f"empty {ry}", f"take everything out of {ry}", f"{ry} should be empty",
             f"remove all objects from {ry}"]
    return FamilyTask("empty_container", Goal((NotLocated(Selector(names=contents), "in", y),)),
                      _phrases(rng, cores, n))


def swap_contents(g: SceneGraph, rng: random.Random, n: int) -> FamilyTask | None:
    full = [y for y in _of(g, ("box", "lid_box")) if g.edges_to(y, "in")]
    if len(full) < 2:
        return None
    a, b = rng.sample(full, 2)
    conds = tuple(Located(e.subject, "in", b) for e in g.edges_to(a, "in")) + tuple(
        Located(e.subject, "in", a) for e in g.edges_to(b, "in"))
    ra, rb = rng.choice(refs(g, a)), rng.choice(refs(g, b))
    cores = [f"swap the contents of {ra} and {rb}", f"exchange what is in {ra} with what is in {rb}",
             f"everything in {ra} goes to {rb} and vice versa"]
    return FamilyTask("swap_contents", Goal(conds), _phrases(rng, cores, n))


def nested(g: SceneGraph, rng: random.Random, n: int) -> FamilyTask | None:
    bowls = _of(g, ("bowl",))
    cubes = _of(g, ("cube",))
    boxes = _of(g, ("box", "lid_box", "drawer"))
    if not bowls or not cubes or not boxes:
        return None
    bowl, cube, box = rng.choice(bowls), rng.choice(cubes), rng.choice(boxes)
    conds = (Located(cube, "in", bowl), Located(bowl, "in", box))
    rc, rb, rx = rng.choice(refs(g, cube)), rng.choice(refs(g, bowl)), rng.choice(refs(g, box))
    cores = [f"put {rc} in {rb}, and {rb} in {rx}", f"{rx} should hold {rb} with {rc} inside it",
             f"nest {rc} inside {rb} inside {rx}"]
    return FamilyTask("nested_containers", Goal(conds), _phrases(rng, cores, n))


def lid_store(g: SceneGraph, rng: random.Random, n: int) -> FamilyTask | None:
    lids = _of(g, ("lid_box",))
    xs = _storable(g)
    if not lids or not xs:
        return None
    lb, x = rng.choice(lids), rng.choice(xs)
    rl, rx = rng.choice(refs(g, lb)), rng.choice(refs(g, x))
    cores = [f"store {rx} in {rl} and close the lid", f"put {rx} into {rl}, then shut it",
             f"{rx} belongs in {rl}, closed"]
    return FamilyTask("lid_store", Goal((Located(x, "in", lb), HasState(lb, "closed"))), _phrases(rng, cores, n))


def drawer_store(g: SceneGraph, rng: random.Random, n: int) -> FamilyTask | None:
    drawers = _of(g, ("drawer",))
    xs = _storable(g)
    if not drawers or not xs:
        return None
    d, x = rng.choice(drawers), rng.choice(xs)
    rd, rx = rng.choice(refs(g, d)), rng.choice(refs(g, x))
    conds: tuple[Condition, ...] = (Located(x, "in", d), *(HasState(o, "closed") for o in drawers))
    cores = [f"put {rx} in {rd} and close all drawers", f"store {rx} in {rd}; leave the cabinet closed",
             f"{rx} goes into {rd}, with every drawer shut afterwards"]
    return FamilyTask("drawer_store", Goal(conds), _phrases(rng, cores, n))


def drawer_distinct(g: SceneGraph, rng: random.Random, n: int) -> FamilyTask | None:
    drawers = _of(g, ("drawer",))
    xs = _storable(g)
    if len(drawers) < 2 or len(xs) < 2:
        return None
    k = min(len(drawers), len(xs), 3)
    chosen = tuple(sorted(rng.sample(xs, k)))
    goal = Goal((Assignment(tuple(Selector(names=(x,)) for x in chosen), "in", tuple(drawers), True),))
    names = ", ".join(rng.choice(refs(g, x)) for x in chosen)
    cores = [f"put {names} into different drawers", f"each of {names} needs its own drawer",
             f"distribute {names} over the drawers, one per drawer"]
    return FamilyTask("drawer_distinct", goal, _phrases(rng, cores, n))


def toggle(g: SceneGraph, rng: random.Random, n: int) -> FamilyTask | None:
    openables = [x.id for x in g.nodes if x.affordances.openable]
    if not openables:
        return None
    z = rng.choice(openables)
    want = "closed" if g.node(z).state == "open" else "open"
    rz = refs(g, z)
    verb = ("open", "pull open") if want == "open" else ("close", "shut")
    cores = [f"{rng.choice(verb)} {rng.choice(rz)}", f"{rng.choice(rz)} should be {want}",
             f"leave {rng.choice(rz)} {want}"]
    return FamilyTask("open_close", Goal((HasState(z, want),)), _phrases(rng, cores, n))


def tidy_table(g: SceneGraph, rng: random.Random, n: int) -> FamilyTask | None:
    off = [x for x in _small(g) if _located(g, x) != ("on", "table")]
    if not off or len(off) > 4:
        return None
    cores = ["put every small object on the table", "take all cubes, mugs and items out and put them on the table",
             "everything loose should be lying on the table", "tidy up: all objects onto the table"]
    return FamilyTask("tidy_table", Goal(tuple(Located(x, "on", "table") for x in off)), _phrases(rng, cores, n))


def household(g: SceneGraph, rng: random.Random, n: int) -> FamilyTask | None:
    groceries = [x for x in ("milk", "ketchup", "popcorn", "yellow_book", "black_book") if x in g]
    ys = _of(g, ("drawer", "lid_box", "box"))
    if not groceries or not ys:
        return None
    y = rng.choice(ys)
    if all(_located(g, x) == ("in", y) for x in groceries):
        return None
    ry = rng.choice(refs(g, y))
    cores = [f"put the groceries and books away in {ry}", f"store {', '.join(groceries)} in {ry}",
             f"clear the household items into {ry}"]
    return FamilyTask("household_store", Goal(tuple(Located(x, "in", y) for x in groceries)),
                      _phrases(rng, cores, n))


FAMILIES: dict[str, Builder] = {
    "place_in": place_in, "stack_on": place_on, "rearrange_pair": pair_place, "gather_colour": gather_colour,
    "gather_kind": gather_kind, "sort_colour": sort_colour, "sort_kind": sort_kind, "unstack": unstack,
    "clear_top": clear_top, "empty_container": empty_container, "swap_contents": swap_contents,
    "nested_containers": nested, "lid_store": lid_store, "drawer_store": drawer_store,
    "drawer_distinct": drawer_distinct, "open_close": toggle, "tidy_table": tidy_table,
    "household_store": household,
}
"""Family name -> builder (keys are the family names written to the ``family`` column)."""
