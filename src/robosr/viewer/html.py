"""One self-contained HTML report of one run, or of two runs side by side.

Everything the page needs is inside the file (a page opened from ``file://``
cannot fetch siblings): CSS and JS from ``assets/``, a small uncompressed
index (one row per episode: enough for the table, filters and list) and the
full episode records as gzip'd base64 chunks that the browser decodes only
when one of their episodes is opened. Size budget: :data:`SIZE_BUDGET` bytes
for a 180-task run (``benchmarks/viewer_size.py`` measures it).
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import Any

from robosr.errors import ConfigError
from robosr.viewer.runs import Run, chunks, load_run, pair_runs

SIZE_BUDGET = 2_000_000  # bytes, for the 180-task generated run (issue asks < 10 MB)


def _asset(name: str) -> str:
    return resources.files("robosr.viewer").joinpath("assets", name).read_text(encoding="utf-8")


def _summary_view(summary: dict[str, Any] | None) -> dict[str, Any] | None:
    """The part of ``summary.json`` the page reads (cells and overall TP/SR/n, mode, privilege)."""
    if summary is None:
        return None
    keep = ("n", "task_progress", "strict_task_progress", "success_rate", "strict_success_rate", "failures")
    cells = summary.get("cells")
    overall = summary.get("overall")
    return {
        "mode": summary.get("mode"), "profile": summary.get("profile"), "privileged": bool(summary.get("privileged")),
        "cells": {c: {k: v.get(k) for k in keep} for c, v in cells.items() if isinstance(v, dict)}
        if isinstance(cells, dict) else {},
        "overall": {k: overall.get(k) for k in keep} if isinstance(overall, dict) else None,
    }


def report_data(runs: Sequence[Run]) -> dict[str, Any]:
    from robosr.bench.metrics import CELL_ORDER
    from robosr.bench.palette import palette_json
    from robosr.tasks.task import LEVEL_TITLES

    if not 1 <= len(runs) <= 2:
        raise ConfigError(f"a report shows one run or two side by side, got {len(runs)}")
    return {
        "palette": palette_json(),
        "cells": list(CELL_ORDER),
        "level_titles": dict(LEVEL_TITLES),
        "runs": [{"label": r.label, "path": str(r.path), "summary": _summary_view(r.summary), "config": r.config,
                  "rows": list(r.rows), "chunks": chunks(r), "skipped": r.skipped_lines} for r in runs],
        "pairs": pair_runs(runs[0], runs[1]) if len(runs) == 2 else None,
    }


def _script_json(doc: Any) -> str:
    """JSON safe inside ``<script>``: no ``</`` or ``<!--`` sequences can end or comment the element."""
    text = json.dumps(doc, ensure_ascii=False, separators=(",", ":"))
    return text.replace("<", "\\u003c").replace("\u2028", "\\u2028").replace("\u2029", "\\u2029")


def report_html(runs: Sequence[Run]) -> str:
    labels = " vs ".join(r.label for r in runs)
    n = sum(len(r.rows) for r in runs)
    title = f"robosr — {labels} ({n} episodes)"
    esc = title.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    values = {"__TITLE__": esc, "__CSS__": _asset("viewer.css"), "__SCENE_JS__": _asset("scene.js"),
              "__VIEWER_JS__": _asset("viewer.js"), "__DATA__": _script_json(report_data(runs))}
    return re.sub(r"__[A-Z_]+__", lambda m: values.get(m[0], m[0]), _asset("template.html"))


def build_report(run_dirs: Sequence[str | Path], out: str | Path) -> Path:
    """Write the report of one or two run folders to ``out`` (atomically) and return its path."""
    from robosr.fsio import atomic_write_text

    runs = [load_run(d) for d in run_dirs]
    path = Path(out)
    atomic_write_text(path, report_html(runs))
    return path


def write_report(run_dir: str | Path) -> Path:
    """``RUN_DIR/report.html`` for one run (the hook ``robosr bench gsr`` calls after a run)."""
    return build_report([run_dir], Path(run_dir) / "report.html")
