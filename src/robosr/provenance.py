"""Where a result came from: robosr version, git commit, date, Python and key package versions.

One function, :func:`provenance`, recorded in every benchmark ``summary.json``
and dataset manifest so that a figure can be traced to the code that made it.
It never fails: outside a git checkout (an installed wheel) or without ``git``
on the PATH the commit is ``None``; package versions come from installed
metadata, so nothing heavy is imported.
"""

from __future__ import annotations

import datetime as _dt
import functools
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

# Packages whose versions change results or their speed (optional ones are listed only when installed).
KEY_PACKAGES = ("pyyaml", "typer", "rich", "matplotlib", "pyarrow", "datasets", "huggingface-hub", "openai",
                "numpy", "ray", "torch", "transformers", "peft", "trl", "accelerate", "unified-planning",
                "up-fast-downward")


def robosr_version() -> str:
    """The version of the robosr code that is running (``robosr.__version__``, not whatever is installed)."""
    from robosr import __version__

    return __version__


@functools.lru_cache(maxsize=8)
def git_commit(where: Path | None = None) -> dict[str, Any] | None:
    """``{"commit", "dirty"}`` of the checkout holding robosr's sources, or ``None`` when there is none
    (cached per process: a long build asks once)."""
    here = where if where is not None else Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "rev-parse", "--show-toplevel", "HEAD"], cwd=here, capture_output=True,
                              text=True, timeout=5)
        if head.returncode != 0:
            return None
        lines = head.stdout.split()
        # an installed copy inside some other repository (a venv in a user's project) is not robosr's checkout
        if len(lines) != 2 or (where is None and Path(lines[0]).resolve() / "src" / "robosr" != here):
            return None
        status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                                capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return {"commit": lines[1], "dirty": bool(status.stdout.strip()) if status.returncode == 0 else None}


def package_versions(names: tuple[str, ...] = KEY_PACKAGES) -> dict[str, str]:
    """Installed versions of ``names`` (absent packages are left out)."""
    out: dict[str, str] = {}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return out


def provenance() -> dict[str, Any]:
    """The provenance block: ``robosr``, ``git``, ``date`` (UTC, ISO 8601), ``python``, ``platform``, ``packages``."""
    git = git_commit()
    return {
        "robosr": robosr_version(),
        "git": dict(git) if git is not None else None,
        "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "python": sys.version.split()[0],
        "implementation": platform.python_implementation(),
        "platform": platform.platform(terse=True),
        "packages": package_versions(),
    }


__all__ = ["KEY_PACKAGES", "git_commit", "package_versions", "provenance", "robosr_version"]
