"""Strict validation of domain and task documents against the JSON Schemas shipped beside this module.

A small interpreter of the JSON Schema keywords those schemas use (``type``,
``const``, ``enum``, ``pattern``, ``properties``/``required``/``additionalProperties``,
``propertyNames``, ``items``/``prefixItems``, sizes, ``minimum``, ``oneOf``, ``$ref``),
so loading needs no optional dependency and every error names the file, the JSON
path and what was expected.  (The test-suite also checks the shipped files with
the reference ``jsonschema`` package.)
"""

from __future__ import annotations

import json
import re
from functools import cache
from importlib import resources
from typing import Any

from robosr.errors import DomainError

_TYPES: dict[str, tuple[type, ...]] = {
    "object": (dict,), "array": (list,), "string": (str,), "boolean": (bool,),
    "integer": (int,), "number": (int, float), "null": (type(None),),
}


@cache
def schema(name: str) -> dict[str, Any]:
    """The shipped JSON Schema ``domain`` or ``task``."""
    text = resources.files("robosr.domains").joinpath(f"{name}.schema.json").read_text(encoding="utf-8")
    doc: dict[str, Any] = json.loads(text)
    return doc


def _type_ok(value: Any, names: str | list[str]) -> bool:
    for n in [names] if isinstance(names, str) else names:
        if isinstance(value, bool) and n in ("integer", "number"):
            continue
        if isinstance(value, _TYPES[n]):
            return True
    return False


def _kind(value: Any) -> str:
    for n in ("null", "boolean", "integer", "number", "string", "array", "object"):
        if _type_ok(value, n):
            return n
    return type(value).__name__


class _Invalid(Exception):
    def __init__(self, path: str, message: str) -> None:
        self.path, self.message = path, message
        super().__init__(f"{path}: {message}")


def _check(value: Any, sch: dict[str, Any] | bool, root: dict[str, Any], path: str) -> None:
    if sch is True:
        return
    if sch is False:
        raise _Invalid(path, "no value is allowed here")
    if "$ref" in sch:
        ref = sch["$ref"]
        assert ref.startswith("#/$defs/"), ref
        _check(value, root["$defs"][ref[len("#/$defs/"):]], root, path)
    if "oneOf" in sch:
        errors: list[_Invalid] = []
        passed = 0
        for branch in sch["oneOf"]:
            try:
                _check(value, branch, root, path)
                passed += 1
            except _Invalid as exc:
                errors.append(exc)
        if passed == 0:
            typed = [e for b, e in zip(sch["oneOf"], errors) if _type_ok(value, _resolve(b, root).get("type", []))]
            if len(typed) == 1:
                raise typed[0]
            deep = max(errors, key=lambda e: len(e.path))
            if deep.path != path:
                raise deep
            raise _Invalid(path, "expected " + " or ".join(_describe(b, root) for b in sch["oneOf"])
                           + f", got {_kind(value)} {_short(value)}")
    if "type" in sch and not _type_ok(value, sch["type"]):
        want = sch["type"] if isinstance(sch["type"], str) else " or ".join(sch["type"])
        raise _Invalid(path, f"expected {want}, got {_kind(value)} {_short(value)}")
    if "const" in sch and value != sch["const"]:
        raise _Invalid(path, f"expected {sch['const']!r}, got {_short(value)}")
    if "enum" in sch and value not in sch["enum"]:
        raise _Invalid(path, f"expected one of {sch['enum']}, got {_short(value)}")
    if isinstance(value, str):
        if len(value) < sch.get("minLength", 0):
            raise _Invalid(path, "expected a non-empty string")
        if "pattern" in sch and not re.search(sch["pattern"], value):
            raise _Invalid(path, f"{value!r} does not match {sch['pattern']}")
    if _type_ok(value, "number") and "minimum" in sch and value < sch["minimum"]:
        raise _Invalid(path, f"expected at least {sch['minimum']}, got {value}")
    if isinstance(value, dict):
        _check_object(value, sch, root, path)
    if isinstance(value, list):
        _check_array(value, sch, root, path)


def _check_object(value: dict[str, Any], sch: dict[str, Any], root: dict[str, Any], path: str) -> None:
    props = sch.get("properties", {})
    extra = sch.get("additionalProperties", True)
    for key in value:
        if not isinstance(key, str):
            raise _Invalid(path, f"keys must be strings, got {key!r}")
        if key not in props and extra is False:
            raise _Invalid(path, f"unknown key {key!r}; expected one of {sorted(props)}")
        if "propertyNames" in sch:
            _check(key, sch["propertyNames"], root, f"{path}.{key} (name)")
    for key in sch.get("required", ()):
        if key not in value:
            raise _Invalid(path, f"missing required key {key!r}")
    if len(value) < sch.get("minProperties", 0):
        raise _Invalid(path, f"expected at least {sch['minProperties']} key(s)"
                       + (f" from {sorted(props)}" if props else ""))
    if len(value) > sch.get("maxProperties", 1 << 30):
        raise _Invalid(path, f"expected exactly one key, got {sorted(value)}")
    for key, item in value.items():
        if key in props:
            _check(item, props[key], root, f"{path}.{key}")
        elif isinstance(extra, dict):
            _check(item, extra, root, f"{path}.{key}")


def _check_array(value: list[Any], sch: dict[str, Any], root: dict[str, Any], path: str) -> None:
    if len(value) < sch.get("minItems", 0):
        raise _Invalid(path, f"expected at least {sch['minItems']} item(s), got {len(value)}")
    if len(value) > sch.get("maxItems", 1 << 30):
        raise _Invalid(path, f"expected at most {sch['maxItems']} item(s), got {len(value)}")
    prefix = sch.get("prefixItems", [])
    for i, item in enumerate(value):
        if i < len(prefix):
            _check(item, prefix[i], root, f"{path}[{i}]")
        elif "items" in sch:
            if sch["items"] is False:
                raise _Invalid(path, f"expected {len(prefix)} item(s), got {len(value)}")
            _check(item, sch["items"], root, f"{path}[{i}]")


def _resolve(sch: dict[str, Any] | bool, root: dict[str, Any]) -> dict[str, Any]:
    while isinstance(sch, dict) and "$ref" in sch:
        sch = root["$defs"][sch["$ref"][len("#/$defs/"):]]
    return sch if isinstance(sch, dict) else {}


def _describe(sch: dict[str, Any] | bool, root: dict[str, Any]) -> str:
    if isinstance(sch, bool):
        return "anything" if sch else "nothing"
    if "$ref" in sch:
        return _describe(root["$defs"][sch["$ref"][len("#/$defs/"):]], root)
    if "const" in sch:
        return repr(sch["const"])
    if "type" in sch:
        t = sch["type"]
        return t if isinstance(t, str) else " or ".join(t)
    if "oneOf" in sch:
        return " or ".join(_describe(b, root) for b in sch["oneOf"])
    return "a value"


def _short(value: Any) -> str:
    text = json.dumps(value, default=str)
    return text if len(text) <= 60 else text[:57] + "..."


def check_document(doc: Any, kind: str, source: str) -> None:
    """Raise :class:`DomainError` (``source: path: what was expected``) unless ``doc`` matches ``kind``."""
    root = schema(kind)
    try:
        _check(doc, root, root, "$")
    except _Invalid as exc:
        raise DomainError(f"{source}: {exc.path}: {exc.message}") from None


__all__ = ["check_document", "schema"]
