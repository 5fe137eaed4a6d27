"""The goal text language: parse, render and ground robosr goals written as text.

The grammar lives once, in ``goal.lark`` next to this module (EBNF, lark dialect; it is also the
grammar that constrains the trained goal parser's decoding).  :func:`parse_goal_text` is strict:
a syntax error is a :class:`GoalSyntaxError` naming the offending token, its line/column and the
tokens the grammar expected there.  :func:`render_goal` is deterministic and inverse to parsing
(``parse_goal_text(render_goal(g)) == g`` up to ``Goal.description``, which the text does not carry).

Grounding (:func:`robosr.world.goal_ground.ground_names`) checks a parsed goal against an observed scene graph and reports
*every* name that does not exist, is ambiguous (``drawer_low`` when two cabinets have one) or is
used wrongly (a state on something that cannot open), as :class:`GroundingProblem` records inside a
:class:`GoalGroundingError`; unique suffixes (``drawer_low`` -> ``short_cabinet/drawer_low``) are
completed.  :func:`robosr.world.goal_ground.compact_goal` rewrites explicit name lists as the shortest equivalent selector
(``every red cube``) on a given scene -- the form a language model is taught to write.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass, replace
from enum import StrEnum
from importlib import resources
from typing import Any

from robosr.errors import GoalError
from robosr.world.goals import AnyOf, Assignment, Condition, Goal, HasState, Located, NotLocated, Selector, Subject

__all__ = ["GoalGroundingError", "GoalSyntaxError", "GroundingProblem", "ProblemKind", "goal_grammar",
           "only_conditions", "parse_goal_text", "render_goal", "ONLY_EXCLUDED_CATEGORIES"]

# "only": the other objects that must stay out of an assignment's targets (the parts of the furniture aside)
ONLY_EXCLUDED_CATEGORIES = ("drawer", "cabinet")
RESERVED = frozenset({"every", "each", "any", "one"})


class GoalSyntaxError(GoalError):
    """Goal text that is not in the grammar: names the token, where it is and what was expected."""

    def __init__(self, text: str, token: str, line: int, column: int, expected: Sequence[str]) -> None:
        self.text, self.token, self.line, self.column = text, token, line, column
        self.expected = tuple(sorted(expected))
        where = f"line {line}, column {column}"
        got = f"unexpected {token!r}" if token else "unexpected end of goal text"
        super().__init__(f"goal text, {where}: {got}; expected one of {', '.join(self.expected) or '(nothing)'}")


class ProblemKind(StrEnum):
    UNKNOWN_NAME = "unknown_name"  # no node is called that (nor ends with /that)
    AMBIGUOUS_NAME = "ambiguous_name"  # several nodes end with /that
    NOT_OPENABLE = "not_openable"  # a state on something without one
    NOT_MOVABLE = "not_movable"  # a fixed object as a subject
    EMPTY_SELECTION = "empty_selection"  # "every green mug" in a scene without one
    NOT_A_CONTAINER = "not_a_container"  # "x in red_cube1": nothing goes in a cube
    TOO_FEW_TARGETS = "too_few_targets"  # three groups "in distinct" two drawers, or "in one of {}"


@dataclass(frozen=True, slots=True)
class GroundingProblem:
    kind: ProblemKind
    name: str
    candidates: tuple[str, ...] = ()

    def describe(self) -> str:
        if self.kind is ProblemKind.AMBIGUOUS_NAME:
            return f"{self.name!r} is ambiguous: it could be {', '.join(self.candidates)}"
        if self.kind is ProblemKind.UNKNOWN_NAME:
            return f"{self.name!r} is not in the scene"
        if self.kind is ProblemKind.NOT_OPENABLE:
            return f"{self.name!r} cannot be opened or closed"
        if self.kind is ProblemKind.NOT_MOVABLE:
            return f"{self.name!r} is fixed in place and cannot be moved"
        if self.kind is ProblemKind.NOT_A_CONTAINER:
            return f"{self.name!r} is not a container: nothing can be put in it"
        if self.kind is ProblemKind.TOO_FEW_TARGETS:
            if self.name == "{}":
                return "a set of places to go to is empty: it cannot be met"
            return (f"{len(self.candidates)} groups must go to distinct places among {self.name}, which has "
                    f"fewer: it cannot be met")
        return f"{self.name!r} selects nothing in the scene"


class GoalGroundingError(GoalError):
    """A goal that does not fit the scene; ``problems`` lists every problem found."""

    def __init__(self, problems: Sequence[GroundingProblem]) -> None:
        self.problems = tuple(problems)
        super().__init__("goal does not fit the scene: " + "; ".join(p.describe() for p in self.problems))


# -- parsing ------------------------------------------------------------------------------------------------------
def goal_grammar() -> str:
    """The grammar text (lark EBNF), shared by the parser and constrained decoding."""
    return resources.files("robosr.world").joinpath("goal.lark").read_text(encoding="utf-8")


@functools.cache
def _parser() -> Any:
    from lark import Lark

    return Lark(goal_grammar(), parser="lalr", lexer="contextual", maybe_placeholders=True)


_TERMINAL_TEXT = {"REL": "in|on|at", "STATE": "open|closed", "NAME": "a name", "KIND": "a category",
                  "COLOUR": "a colour", "_NL": "a new line", "SEMICOLON": "';'", "LBRACE": "'{'", "RBRACE": "'}'",
                  "LPAR": "'('", "RPAR": "')'", "COMMA": "','", "DISTINCT": "distinct", "ONLY": "only",
                  "$END": "the end"}


def _expected_text(names: Sequence[str]) -> list[str]:
    out = []
    for n in names:
        if n in _TERMINAL_TEXT:
            out.append(_TERMINAL_TEXT[n])
        elif n.startswith("_") and n[1:].isupper():  # a keyword
            out.append(repr(n[1:].lower()))
        elif n.startswith("__ANON") or n.isupper():
            out.append(repr(n.lower()))
        else:
            out.append(n)
    return sorted(set(out))


def parse_goal_text(text: str) -> Goal:
    """Parse goal text (strict); see the module docstring and ``goal.lark``."""
    return Goal(_expand(_parse_tree(text)))


def _parse_tree(text: str) -> list[Any]:
    from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

    parser = _parser()
    try:
        tree = parser.parse(text)
    except UnexpectedToken as e:
        token = getattr(e, "token", None)
        tok = "" if token is None or token.type == "$END" else str(token)
        expected = _literal_names(parser, e.expected)
        raise GoalSyntaxError(text, tok, e.line if e.line != -1 else _last_line(text), e.column, expected) from None
    except UnexpectedCharacters as e:
        expected = _literal_names(parser, e.allowed or set())
        raise GoalSyntaxError(text, text[e.pos_in_stream:e.pos_in_stream + 1], e.line, e.column, expected) from None
    except UnexpectedEOF as e:
        raise GoalSyntaxError(text, "", _last_line(text), 0, _literal_names(parser, e.expected)) from None
    except UnexpectedInput as e:  # pragma: no cover - the three above are all lark raises for LALR
        raise GoalSyntaxError(text, "", getattr(e, "line", 0), getattr(e, "column", 0), ()) from None
    return [_cond(c) for c in tree.children]


def _last_line(text: str) -> int:
    return text.count("\n") + 1


def _literal_names(parser: Any, names: Any) -> list[str]:
    out = []
    by_name = {t.name: t for t in parser.terminals}
    for n in names:
        t = by_name.get(n)
        if t is not None and t.pattern.type == "str":
            out.append(repr(t.pattern.value))
        else:
            out.append(n)
    return _expected_text(out)


def _names(tree: Any) -> tuple[str, ...]:
    return tuple(str(c) for c in tree.children if c is not None)


def _subject(node: Any) -> Subject:
    from lark import Token

    if isinstance(node, Token):
        return str(node)
    if node.data == "nameset":
        return Selector(names=_names(node))
    colour, kind, *mods = node.children
    cats = () if str(kind) == "object" else tuple(str(kind).split("/"))
    sel = Selector(categories=cats, colour=str(colour) if colour is not None else None)
    for m in mods:
        if m.data == "family":
            if sel.family is not None:
                raise GoalError(f"selector {sel.describe()!r} names two families")
            sel = replace(sel, family=str(m.children[0]))
        elif m.data == "initially":
            if sel.located is not None:
                raise GoalError(f"selector {sel.describe()!r} has two 'initially' locations")
            sel = replace(sel, located=(str(m.children[0]), str(m.children[1])))
        elif m.data == "except_colour":
            sel = replace(sel, exclude_colours=sel.exclude_colours + (str(m.children[0]),))
        elif m.data == "except_kind":
            sel = replace(sel, exclude_categories=sel.exclude_categories + tuple(str(m.children[0]).split("/")))
        else:
            sel = replace(sel, exclude=sel.exclude + _names(m.children[0]))
    return sel


def _cond(node: Any) -> Any:
    kind = node.data
    ch = node.children
    if kind in ("located", "not_located"):
        subject, rel, target = ch
        tgt = str(target) if not hasattr(target, "data") else _names(target.children[0])
        cls = Located if kind == "located" else NotLocated
        return cls(_subject(subject), str(rel), tgt)
    if kind == "state":
        return HasState(str(ch[0]), str(ch[1]))
    if kind == "any_of":
        return AnyOf(tuple(Goal(_expand([_cond(c) for c in alt.children])) for alt in ch))
    only = kind == "assignment" and ch[-1] is not None
    body = ch[:-1] if kind == "assignment" else ch
    targets = _names(body[-1])
    rel_i = next(i for i, c in enumerate(body) if getattr(c, "type", "") == "REL")
    groups = tuple(_subject(c) for c in body[:rel_i])
    assign = Assignment(groups, str(body[rel_i]), targets, kind == "assignment")
    if not only:
        return assign
    return _OnlyMarker(assign)  # expanded by the caller (one text line, several conditions)


@dataclass(frozen=True, slots=True)
class _OnlyMarker:
    assignment: Assignment


def _expand(conds: Sequence[Any]) -> tuple[Condition, ...]:
    out: list[Condition] = []
    for c in conds:
        if isinstance(c, _OnlyMarker):
            out.append(c.assignment)
            out += only_conditions(c.assignment)
        else:
            out.append(c)
    return tuple(out)


def only_conditions(a: Assignment) -> list[Condition]:
    """What ``only`` after an assignment adds: per target, no other object (furniture parts aside) at it."""
    members = tuple(dict.fromkeys(x for g in a.groups for x in _subject_names(g)))
    other = Selector(exclude=members, exclude_categories=ONLY_EXCLUDED_CATEGORIES)
    return [NotLocated(other, "at", t) for t in a.targets]


def _subject_names(s: Subject) -> tuple[str, ...]:
    if isinstance(s, str):
        return (s,)
    if s.names is None or s.filtered:
        raise GoalError(f"'only' needs groups of named objects, not {s.describe()!r}")
    return s.names


# -- rendering ----------------------------------------------------------------------------------------------------
def _nameset(names: Sequence[str]) -> str:
    return "{" + ", ".join(names) + "}"


def _render_subject(s: Subject) -> str:
    if isinstance(s, str):
        return s
    if not s.filtered and s.names is not None:
        return _nameset(s.names)
    if s.names is not None:
        raise GoalError(f"selector {s!r} combines names with other filters; the goal text cannot write it")
    parts = ["every"]
    if s.colour is not None:
        parts.append(s.colour)
    parts.append("/".join(s.categories) if s.categories else "object")
    if s.family is not None:
        parts.append(f"of family {s.family}")
    if s.located is not None:
        parts.append(f"initially {s.located[0]} {s.located[1]}")
    for c in s.exclude_colours:
        parts.append(f"except {c}")
    if s.exclude:
        parts.append(f"except {_nameset(s.exclude)}")
    if s.exclude_categories:
        parts.append(f"except kind {'/'.join(s.exclude_categories)}")
    return " ".join(parts)


def _render_target(t: str | tuple[str, ...]) -> str:
    return t if isinstance(t, str) else f"one of {_nameset(t)}"


def _render_cond(c: Condition, only: bool = False) -> str:
    if isinstance(c, Located):
        return f"{_render_subject(c.subject)} {c.relation} {_render_target(c.target)}"
    if isinstance(c, NotLocated):
        return f"{_render_subject(c.subject)} not {c.relation} {_render_target(c.target)}"
    if isinstance(c, HasState):
        return f"{c.obj} {c.state}"
    if isinstance(c, Assignment):
        groups = ", ".join(_render_subject(g) for g in c.groups)
        how = "distinct" if c.distinct else "one of"
        return f"each of {groups} {c.relation} {how} {_nameset(c.targets)}{' only' if only else ''}"
    return "any of " + " or ".join("(" + " and ".join(_render_lines(a.conditions)) + ")" for a in c.alternatives)


def _render_lines(conds: Sequence[Condition]) -> list[str]:
    lines: list[str] = []
    i = 0
    while i < len(conds):
        c = conds[i]
        if isinstance(c, Assignment) and c.distinct and c.targets:
            try:
                extra = only_conditions(c)
            except GoalError:
                extra = []
            if extra and tuple(conds[i + 1:i + 1 + len(extra)]) == tuple(extra):
                lines.append(_render_cond(c, only=True))
                i += 1 + len(extra)
                continue
        lines.append(_render_cond(c))
        i += 1
    return lines


def render_goal(goal: Goal) -> str:
    """Deterministic text of ``goal``: one condition per line, in the goal's order."""
    for n in _all_names(goal):
        if n in RESERVED:
            raise GoalError(f"object name {n!r} is a reserved word of the goal text")
    return "\n".join(_render_lines(goal.conditions))


def _all_names(goal: Goal) -> list[str]:
    out: list[str] = []
    for c in goal.conditions:
        if isinstance(c, Located | NotLocated):
            if isinstance(c.subject, str):
                out.append(c.subject)
        elif isinstance(c, HasState):
            out.append(c.obj)
        elif isinstance(c, AnyOf):
            for a in c.alternatives:
                out += _all_names(a)
    return out

