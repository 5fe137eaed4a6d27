"""The GSR-bench command language: ``move X in|into|on|to|upon Y``, ``open Z``, ``close Z``.

``put`` is a synonym of ``move``; ``into`` means ``in``; ``to``/``upon`` mean
``on``.  Parsing is about text only; whether the names exist is the world
model's business (:meth:`robosr.world.model.World.resolve`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from enum import StrEnum

from robosr.errors import CommandParseError


class Verb(StrEnum):
    MOVE = "move"
    OPEN = "open"
    CLOSE = "close"


class Prep(StrEnum):
    IN = "in"
    ON = "on"


MOVE_VERBS = ("move", "put")
PREPOSITIONS: dict[str, Prep] = {"in": Prep.IN, "into": Prep.IN, "on": Prep.ON, "to": Prep.ON, "upon": Prep.ON}


@dataclass(frozen=True, slots=True)
class Command:
    """A parsed command with names as written (state suffixes stripped)."""

    verb: Verb
    obj: str
    target: str | None = None
    prep: Prep | None = None
    written_prep: str | None = None  # the preposition as the agent wrote it

    def __str__(self) -> str:
        return format_command(self)

    @staticmethod
    def move(obj: str, target: str, prep: Prep | str = Prep.IN) -> Command:
        p = prep if isinstance(prep, Prep) else PREPOSITIONS[prep]
        return Command(Verb.MOVE, obj, target, p)

    @staticmethod
    def open(obj: str) -> Command:
        return Command(Verb.OPEN, obj)

    @staticmethod
    def close(obj: str) -> Command:
        return Command(Verb.CLOSE, obj)


def format_command(cmd: Command) -> str:
    """Canonical text: ``move red_cube1 in blue_box``, ``move x to table``, ``open z``."""
    if cmd.verb is Verb.MOVE:
        if cmd.target == "table":
            return f"move {cmd.obj} to table"
        assert cmd.prep is not None
        return f"move {cmd.obj} {cmd.prep.value} {cmd.target}"
    return f"{cmd.verb.value} {cmd.obj}"


_NAME = r"[A-Za-z0-9_/\-]+(?:\((?:open|closed)\))?"
_MOVE = re.compile(rf"^(?P<verb>move|put)\s+(?:the\s+)?(?P<x>{_NAME})\s+(?P<prep>in|into|on|to|upon)\s+"
                   rf"(?:the\s+)?(?P<y>{_NAME})$")
_TOGGLE = re.compile(rf"^(?P<verb>open|close)\s+(?:the\s+)?(?P<z>{_NAME})$")
_ACTION_PREFIX = re.compile(r"^\s*(?:[-*>]\s*)?(?:\*\*)?action(?:\*\*)?\s*:\s*(?:\*\*)?\s*", re.IGNORECASE)
_STATE_SUFFIX = re.compile(r"\((?:open|closed)\)$")


def _clean_name(name: str) -> str:
    return _STATE_SUFFIX.sub("", name)


def parse_command(text: str) -> Command:
    """Parse one command; raises :class:`CommandParseError` naming what is wrong.

    Case, surrounding whitespace, backticks/quotes, a trailing period and an
    ``Action:`` prefix are tolerated; names are kept as written (lower-cased).
    """
    if not isinstance(text, str):
        raise CommandParseError(repr(text), "a command must be a string")
    s = _ACTION_PREFIX.sub("", text.strip())
    s = s.strip().strip("`'\"").strip().rstrip(".;!").strip().strip("`'\"").strip()
    s = re.sub(r"\s+", " ", s).lower()
    if not s:
        raise CommandParseError(text, "empty command")
    m = _MOVE.match(s)
    if m:
        prep_word = m["prep"]
        return Command(Verb.MOVE, _clean_name(m["x"]), _clean_name(m["y"]), PREPOSITIONS[prep_word], prep_word)
    m = _TOGGLE.match(s)
    if m:
        return Command(Verb(m["verb"]), _clean_name(m["z"]))
    first = s.split(" ", 1)[0]
    if first in MOVE_VERBS:
        raise CommandParseError(text, "expected 'move X in|into|on|to|upon Y'")
    if first in ("open", "close"):
        raise CommandParseError(text, f"expected '{first} Z' with one object name")
    raise CommandParseError(text, f"unknown verb {first!r}; expected move, put, open or close")


_ACTION_LINE = re.compile(r"(?:^|\b)action\s*:\s*(.+)$", re.IGNORECASE)


def extract_command(reply: str) -> str | None:
    """The command text of a model reply: the first line matching ``Action: <command>``
    (prefix optional), as GSR-bench's reference agent does; ``None`` if no line parses."""
    lines = [ln.strip() for ln in reply.splitlines() if ln.strip()]
    for ln in lines:
        m = _ACTION_LINE.search(ln)
        if m:
            candidate = m.group(1).strip()
            try:
                parse_command(candidate)
                return candidate
            except CommandParseError:
                continue
    for ln in lines:
        try:
            parse_command(ln)
            return ln
        except CommandParseError:
            continue
    return None
