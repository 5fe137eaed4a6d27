"""Reading untrusted files: every failure becomes one :class:`~robosr.errors.RobosrError` naming the file.

JSON and YAML parsers have sharp edges that a hostile or damaged file finds: a path that is a folder or
sits under a file, bytes that are not UTF-8, nesting deep enough to exhaust the stack
(``RecursionError``), integers beyond CPython's 4,300-digit conversion limit (``ValueError``), and YAML
aliases that expand to billions of nodes (a "billion laughs" bomb that runs the process out of memory as
soon as anything walks the data).  The callers pass their own error class, so a recipe still fails with a
``ConfigError`` and a scene graph with a ``SchemaError``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import yaml

from robosr.errors import RobosrError, SchemaError

MAX_DEPTH = 100
"""Deepest nesting accepted in a YAML document (robosr's own files nest fewer than 10 levels)."""
MAX_YAML_NODES = 5_000_000
"""Most nodes a YAML document may expand to once aliases are followed."""
INT_DIGITS = sys.get_int_max_str_digits() or 4300

_BIDI = frozenset("\u061c\u200e\u200f\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069")
_LINE_BREAKS = frozenset("\n\r\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029")


def os_problem(exc: OSError, path: str | Path) -> str:
    """One line for an ``OSError`` on ``path``: what is wrong with the path, not the errno."""
    if isinstance(exc, IsADirectoryError):
        return f"{path} is a directory, expected a file"
    if isinstance(exc, NotADirectoryError):
        return f"{path}: a parent of this path is a file, not a folder"
    if isinstance(exc, FileExistsError):
        return f"{exc.filename or path} exists and is not a folder"
    if isinstance(exc, PermissionError):
        return f"{exc.filename or path}: permission denied"
    if isinstance(exc, FileNotFoundError):
        return f"file not found: {path}"
    return f"{path}: {exc.strerror or exc}"


def read_text(path: str | Path, error: type[RobosrError] = SchemaError) -> str:
    """The UTF-8 text of ``path``, or ``error`` naming the path and what is wrong with it."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise error(os_problem(exc, p)) from None
    try:
        return data.decode("utf-8-sig")  # a leading byte-order mark (Windows editors) is not content
    except UnicodeDecodeError as exc:
        raise error(f"{p} is not UTF-8 text (byte {exc.start}: {exc.reason})") from None


def parse_json(text: str | bytes, source: str, error: type[RobosrError] = SchemaError, *,
               finite: bool = False) -> Any:
    """``json.loads`` whose every failure is ``error`` naming ``source``; ``finite`` also refuses the
    ``NaN``/``Infinity`` literals Python's json accepts (for records whose numbers are scores and times)."""
    try:
        return json.loads(text, object_pairs_hook=_unique_pairs, parse_constant=_refuse if finite else None)
    except _DuplicateKey as exc:
        raise error(f"{source}: key {exc.args[0]!r} appears twice in one object") from None
    except _NonFinite as exc:
        raise error(f"{source}: {exc.args[0]} is not a number robosr accepts here (finite numbers only)") from None
    except json.JSONDecodeError as exc:
        raise error(f"{source} is not valid JSON: {exc}") from None
    except UnicodeDecodeError as exc:
        raise error(f"{source} is not UTF-8 text (byte {exc.start}: {exc.reason})") from None
    except RecursionError:
        raise error(f"{source} is nested too deeply to read") from None
    except ValueError as exc:  # integers beyond the digit limit
        raise error(f"{source} holds a number robosr does not read: {exc}") from None


class _DuplicateKey(Exception):
    pass


class _NonFinite(Exception):
    pass


def _refuse(literal: str) -> Any:
    raise _NonFinite(literal)


def _unique_pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out = dict(pairs)
    if len(out) != len(pairs):  # json.loads keeps the last of two equal keys without a word
        seen: set[str] = set()
        for k, _ in pairs:
            if k in seen:
                raise _DuplicateKey(k)
            seen.add(k)
    return out


def load_json(path: str | Path, error: type[RobosrError] = SchemaError) -> Any:
    return parse_json(read_text(path, error), str(path), error)


_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_INT_TAG = "tag:yaml.org,2002:int"


def parse_yaml(text: str, source: str, error: type[RobosrError] = SchemaError, *, loader_class: Any = None) -> Any:
    """``yaml.safe_load`` with limits: depth, expanded size (alias bombs), integer length, keys given twice
    (``loader_class``: a SafeLoader subclass with other resolvers, e.g. YAML 1.2 booleans)."""
    loader = (loader_class or _LOADER)(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _inspect(node, source, error)
        return loader.construct_document(node)
    except yaml.YAMLError as exc:
        raise error(f"{source} is not valid YAML: {' '.join(str(exc).split())}") from None
    except RecursionError:
        raise error(f"{source} is nested too deeply to read") from None
    except ValueError as exc:
        raise error(f"{source} holds a value robosr does not read: {exc}") from None
    finally:
        loader.dispose()


def load_yaml(path: str | Path, error: type[RobosrError] = SchemaError) -> Any:
    return parse_yaml(read_text(path, error), str(path), error)


def _children(node: yaml.Node) -> list[tuple[yaml.Node, str]]:
    if isinstance(node, yaml.SequenceNode):
        return [(c, f"[{i}]") for i, c in enumerate(node.value)]
    if isinstance(node, yaml.MappingNode):
        out: list[tuple[yaml.Node, str]] = []
        for k, v in node.value:
            name = k.value if isinstance(k, yaml.ScalarNode) else "?"
            out += [(k, f".{name}(key)"), (v, f".{name}")]
        return out
    return []


def _inspect(root: yaml.Node, source: str, error: type[RobosrError]) -> None:
    """Reject before construction what would exhaust memory or the stack once constructed."""
    size: dict[int, int] = {}  # expanded node count of each finished node
    active: set[int] = set()
    stack: list[tuple[yaml.Node, str, int, bool]] = [(root, "$", 0, False)]
    while stack:
        node, path, depth, ready = stack.pop()
        key = id(node)
        if ready:
            active.discard(key)
            total = 1 + sum(size[id(c)] for c, _ in _children(node))
            if total > MAX_YAML_NODES:
                raise error(f"{source}: {path} expands to more than {MAX_YAML_NODES:,} YAML nodes through "
                            "aliases (an alias bomb?); write the data out without '*' references")
            size[key] = total
            continue
        if key in size:
            continue
        if key in active:
            raise error(f"{source}: {path} refers to itself through an alias (a recursive structure)")
        if depth > MAX_DEPTH:
            raise error(f"{source}: {path} is nested deeper than {MAX_DEPTH} levels")
        if isinstance(node, yaml.ScalarNode) and node.tag == _INT_TAG and len(node.value) > INT_DIGITS:
            raise error(f"{source}: {path} (line {node.start_mark.line + 1}) is an integer of {len(node.value):,} "
                        f"digits; at most {INT_DIGITS:,} are read")
        if isinstance(node, yaml.MappingNode):
            _unique_keys(node, path, source, error)
        active.add(key)
        stack.append((node, path, depth, True))
        stack.extend((c, path + step, depth + 1, False) for c, step in reversed(_children(node)))


def _unique_keys(node: yaml.MappingNode, path: str, source: str, error: type[RobosrError]) -> None:
    """YAML keeps the last of two equal keys without a word: a typo'd copy silently wins."""
    lines: dict[tuple[str, str], int] = {}
    for k, _ in node.value:
        if not isinstance(k, yaml.ScalarNode):
            continue
        line = k.start_mark.line + 1
        first = lines.setdefault((k.tag, k.value), line)
        if first != line:
            raise error(f"{source}: {path}: key {k.value!r} appears twice (lines {first} and {line})")


def unsafe_character(text: str, *, allow: str = "") -> str | None:
    """The first control, line-break or bidirectional-override character of ``text`` (not in ``allow``), as
    ``'U+202E at 5'``; ``None`` when there is none.  Such characters make ids and instructions display as
    something other than what they are."""
    for i, ch in enumerate(text):
        if ch in allow:
            continue
        if ch in _BIDI or ch in _LINE_BREAKS or ord(ch) < 0x20 or 0x7F <= ord(ch) < 0xA0:
            return f"U+{ord(ch):04X} at {i}"
    return None

