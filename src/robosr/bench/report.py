"""Reports: ``summary.json`` (atomic), ``table.md`` in the paper's layout, PNG plots, run comparison.

The table has one row per run (agent), columns SOD/SAS/GCG x Easy/Medium/
Difficult and overall Task Progress; privileged agents (which see the
evaluator's goal) are marked with a dagger so they are never mistaken for
instruction-following agents.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from robosr.bench.metrics import CELL_ORDER, Failure, summarise
from robosr.bench.records import EpisodeRecord
from robosr.errors import RobosrError, SchemaError, VersionError
from robosr.fsio import atomic_write_json, atomic_write_text
from robosr.provenance import provenance
from robosr.tasks.task import LEVEL_TITLES, LEVELS, SUITES
from robosr.textio import load_json

SUMMARY_FORMAT = "robosr.bench.summary"
SUMMARY_VERSION = 2
READABLE_SUMMARY_VERSIONS = (1, 2)  # v1: no profile (robosr semantics)
PRIVILEGED_MARK = "†"


def _agent_config(config: dict[str, Any]) -> Any:
    from robosr.agents.base import agent_config

    try:
        return agent_config(str(config["agent"]), config.get("options", {}))
    except Exception:  # a summary is still written for an agent that is no longer registered
        return None


def run_label(config: dict[str, Any]) -> str:
    """``planner``; ``llm:<model>`` when the agent has a model option; the agent config's own
    ``label()`` when it has one (the llm agent: model, prompt and sampling preset).  Plug-ins found by
    module path or entry point are named by their config's ``name``."""
    name = config.get("name", config["agent"])
    cfg = _agent_config(config)
    label = getattr(cfg, "label", None)
    if callable(label):
        return f"{name}:{label()}"
    model = config.get("options", {}).get("model")
    name = config.get("name", config["agent"])
    return f"{name}:{model}" if model else str(name)


def agent_settings(config: dict[str, Any]) -> dict[str, Any] | None:
    """What the agent config says about itself for the record (``settings()``: the llm agent's
    prompt, sampling preset and its values), or None."""
    settings = getattr(_agent_config(config), "settings", None)
    if not callable(settings):
        return None
    try:
        out = settings()
    except RobosrError as exc:  # e.g. a few-shot file removed since the run: say so instead of failing
        return {"error": str(exc)}
    return out if isinstance(out, dict) else None


def build_summary(records: Sequence[EpisodeRecord], config: dict[str, Any], *, wall_seconds: float = 0.0,
                  workers: int = 1, total: int | None = None, stopped: str | None = None,
                  new_episodes: int | None = None) -> dict[str, Any]:
    """The run's summary; ``total``: the episodes the run was asked for.  Unfinished = total -
    finished: the infrastructure failures and the episodes never attempted (a run that stopped early).
    ``overall.task_progress`` is over the finished episodes; ``task_progress_all`` counts every
    unfinished episode as 0 (``strict_task_progress_all`` likewise).  ``new_episodes``: how many of
    ``records`` this invocation ran (the rest were resumed from disk); the rate and wall time in
    ``timing`` describe that work only (``None``: all of them)."""
    agg = summarise(records)
    fresh = len(records) if new_episodes is None else new_episodes
    total = len(records) if total is None else total
    finished = [r for r in records if r.finished]
    failed = sorted(r.task_id for r in records if not r.finished)
    missing = total - len(finished)
    overall = dict(agg["overall"])
    defined = sum(1 for r in finished if r.official_progress is not None)
    overall["task_progress_all"] = overall["task_progress"] * defined / max(1, defined + missing)
    overall["strict_task_progress_all"] = sum(r.strict_progress for r in finished) / total if total else 0.0
    return {
        "format": SUMMARY_FORMAT,
        "version": SUMMARY_VERSION,
        "agent": config["agent"],
        "label": run_label(config),
        "privileged": config["privileged"],
        "mode": config["mode"],
        "profile": config.get("profile", "robosr"),
        "seed": config["seed"],
        "config": config,
        "cells": agg["cells"],
        "suites": agg["suites"],
        "levels": agg["levels"],
        "overall": overall,
        "agent_settings": agent_settings(config),
        "episodes": {"total": total, "finished": len(finished), "unfinished": missing,
                     "infrastructure": len(failed), "not_attempted": total - len(records),
                     "unfinished_ids": failed[:50], "stopped": stopped},
        "timing": {
            "episodes": len(records),
            "episodes_this_invocation": fresh,
            "episodes_resumed": len(records) - fresh,
            "wall_seconds_this_invocation": wall_seconds,
            "episodes_per_second_this_invocation": fresh / wall_seconds if fresh and wall_seconds > 0 else None,
            "workers": workers,
            "episode_seconds": sum(r.seconds for r in records),
            "agent_seconds": sum(r.agent_seconds for r in records),
        },
        "provenance": provenance(),
    }


def load_summary(path: str | Path) -> dict[str, Any]:
    p = Path(path)
    if p.is_dir():
        p = p / "summary.json"
    if not p.exists():
        raise SchemaError(f"no benchmark summary at {p}")
    doc = load_json(p, SchemaError)
    if not isinstance(doc, dict) or doc.get("format") != SUMMARY_FORMAT:
        raise SchemaError(f"{p} is not a robosr benchmark summary (format {SUMMARY_FORMAT!r})")
    if doc.get("version") not in READABLE_SUMMARY_VERSIONS:
        raise VersionError(f"{p}: unsupported summary version {doc.get('version')!r}; this robosr reads "
                           f"{list(READABLE_SUMMARY_VERSIONS)}")
    _check_summary(doc, str(p))
    doc.setdefault("profile", "robosr")
    return doc


_FIGURES = ("task_progress", "strict_task_progress", "success_rate", "strict_success_rate")


def _check_summary(doc: dict[str, Any], source: str) -> None:
    """The fields the tables read, with their types: a hand-edited or truncated summary is named, not a
    ``KeyError`` deep in the table code."""
    for key, kind in (("agent", str), ("privileged", bool), ("mode", str), ("cells", dict), ("overall", dict)):
        if not isinstance(doc.get(key), kind):
            raise SchemaError(f"{source}: $.{key} is missing or not a {kind.__name__}")
    for where, agg in [("$.overall", doc["overall"]), *((f"$.cells.{c}", v) for c, v in doc["cells"].items())]:
        if not isinstance(agg, dict):
            raise SchemaError(f"{source}: {where} is not an object")
        n = agg.get("n")
        if not isinstance(n, int) or isinstance(n, bool):
            raise SchemaError(f"{source}: {where}.n is missing or not an integer")
        for key in _FIGURES:
            v = agg.get(key)
            if v is not None and (not isinstance(v, int | float) or isinstance(v, bool)):
                raise SchemaError(f"{source}: {where}.{key} is not a number, got {type(v).__name__}")
        failures = agg.get("failures", {})
        if not isinstance(failures, dict) or not all(isinstance(x, int) for x in failures.values()):
            raise SchemaError(f"{source}: {where}.failures must map failure kinds to counts")
    if "label" in doc and not isinstance(doc["label"], str):
        raise SchemaError(f"{source}: $.label is not a string")
    ep = doc.get("episodes")
    if isinstance(ep, dict) and ep.get("unfinished"):  # incomplete_line() reads these
        for key in ("total", "finished"):
            if not isinstance(ep.get(key), int) or isinstance(ep.get(key), bool):
                raise SchemaError(f"{source}: $.episodes.{key} is missing or not an integer")
        for key in ("task_progress", "task_progress_all"):
            v = doc["overall"].get(key, 0.0)
            if not isinstance(v, int | float) or isinstance(v, bool):
                raise SchemaError(f"{source}: $.overall.{key} is not a number")


def _fmt(x: float | None) -> str:
    return "–" if x is None else f"{x:.2f}"


def markdown_table(summaries: Sequence[dict[str, Any]], *, key: str = "task_progress",
                   runs: Sequence[str] | None = None) -> str:
    """One row per summary; columns SOD/SAS/GCG x Easy/Medium/Difficult and overall (``runs``: a
    leading column naming each run, for comparisons)."""
    head1 = ["Agent", "Mode (profile)"] + [f"{s} {LEVEL_TITLES[lv]}" for s in SUITES for lv in LEVELS] + ["TP", "SR", "n"]
    if key != "task_progress":
        head1[-3] = "strict TP"
    lead = ["Run"] if runs is not None else []
    lines = ["| " + " | ".join(lead + head1) + " |",
             "|" + "|".join(["---"] * (2 + len(lead)) + ["---:"] * (len(head1) - 2)) + "|"]
    extra = sorted({c for s in summaries for c in s["cells"] if c not in CELL_ORDER})
    if extra:
        lines[0] = lines[0][:-1] + "".join(f" {c} |" for c in extra)
        lines[1] += "---:|" * len(extra)
    for i, s in enumerate(summaries):
        name = s.get("label", s["agent"]) + (f" {PRIVILEGED_MARK}" if s["privileged"] else "")
        cells = [_fmt(s["cells"][c][key]) if c in s["cells"] else "–" for c in CELL_ORDER]
        sr = "success_rate" if key == "task_progress" else "strict_success_rate"
        row = [name, f"{s['mode']} ({s.get('profile', 'robosr')})"] + cells + [_fmt(s["overall"][key]), _fmt(s["overall"][sr]), str(s["overall"]["n"])]
        row += [_fmt(s["cells"][c][key]) if c in s["cells"] else "–" for c in extra]
        if runs is not None:
            row.insert(0, runs[i])
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def table_document(summaries: Sequence[dict[str, Any]], runs: Sequence[str] | None = None) -> str:
    parts = ["# Task Progress (official GSR-bench judges)\n", markdown_table(summaries, runs=runs),
             *incomplete_notes(summaries, runs),
             f"\n{PRIVILEGED_MARK} privileged: the agent sees the evaluator's goal (an upper bound, not an "
             "instruction follower). TP = mean progress, SR = True Success rate.\n",
             "\n# Strict Task Progress (evaluator goal checked exactly)\n",
             markdown_table(summaries, key="strict_task_progress", runs=runs),
             "\n# Failure categories (episodes that are not a True Success)\n"]
    kinds = [f.value for f in Failure]
    lead = "| Run " if runs is not None else ""
    parts.append(f"{lead}| Agent | Mode | " + " | ".join(kinds) + " |\n" + "|---" * (2 + (runs is not None))
                 + "|" + "---:|" * len(kinds) + "\n")
    for i, s in enumerate(summaries):
        f = s["overall"]["failures"]
        name = s.get("label", s["agent"]) + (f" {PRIVILEGED_MARK}" if s["privileged"] else "")
        run = f"| {runs[i]} " if runs is not None else ""
        parts.append(f"{run}| {name} | {s['mode']} | " + " | ".join(str(f.get(k, 0)) for k in kinds) + " |\n")
    return "".join(parts)


def incomplete_line(summary: dict[str, Any]) -> str | None:
    """One line when episodes remain unfinished (infrastructure failures), else None."""
    ep = summary.get("episodes")
    if not isinstance(ep, dict) or not ep.get("unfinished"):
        return None
    o = summary["overall"]
    return (f"incomplete: {ep['unfinished']} of {ep['total']} episodes unfinished (infrastructure failures or "
            f"not run); TP {o['task_progress']:.2f} over the {ep['finished']} finished, "
            f"{o.get('task_progress_all', 0.0):.2f} over all {ep['total']} (unfinished as 0); "
            "rerun the same command to resume them")


def incomplete_notes(summaries: Sequence[dict[str, Any]], runs: Sequence[str] | None) -> list[str]:
    out = []
    for i, s in enumerate(summaries):
        line = incomplete_line(s)
        if line:
            out.append(f"\n**{runs[i] if runs is not None else s.get('label', s['agent'])}** {line}\n")
    return out


def write_reports(out: Path, summary: dict[str, Any], *, plots: bool = False) -> list[Path]:
    atomic_write_json(out / "summary.json", summary)
    atomic_write_text(out / "table.md", table_document([summary]))
    written = [out / "summary.json", out / "table.md"]
    if plots:
        written += write_plots(out, summary)
    return written


def plot_title(summary: dict[str, Any]) -> str:
    """``<run label> · <mode> · <instruction set> · n=<episodes>``: what a plot shows, read off the summary."""
    label = summary.get("label", summary["agent"]) + (f" {PRIVILEGED_MARK}" if summary["privileged"] else "")
    shown = (summary.get("config") or {}).get("instructions")
    instr = f"instructions {Path(str(shown)).name}" if shown else "original instructions"
    return f"{label} · {summary['mode']} · {instr} · n={summary['overall']['n']}"


def cell_label(cell: str, n: int) -> str:
    """``SOD/simple`` -> ``SOD\nEasy\nn=20`` (the tables' level names)."""
    suite, _, level = cell.partition("/")
    return f"{suite}\n{LEVEL_TITLES.get(level, level)}\nn={n}"


def write_plots(out: Path, summary: dict[str, Any]) -> list[Path]:
    """``tp_per_cell.png`` and ``failures_per_suite.png`` (matplotlib, Agg backend).

    Colours are fixed per series and failure category (:mod:`robosr.bench.palette`), so plots of
    different runs can be compared side by side; legends sit outside the bars.
    """
    from robosr.extras import require

    require("bench", "writing benchmark plots", ("matplotlib",))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    from robosr.bench.palette import FAILURE_TITLES, colour

    title = plot_title(summary)
    cells = list(summary["cells"])
    fig, ax = plt.subplots(figsize=(max(6.5, 0.95 * len(cells) + 2.5), 3.9))
    xs = range(len(cells))
    ax.bar([x - 0.2 for x in xs], [summary["cells"][c]["task_progress"] for c in cells], 0.4, label="official TP",
           color="#4c72b0")
    ax.bar([x + 0.2 for x in xs], [summary["cells"][c]["strict_task_progress"] for c in cells], 0.4,
           label="strict TP", color="#dd8452")
    ax.set_xticks(list(xs), [cell_label(c, summary["cells"][c]["n"]) for c in cells], fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.set_yticks([0, 0.2, 0.4, 0.6, 0.8, 1.0])
    ax.set_ylabel("Task Progress")
    ax.set_title(f"Task Progress per cell — {title}", fontsize=9)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.tight_layout()
    p1 = out / "tp_per_cell.png"
    fig.savefig(p1, dpi=120)
    plt.close(fig)

    suites = list(summary["suites"])
    kinds = [f.value for f in Failure] + sorted({k for s in suites for k in summary["suites"][s]["failures"]}
                                                 - {f.value for f in Failure})
    fig, ax = plt.subplots(figsize=(7.5, 3.6))
    ax.set_title(f"Failure categories per suite — {title}", fontsize=9)
    bottom = [0] * len(suites)
    for k in kinds:
        vals = [int(summary["suites"][s]["failures"].get(k, 0)) for s in suites]
        if any(vals):
            ax.bar(suites, vals, bottom=bottom, label=FAILURE_TITLES.get(k, k), color=colour(k))
            bottom = [b + v for b, v in zip(bottom, vals)]
    if any(bottom):
        ax.set_xticks(range(len(suites)), [f"{s}\nn={summary['suites'][s]['n']}" for s in suites], fontsize=8)
        ax.set_ylabel("failed episodes")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    else:
        ax.axis("off")
        ax.text(0.5, 0.5, f"no failures: all {summary['overall']['n']} episodes are True Successes",
                ha="center", va="center", fontsize=11, transform=ax.transAxes)
    fig.tight_layout()
    p2 = out / "failures_per_suite.png"
    fig.savefig(p2, dpi=120)
    plt.close(fig)
    return [p1, p2]


def compare(dirs: Sequence[str | Path]) -> str:
    """One markdown document (TP, strict TP, failures) over several run folders, one row each."""
    return table_document([load_summary(d) for d in dirs], runs=[Path(d).name or str(d) for d in dirs])
