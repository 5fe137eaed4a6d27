"""Optional extras: which one a feature needs, checked up front with an install hint instead of a traceback.

The core install (pyyaml, typer, rich) runs the world model, the planner and
the benchmark; everything heavy is an extra (``pyproject.toml``).  A feature
calls :func:`require` before its work starts, so a lean install learns which
extra to add before minutes are spent, not from an ``ImportError`` afterwards.
Availability is looked up with :func:`importlib.util.find_spec`, which does not
import the (slow) package.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Sequence

from robosr.errors import MissingDependencyError

# extra -> the top-level modules it provides (the names 'pip install robosr[extra]' makes importable)
EXTRAS: dict[str, tuple[str, ...]] = {
    "bench": ("matplotlib",),
    "data": ("pyarrow", "datasets"),
    "planning": ("unified_planning", "up_fast_downward"),
    "ray": ("ray",),
    "training": ("torch", "transformers", "peft", "trl", "accelerate", "pyarrow"),
}


def available(module: str) -> bool:
    """Whether top-level ``module`` can be imported (without importing it)."""
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def missing(extra: str, modules: Sequence[str] | None = None) -> list[str]:
    """The modules of ``extra`` (or just ``modules`` of it) that are not installed."""
    if extra not in EXTRAS:
        raise KeyError(f"unknown extra {extra!r}; known: {sorted(EXTRAS)}")
    return [m for m in (modules if modules is not None else EXTRAS[extra]) if not available(m)]


def require(extra: str, what: str, modules: Sequence[str] | None = None) -> None:
    """Raise :class:`MissingDependencyError` naming ``extra`` when ``what`` cannot run in this install."""
    gone = missing(extra, modules)
    if gone:
        raise MissingDependencyError(f"{what} needs the '{extra}' extra ({', '.join(gone)} not installed): "
                                     f"pip install 'robosr[{extra}]'")


__all__ = ["EXTRAS", "available", "missing", "require"]
