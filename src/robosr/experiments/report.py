"""An experiment's outputs: the paper-layout TP table and the failure-category figure.

The table is the benchmark's own (:func:`robosr.bench.report.markdown_table`: one row per arm,
SOD/SAS/GCG x Easy/Medium/Difficult, TP, SR, n); the figure shows, per arm, the share of episodes
in each failure category — the paper's HE (hallucination), PE (planning), CSR (common sense) and
GUE (goal understanding), plus the format / grammar / budget failures a small model adds.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from robosr.bench.report import markdown_table
from robosr.fsio import atomic_write_text

PAPER_CODES = {"hallucination": "HE", "planning": "PE", "common_sense": "CSR", "goal_understanding": "GUE"}
TABLE_FILE = "table.md"
FIGURE_FILE = "failures.png"


def failure_shares(summary: dict[str, Any]) -> dict[str, float]:
    """Share of the arm's finished episodes in each failure category."""
    o = summary["overall"]
    n = max(1, int(o["n"]))
    return {k: v / n for k, v in o["failures"].items()}


def failure_table(summaries: Sequence[dict[str, Any]]) -> str:
    cats = [k for k in summaries[0]["overall"]["failures"]] if summaries else []
    head = ["Arm"] + [f"{PAPER_CODES[c]} ({c})" if c in PAPER_CODES else c for c in cats]
    lines = ["| " + " | ".join(head) + " |", "|---" + "|---:" * len(cats) + "|"]
    for s in summaries:
        shares = failure_shares(s)
        lines.append("| " + " | ".join([s.get("label", s["agent"])] + [f"{100 * shares.get(c, 0.0):.0f}%"
                                                                       for c in cats]) + " |")
    return "\n".join(lines) + "\n"


def write_outputs(out: Path, title: str, summaries: Sequence[dict[str, Any]], notes: Sequence[str] = (),
                  *, plots: bool = True) -> list[Path]:
    """``table.md`` (TP table + failure shares + notes) and ``failures.png``."""
    text = (f"# {title}\n\nTask Progress (official judge, %), reference protocol:\n\n{markdown_table(summaries)}\n"
            f"Failure categories (share of episodes):\n\n{failure_table(summaries)}\n"
            + "".join(f"- {n}\n" for n in notes))
    atomic_write_text(out / TABLE_FILE, text)
    written = [out / TABLE_FILE]
    if plots:
        fig = failure_figure(out / FIGURE_FILE, title, summaries)
        if fig is not None:
            written.append(fig)
    return written


def failure_figure(path: Path, title: str, summaries: Sequence[dict[str, Any]]) -> Path | None:
    """Stacked bars, one per arm: the share of episodes per failure category (fixed colours)."""
    try:
        import matplotlib
    except ModuleNotFoundError:
        return None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from robosr.bench.palette import FAILURE_TITLES, colour

    labels = [s.get("label", s["agent"]) for s in summaries]
    shares = [failure_shares(s) for s in summaries]
    cats = sorted({c for sh in shares for c, v in sh.items() if v > 0},
                  key=lambda c: (c not in PAPER_CODES, list(FAILURE_TITLES).index(c) if c in FAILURE_TITLES else 99))
    fig, ax = plt.subplots(figsize=(max(6.0, 1.1 * len(labels) + 3.0), 3.8))
    bottom = [0.0] * len(labels)
    for c in cats:
        vals = [sh.get(c, 0.0) for sh in shares]
        name = FAILURE_TITLES.get(c, c) + (f" ({PAPER_CODES[c]})" if c in PAPER_CODES else "")
        ax.bar(range(len(labels)), vals, bottom=bottom, label=name, color=colour(c))
        bottom = [b + v for b, v in zip(bottom, vals)]
    ax.set_xticks(range(len(labels)), labels, fontsize=8, rotation=20, ha="right")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("share of episodes failed")
    ax.set_title(f"Failure categories — {title}", fontsize=9)
    if cats:
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
