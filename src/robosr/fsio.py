"""Crash-safe file writing: atomic replace and append-only JSON lines.

Every ``OSError`` (a directory where the file should go, a parent that is a file, no permission, a full
disk) becomes a :class:`~robosr.errors.FileAccessError` naming the path.
"""

from __future__ import annotations

import contextlib
import json
import os
from pathlib import Path
from typing import Any

from robosr.errors import FileAccessError
from robosr.textio import os_problem


def ensure_dir(path: str | Path) -> Path:
    """``mkdir -p`` whose failures name the path."""
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FileAccessError(f"cannot create folder {p}: {os_problem(exc, p)}") from None
    return p


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write via a temporary file in the same folder and rename, so readers never see half a file."""
    p = Path(path)
    if p.is_dir():
        raise FileAccessError(f"cannot write {p}: it is a directory, expected a file")
    tmp = p.with_name(f".{p.name}.tmp{os.getpid()}")
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        with tmp.open("w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, p)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
        raise FileAccessError(f"cannot write {p}: {os_problem(exc, p)}") from None


def atomic_write_json(path: str | Path, doc: Any, *, indent: int | None = 2) -> None:
    atomic_write_text(path, json.dumps(doc, indent=indent, ensure_ascii=False) + "\n")


def append_jsonl(path: str | Path, doc: Any) -> None:
    """Append one JSON line and flush it to disk (a crash loses at most the line being written)."""
    p = Path(path)
    line = json.dumps(doc, ensure_ascii=False) + "\n"
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        with p.open("a", encoding="utf-8") as fh:
            fh.write(line)
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as exc:
        raise FileAccessError(f"cannot append to {p}: {os_problem(exc, p)}") from None
