"""A small s-expression reader for BDDL / PDDL problem files (no third-party dependency)."""

from __future__ import annotations

import re
from typing import TypeAlias

from robosr.errors import DataError

SExpr: TypeAlias = str | list["SExpr"]
_TOKEN = re.compile(r"\(|\)|[^\s()]+")


def parse_sexpr(text: str) -> SExpr:
    text = re.sub(r";[^\n]*", "", text)
    stack: list[list[SExpr]] = [[]]
    for tok in _TOKEN.findall(text):
        if tok == "(":
            stack.append([])
        elif tok == ")":
            if len(stack) == 1:
                raise DataError("unbalanced ')' in s-expression")
            done = stack.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(tok.lower())
    if len(stack) != 1 or len(stack[0]) != 1:
        raise DataError("unbalanced '(' or several top-level forms in s-expression")
    return stack[0][0]


def section(doc: SExpr, key: str) -> list[SExpr] | None:
    if not isinstance(doc, list):
        return None
    for item in doc:
        if isinstance(item, list) and item and item[0] == key:
            return item
    return None


def atoms(expr: SExpr) -> list[list[str]]:
    """Ground literals of a conjunction (``and`` flattened); ``not``/quantified parts are skipped."""
    if not isinstance(expr, list) or not expr:
        return []
    head = expr[0]
    if head == "and":
        return [a for sub in expr[1:] for a in atoms(sub)]
    if isinstance(head, str) and head not in ("not", "or", "exists", "forall", "forn", "forpairs", "imply") and all(
            isinstance(x, str) for x in expr):
        return [[str(x) for x in expr]]
    return []


def typed_objects(doc: SExpr) -> dict[str, list[str]]:
    """``(:objects a b - t1 c - t2)`` -> ``{"t1": ["a", "b"], "t2": ["c"]}`` (untyped under ``""``)."""
    sec = section(doc, ":objects") or []
    out: dict[str, list[str]] = {}
    pending: list[str] = []
    toks = [t for t in sec[1:] if isinstance(t, str)]
    i = 0
    while i < len(toks):
        if toks[i] == "-" and i + 1 < len(toks):
            out.setdefault(toks[i + 1], []).extend(pending)
            pending = []
            i += 2
            continue
        pending.append(toks[i])
        i += 1
    if pending:
        out.setdefault("", []).extend(pending)
    return out


def _subst(expr: SExpr, var: str, value: str) -> SExpr:
    if isinstance(expr, str):
        return value if expr == var else expr
    return [_subst(e, var, value) for e in expr]


def expand_forall(expr: SExpr, types: dict[str, list[str]]) -> SExpr:
    """Ground ``(forall (?v - T) body)`` over the instances of ``T`` (as a conjunction)."""
    if isinstance(expr, str) or not expr:
        return expr
    if expr[0] == "forall" and len(expr) == 3 and isinstance(expr[1], list) and len(expr[1]) == 3 \
            and expr[1][1] == "-":
        var, typ = str(expr[1][0]), str(expr[1][2])
        body = expand_forall(expr[2], types)
        return ["and", *(_subst(body, var, inst) for inst in types.get(typ, []))]
    return [expand_forall(e, types) for e in expr]
