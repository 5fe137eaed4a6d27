"""The ``gsr`` semantics profile: GSR-bench's validator, simulator effects and reply parser, bug for bug.

Each function here reproduces what the benchmark's own code does (FORMAT.md
§3-§4, checked line by line against ``shared/gsr/conformance``); where the
benchmark's behaviour depends on its physics engine, the deterministic reading
fixed in the conformance README is used:

* the validator's rule order (1-11) without robosr's extra rules, and its
  quirks: ``table`` is not a movable source; a cube ``(on)`` any object but the
  table counts as inside a container covered by itself (rule 2);
* effects: ``on``/``to``/``upon`` an open-top container (box, open lid box,
  open drawer, bowl, plate) ends ``X(in)Y``; ``in`` a non-container, into a
  full drawer (8) or a full bowl/plate (1) changes nothing and never signals
  completion (:attr:`Note.NO_EFFECT`); onto a non-container asset or the
  cabinet the object ends ``(out)table``, and a box put anywhere but the table
  ends ``(out)table`` — no completion signal while anything is ``(out)``
  (:attr:`Note.NO_COMPLETION`: the step times out); a moved bowl or plate
  leaves its contents on the table; a box holds 7 (the 8th goes to the table);
* commands the validator accepts but the executor cannot carry out at all
  (moving furniture or a drawer part, an object onto itself) change nothing and
  never complete — the executor has nothing to move.

The validator's text reader (:func:`parse_validator_command`) and the
reference agent's reply parser (:func:`reply_command`) are separate, as in the
benchmark: the reply parser runs first, then the validator reads its output.
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING

from robosr.errors import CommandParseError
from robosr.world.commands import PREPOSITIONS, Command, Verb

if TYPE_CHECKING:
    from robosr.world.model import Outcome, State, World

BOX_CAPACITY = 7
DRAWER_CAPACITY = 8
DISH_CAPACITY = 1
MAX_CUBES = 10

BOX_KINDS = frozenset({"box", "lid_box"})
DISH_KINDS = frozenset({"bowl", "plate"})

# -- text --------------------------------------------------------------------------------------
_V_NAME = r"[\w/-]+"
_V_MOVE = re.compile(rf"(?:action type \d+:\s*)?(?P<verb>move|put)\s+(?P<x>{_V_NAME})\s+"
                     rf"(?P<prep>in|into|on|to|upon)\s+(?P<y>{_V_NAME})", re.ASCII)
_V_TOGGLE = re.compile(rf"(?:action type \d+:\s*)?(?P<verb>open|close)\s+(?P<z>{_V_NAME})", re.ASCII)


def parse_validator_command(text: str) -> Command:
    """Read ``text`` as GSR-bench's action validator does.

    Lower-cased and stripped; ``move|put X in|into|on|to|upon Y`` or
    ``open|close Z`` must start the text (an ``action type N:`` prefix is
    allowed) and anything after the last name is ignored, so ``the`` is read
    as a name and ``Action:`` prefixes, backticks, quotes and ``(open)``
    suffixes make it unparseable.  Raises :class:`CommandParseError`
    (the validator's "Cannot parse action").
    """
    if not isinstance(text, str):
        raise CommandParseError(repr(text), "a command must be a string")
    s = text.strip().lower()
    m = _V_MOVE.match(s)
    if m:
        prep = m["prep"]
        return Command(Verb.MOVE, m["x"], m["y"], PREPOSITIONS[prep], prep)
    m = _V_TOGGLE.match(s)
    if m:
        return Command(Verb(m["verb"]), m["z"])
    raise CommandParseError(text, "Cannot parse action (GSR-bench validator)")


_THINK = re.compile(r"<think>.*?</think>", re.DOTALL)
_R_NAME = r"[\w/-]+"
_R_MOVE = re.compile(rf"(?:Action:\s*)?(?P<verb>move|put|Put)\s+(?P<x>{_R_NAME})\s+(?P<prep>on|in|into|to)\s+"
                     rf"(?P<y>{_R_NAME})[ .]*")
_R_TOGGLE = re.compile(rf"(?:Action:\s*)?(?P<verb>open|close)\s+(?P<z>{_R_NAME})[ .]*")
_BARE_DRAWER = re.compile(r"drawer_(?:low|middle|high)")


def _expand(name: str) -> str:
    return f"short_cabinet/{name}" if _BARE_DRAWER.fullmatch(name) else name


def reply_command(reply: str) -> str | None:
    """The command GSR-bench's reference agent executes for ``reply``, or ``None`` (the episode ends).

    ``<think>`` blocks are removed; the reply is split on commas, then on
    newlines, and every stripped piece is tried in order: the first that fully
    matches ``[Action:] (move|put|Put) X (on|in|into|to) Y`` or
    ``[Action:] (open|close) Z`` (only spaces or dots after) is the command,
    with ``put`` read as ``move`` and a bare ``drawer_low|middle|high``
    expanded to ``short_cabinet/drawer_…``.  Verbs are case-sensitive and
    ``upon`` is not accepted.
    """
    if not isinstance(reply, str):
        return None
    text = _THINK.sub("", reply)
    for part in text.split(","):
        for piece in part.split("\n"):
            p = piece.strip()
            m = _R_MOVE.fullmatch(p)
            if m:
                return f"move {_expand(m['x'])} {m['prep']} {_expand(m['y'])}"
            m = _R_TOGGLE.fullmatch(p)
            if m:
                return f"{m['verb']} {_expand(m['z'])}"
    return None


# -- rules and effects -------------------------------------------------------------------------
def move(world: World, state: State, x: int, y: int, rel: int) -> Outcome:
    """Validate and execute ``move x rel y`` as GSR-bench's validator and simulator do."""
    from robosr.world.model import IN, ON, OUT, Note, Outcome, Reason, State

    names, loc, n, table = world.names, state.loc, world.n, world.table
    lx = loc[x]
    px = lx >> 2 if lx >= 0 else -1
    rx = lx & 3 if lx >= 0 else -1
    held = 0 <= px < n and px != table
    if world.is_cube[x] and held:
        if rx == ON:  # validator quirk: a cube on an object is "in a container covered by itself"
            return Outcome(False, state, Reason.CUBE_IN_COVERED_CONTAINER,
                           (("x", names[x]), ("p", names[px]), ("b", names[x])))
        if rx == IN:
            cover = world.on_top(state, px)
            if cover >= 0:
                return Outcome(False, state, Reason.CUBE_IN_COVERED_CONTAINER,
                               (("x", names[x]), ("p", names[px]), ("b", names[cover])))
    top = world.on_top(state, x)
    if top >= 0:
        return Outcome(False, state, Reason.OBJECT_COVERED, (("x", names[x]), ("b", names[top])))
    if held and rx == IN:
        if world.openable[px] and not state.opened >> px & 1:
            return Outcome(False, state, Reason.SOURCE_CLOSED, (("x", names[x]), ("p", names[px])))
        cover = world.on_top(state, px)
        if cover >= 0:
            return Outcome(False, state, Reason.SOURCE_COVERED,
                           (("x", names[x]), ("p", names[px]), ("b", names[cover])))
        if world.is_drawer[px]:
            b = world.drawer_blocker(state, px)
            if b >= 0:
                return Outcome(False, state, Reason.SOURCE_DRAWER_BLOCKED,
                               (("x", names[x]), ("p", names[px]), ("b", names[b])))
    if y == table:
        if lx == table * 4 + ON:
            return Outcome(False, state, Reason.ALREADY_THERE, (("x", names[x]), ("y", names[y]), ("rel", "on")))
    else:
        if world.is_container[x] and world.is_container[y]:
            return Outcome(False, state, Reason.CONTAINER_INTO_CONTAINER, (("x", names[x]), ("y", names[y])))
        if world.cube_or_mug_name[y]:
            return Outcome(False, state, Reason.TARGET_IS_CUBE_OR_MUG, (("y", names[y]),))
        b = world.on_top(state, y)
        if b >= 0:
            return Outcome(False, state, Reason.TARGET_COVERED, (("y", names[y]), ("b", names[b])))
        if world.closable_target[y] and not state.opened >> y & 1:
            return Outcome(False, state, Reason.TARGET_CLOSED, (("y", names[y]),))
        if world.is_drawer[y]:
            b = world.drawer_blocker(state, y)
            if b >= 0:
                return Outcome(False, state, Reason.TARGET_DRAWER_BLOCKED, (("y", names[y]), ("b", names[b])))
        if world.is_cube[x]:
            code_in = y * 4 + IN
            if sum(1 for j, c in enumerate(loc) if c == code_in and world.is_cube[j]) >= MAX_CUBES:
                return Outcome(False, state, Reason.TARGET_FULL, (("y", names[y]),))
        if lx == y * 4 + rel:
            return Outcome(False, state, Reason.ALREADY_THERE,
                           (("x", names[x]), ("y", names[y]), ("rel", "in" if rel == IN else "on")))
    # -- accepted: what the simulator does ------------------------------------------------------
    no_effect = Outcome(True, state, note=Note.NO_EFFECT)
    if not world.movable[x] or x == y:
        return no_effect
    kind = world.category
    if y == table:
        code = table * 4 + ON
    elif kind[x] in BOX_KINDS:
        code = table * 4 + OUT  # a box anywhere but the table: the analyser has no edge for it
    elif rel == IN:
        ky = kind[y]
        held_in = loc.count(y * 4 + IN)
        if ky in BOX_KINDS:
            code = table * 4 + ON if held_in >= BOX_CAPACITY else y * 4 + IN
        elif ky == "drawer":
            if held_in >= DRAWER_CAPACITY:
                return no_effect
            code = y * 4 + IN
        elif ky in DISH_KINDS:
            if held_in >= DISH_CAPACITY:
                return no_effect
            code = y * 4 + IN
        else:
            return no_effect  # "Target must be a box, bowl, or plate"
    else:
        ky = kind[y]
        if ky in BOX_KINDS or ky in DISH_KINDS or ky == "drawer":
            code = y * 4 + (ON if ky == "lid_box" and not state.opened >> y & 1 else IN)
        else:
            code = table * 4 + OUT  # dropped onto an asset or the cabinet: unsupported
    new = list(loc)
    new[x] = code
    if kind[x] in DISH_KINDS:
        dish_in = x * 4 + IN
        for j, c in enumerate(loc):
            if c == dish_in:
                new[j] = table * 4 + ON  # only boxes carry their contents
    out_state = State(tuple(new), state.opened)
    if any(c >= 0 and c & 3 == OUT for c in new):
        return Outcome(True, out_state, note=Note.NO_COMPLETION)
    return Outcome(True, out_state)


def divergence(world: World, state: State, x: int, y: int, rel: int) -> str | None:
    """The documented class in which ``gsr`` and ``robosr`` may disagree on ``move x rel y``, or ``None``.

    Outside these classes both profiles must give the same outcome (a property test checks it).
    """
    from robosr.world.model import IN, ON, OUT

    kind = world.category
    loc = state.loc
    if any(c >= 0 and c & 3 == OUT for c in loc):
        return "unsupported_object_present"
    if not world.movable[x] or x == y:
        return "immovable_or_self"
    lx = loc[x]
    if world.is_cube[x] and lx >= 0 and lx & 3 == ON and (lx >> 2) not in (world.table, world.n):
        return "cube_on_object_quirk"
    if y == world.table:
        return "bowl_plate_contents" if kind[x] in DISH_KINDS and any(c == x * 4 + IN for c in loc) else None
    if kind[x] in BOX_KINDS:
        return "box_off_table"
    if kind[x] in DISH_KINDS and any(c == x * 4 + IN for c in loc):
        return "bowl_plate_contents"
    if rel == ON and (kind[y] in BOX_KINDS or kind[y] in DISH_KINDS or kind[y] == "drawer"):
        return "on_open_top_container"
    if rel == ON:
        return "on_non_container"
    if kind[y] not in BOX_KINDS and kind[y] not in DISH_KINDS and kind[y] != "drawer":
        return "in_non_container"
    if kind[y] == "drawer" or kind[y] in DISH_KINDS:
        cap = DRAWER_CAPACITY if kind[y] == "drawer" else DISH_CAPACITY
        if loc.count(y * 4 + IN) >= cap:
            return "full_drawer_or_dish"
    c = loc[y]
    depth = 0
    while c >= 0 and depth < world.n:
        p = c >> 2
        if p == x:
            return "into_own_contents"
        if p >= world.n:
            break
        c = loc[p]
        depth += 1
    return None


__all__ = ["BOX_CAPACITY", "DISH_CAPACITY", "DRAWER_CAPACITY", "divergence", "move", "parse_validator_command",
           "reply_command"]
