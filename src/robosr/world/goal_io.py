"""Versioned JSON for goals (strict: unknown keys and condition types are rejected)."""

from __future__ import annotations

import json
from typing import Any

from robosr.errors import SchemaError, VersionError
from robosr.schema.jsonio import _check_keys
from robosr.world.goals import AnyOf, Assignment, Condition, Goal, HasState, Located, NotLocated, Selector, Subject

GOAL_FORMAT = "robosr.goal"
GOAL_VERSION = 1


def _selector_to_json(s: Selector) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if s.categories:
        out["categories"] = list(s.categories)
    if s.colour is not None:
        out["colour"] = s.colour
    if s.family is not None:
        out["family"] = s.family
    if s.names is not None:
        out["names"] = list(s.names)
    if s.located is not None:
        out["located"] = list(s.located)
    if s.exclude:
        out["exclude"] = list(s.exclude)
    if s.exclude_categories:
        out["exclude_categories"] = list(s.exclude_categories)
    if s.exclude_colours:
        out["exclude_colours"] = list(s.exclude_colours)
    return {"select": out}


def _subject_to_json(s: Subject) -> Any:
    return s if isinstance(s, str) else _selector_to_json(s)


def _cond_to_json(c: Condition) -> dict[str, Any]:
    if isinstance(c, Located | NotLocated):
        return {"type": "located" if isinstance(c, Located) else "not_located", "subject": _subject_to_json(c.subject),
                "relation": c.relation, "target": c.target if isinstance(c.target, str) else list(c.target)}
    if isinstance(c, HasState):
        return {"type": "state", "object": c.obj, "state": c.state}
    if isinstance(c, Assignment):
        return {"type": "assignment", "groups": [_subject_to_json(g) for g in c.groups], "relation": c.relation,
                "targets": list(c.targets), "distinct": c.distinct}
    return {"type": "any_of", "alternatives": [_goal_body(a) for a in c.alternatives]}


def _goal_body(g: Goal) -> dict[str, Any]:
    out: dict[str, Any] = {"conditions": [_cond_to_json(c) for c in g.conditions]}
    if g.description:
        out["description"] = g.description
    return out


def goal_to_json(goal: Goal) -> dict[str, Any]:
    return {"format": GOAL_FORMAT, "version": GOAL_VERSION, **_goal_body(goal)}


def _strs(v: Any, path: str) -> tuple[str, ...]:
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        raise SchemaError(f"expected a list of strings, got {v!r}", path=path)
    return tuple(v)


def _str(v: Any, path: str) -> str:
    if not isinstance(v, str):
        raise SchemaError(f"expected a string, got {v!r}", path=path)
    return v


def _subject_from_json(v: Any, path: str) -> Subject:
    if isinstance(v, str):
        return v
    d = _check_keys(v, path, {"select"})
    s = _check_keys(d["select"], f"{path}.select", set(),
                    {"categories", "colour", "family", "names", "located", "exclude", "exclude_categories",
                     "exclude_colours"})
    located = None
    if "located" in s:
        loc = _strs(s["located"], f"{path}.select.located")
        if len(loc) != 2:
            raise SchemaError("expected [relation, target]", path=f"{path}.select.located")
        located = (loc[0], loc[1])
    return Selector(
        categories=_strs(s.get("categories", []), f"{path}.select.categories"),
        colour=_str(s["colour"], f"{path}.select.colour") if "colour" in s else None,
        family=_str(s["family"], f"{path}.select.family") if "family" in s else None,
        names=_strs(s["names"], f"{path}.select.names") if "names" in s else None,
        located=located,
        exclude=_strs(s.get("exclude", []), f"{path}.select.exclude"),
        exclude_categories=_strs(s.get("exclude_categories", []), f"{path}.select.exclude_categories"),
        exclude_colours=_strs(s.get("exclude_colours", []), f"{path}.select.exclude_colours"),
    )


def _cond_from_json(v: Any, path: str) -> Condition:
    if not isinstance(v, dict) or "type" not in v:
        raise SchemaError("expected a condition object with a 'type'", path=path)
    t = v["type"]
    if t in ("located", "not_located"):
        d = _check_keys(v, path, {"type", "subject", "relation", "target"})
        target = d["target"]
        tgt: str | tuple[str, ...] = target if isinstance(target, str) else _strs(target, f"{path}.target")
        cls = Located if t == "located" else NotLocated
        return cls(_subject_from_json(d["subject"], f"{path}.subject"), _str(d["relation"], f"{path}.relation"), tgt)
    if t == "state":
        d = _check_keys(v, path, {"type", "object", "state"})
        return HasState(_str(d["object"], f"{path}.object"), _str(d["state"], f"{path}.state"))
    if t == "assignment":
        d = _check_keys(v, path, {"type", "groups", "relation", "targets", "distinct"})
        if not isinstance(d["groups"], list) or not isinstance(d["distinct"], bool):
            raise SchemaError("expected groups list and boolean distinct", path=path)
        return Assignment(tuple(_subject_from_json(g, f"{path}.groups[{i}]") for i, g in enumerate(d["groups"])),
                          _str(d["relation"], f"{path}.relation"), _strs(d["targets"], f"{path}.targets"),
                          d["distinct"])
    if t == "any_of":
        d = _check_keys(v, path, {"type", "alternatives"})
        if not isinstance(d["alternatives"], list):
            raise SchemaError("expected a list", path=f"{path}.alternatives")
        return AnyOf(tuple(_goal_body_from_json(a, f"{path}.alternatives[{i}]")
                           for i, a in enumerate(d["alternatives"])))
    raise SchemaError(f"unknown condition type {t!r}; expected located, not_located, state, assignment, any_of",
                      path=f"{path}.type")


def _goal_body_from_json(v: Any, path: str) -> Goal:
    d = _check_keys(v, path, {"conditions"}, {"description"})
    if not isinstance(d["conditions"], list):
        raise SchemaError("expected a list", path=f"{path}.conditions")
    return Goal(tuple(_cond_from_json(c, f"{path}.conditions[{i}]") for i, c in enumerate(d["conditions"])),
                _str(d.get("description", ""), f"{path}.description"))


def goal_from_json(doc: Any, path: str = "$") -> Goal:
    d = _check_keys(doc, path, {"format", "version", "conditions"}, {"description"})
    if d["format"] != GOAL_FORMAT:
        raise SchemaError(f"expected format {GOAL_FORMAT!r}, got {d['format']!r}", path=f"{path}.format")
    if type(d["version"]) is not int or d["version"] != GOAL_VERSION:  # True == 1 and 1.0 == 1 are not versions
        raise VersionError(f"unsupported goal version {d['version']!r}", path=f"{path}.version")
    body = {k: v for k, v in d.items() if k not in ("format", "version")}
    return _goal_body_from_json(body, path)


def goal_dumps(goal: Goal) -> str:
    return json.dumps(goal_to_json(goal), ensure_ascii=False)
