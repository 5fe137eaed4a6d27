"""From an instruction to a domain goal, with the domain's own vocabulary (the ``goal-planner`` agent).

Noun phrases resolve on the observed scene: ``[the] [colour] noun`` where the noun is a
category present in the scene (``lid box`` -> ``lid_box``; a plural picks every such object, a
singular must pick exactly one) or an object name with spaces for underscores.  Clauses are
split on ``and`` (a clause without a verb inherits the previous one) and read as:

* ``put X next to|beside Y`` -> ``adjacent(X, Y)``, and Y stays where it is;
* ``put X upon|on Y into|in Z`` -> ``on(X, Y) & in(Y, Z)`` (stacking);
* ``put X in|into|inside Y`` / ``on|onto|upon Y`` -> ``in``/``on`` for each X;
* ``set the table with A and B in order`` -> a sequence on the surface the domain places
  ``place_ordered`` onto (``seq(on, placemat: *A < *B)``);
* ``open|close X`` (``the lid``/``it``: the last openable named) -> ``open(X)`` / ``!open(X)``;
* ``fill X`` / ``make ... (coffee|tea|a drink) in X`` -> ``filled(X)`` where the domain has it.

Anything else is an :class:`~robosr.errors.InstructionError` naming the words it could not read.
"""

from __future__ import annotations

import re
from typing import Any

from robosr.domains import spec as S
from robosr.domains.goals import DGoal, ground_goal
from robosr.domains.world import DomainWorld, DState
from robosr.errors import InstructionError

_PUT = r"(?:put|move|place|set|stack)"
_PREP = {"in": "in", "into": "in", "inside": "in", "on": "on", "onto": "on", "upon": "on", "to": "on"}


class _Reader:
    def __init__(self, world: DomainWorld, state: DState) -> None:
        self.world = world
        self.state = state
        self.nouns: dict[str, tuple[str, bool]] = {}  # phrase -> (category, plural)
        for nd in world.nodes:
            words = nd.category.replace("_", " ")
            self.nouns[words] = (nd.category, False)
            self.nouns[words + ("es" if words.endswith(("s", "x", "sh", "ch")) else "s")] = (nd.category, True)
        self.last_openable: str | None = None

    def objects(self, phrase: str) -> tuple[list[str], bool]:
        p = re.sub(r"^(?:the|a|an|all|every|each|me)\s+", "", phrase.strip())
        p = re.sub(r"^(?:the|a|an)\s+", "", p)
        by_name = [n for n in self.world.names if n.replace("_", " ") == p or n == p]
        if by_name:
            return self._seen(by_name), False
        colour = None
        words = p.split()
        if len(words) > 1 and any(words[0] in nd.colours for nd in self.world.nodes):
            colour, p = words[0], " ".join(words[1:])
        if p not in self.nouns:
            raise InstructionError(f"cannot resolve {phrase!r}: no object or category of the scene is called {p!r}")
        cat, plural = self.nouns[p]
        hits = [nd.id for nd in self.world.nodes if nd.category == cat and (colour is None or colour in nd.colours)]
        if not hits:
            raise InstructionError(f"cannot resolve {phrase!r}: no {colour + ' ' if colour else ''}{cat} in the scene")
        if not plural and len(hits) > 1:
            raise InstructionError(f"{phrase!r} is ambiguous: {hits}")
        return self._seen(hits), plural

    def _seen(self, names: list[str]) -> list[str]:
        for n in names:
            if self.world.affords(n, "openable"):
                self.last_openable = n
        return names

    def one(self, phrase: str) -> str:
        names, _ = self.objects(phrase)
        if len(names) != 1:
            raise InstructionError(f"{phrase!r} names {len(names)} objects; expected one")
        return names[0]

    def ordered_target(self) -> str:
        cats: set[str] = set()
        for sch in self.world.domain.actions:
            for e in sch.effects:
                if isinstance(e, S.Cases):
                    for c in e.cases:
                        if any(isinstance(d, S.Place) and d.ordered for d in c.do):
                            cats |= {x for w in c.when if isinstance(w, S.CategoryIs) for x in w.categories}
        hits = [nd.id for nd in self.world.nodes if nd.category in cats]
        if len(hits) != 1:
            raise InstructionError(f"an ordered placement needs one surface that records order, found {hits}")
        return hits[0]


def interpret(instruction: str, world: DomainWorld, state: DState | None = None) -> DGoal:
    """The goal ``instruction`` asks for, grounded on ``world`` (names resolved on ``state``)."""
    st = world.initial if state is None else state
    r = _Reader(world, st)
    text = re.sub(r"[.,!?;]", " ", instruction.lower())
    text = re.sub(r"\b(?:please|now|for me)\b", " ", text)
    text = re.sub(r"\s+", " ", text).strip()
    parts: list[Any] = []
    m = re.fullmatch(r"(?:set|lay) the table with (.+?) and (.+?) in (?:that )?order", text)
    if m:
        first, _ = r.objects(m[1])
        second, _ = r.objects(m[2])
        parts.append({"sequence": {"rel": "on", "target": r.ordered_target(), "order": [first, second]}})
        return ground_goal({"all": parts}, world, "instruction")
    verb = None
    for clause in re.split(r"\s+and\s+", text):
        mv = re.match(rf"^({_PUT}|open|close|fill|make)\b\s*(.*)$", clause)
        if mv:
            verb, rest = mv[1], mv[2]
        elif verb is not None:
            rest = clause
        else:
            raise InstructionError(f"cannot read {clause!r}: expected put/move/place, open, close, fill or make")
        parts += _clause(r, verb, rest, clause)
    if not parts:
        raise InstructionError(f"no goal in {instruction!r}")
    return ground_goal({"all": parts}, world, "instruction")


def _clause(r: _Reader, verb: str, rest: str, clause: str) -> list[Any]:
    if verb in ("open", "close"):
        z = r.last_openable if rest in ("it", "the lid", "lid", "its lid") else r.one(rest)
        if z is None:
            raise InstructionError(f"{clause!r}: nothing openable was named before")
        return [["open", z]] if verb == "open" else [{"not": ["open", z]}]
    if verb in ("fill", "make"):
        if "filled" not in r.world.domain.states:
            raise InstructionError(f"{clause!r}: domain {r.world.domain.name!r} has no 'filled' state")
        m = re.fullmatch(r"(?:me )?(?:an? )?(?:coffee|tea|drink|cup of coffee)? ?(?:in|into) (.+)", rest) \
            if verb == "make" else re.fullmatch(r"(.+?)(?: with (?:coffee|tea|water))?", rest)
        if not m:
            raise InstructionError(f"cannot read {clause!r}: expected 'make a coffee in X' or 'fill X'")
        return [["filled", x] for x in r.objects(m[1])[0]]
    m = re.fullmatch(r"(.+?) (?:next to|beside) (.+)", rest)
    if m:
        xs, y = r.objects(m[1])[0], r.one(m[2])
        where = r.world.location(r.state, y)
        keep = [[where[0], y, where[1]]] if where is not None and where[1] != "hand" else []
        return [["adjacent", x, y] for x in xs] + keep
    m = re.fullmatch(r"(.+?) (?:upon|on|onto) (.+?) (?:into|in|inside) (.+)", rest)
    if m:
        xs, y, z = r.objects(m[1])[0], r.one(m[2]), r.one(m[3])
        return [["on", x, y] for x in xs] + [["in", y, z]]
    m = re.fullmatch(r"(.+?) (in|into|inside|on|onto|upon|to) (.+)", rest)
    if m:
        xs, target = r.objects(m[1])[0], r.one(m[3])
        return [[_PREP[m[2]], x, target] for x in xs]
    raise InstructionError(f"cannot read {clause!r}: expected 'X in|on|next to Y'")


__all__ = ["interpret"]
