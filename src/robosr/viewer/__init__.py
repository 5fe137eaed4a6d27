"""Browser viewer for benchmark runs and scene pictures (``robosr view``, ``robosr draw``).

Sits above :mod:`robosr.bench`: it reads run folders and never changes them
(except writing ``report.html`` when asked).
"""

from __future__ import annotations

from robosr.viewer.html import SIZE_BUDGET, build_report, report_html, write_report

__all__ = ["SIZE_BUDGET", "build_report", "report_html", "write_report"]
