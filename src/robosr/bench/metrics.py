"""Benchmark metrics as pure functions of :class:`~robosr.bench.records.EpisodeRecord` values.

Task Progress (TP) is the mean final progress (official judge, or the strict
evaluator goal); success rate is the fraction of True Successes.

4-way classes (FORMAT.md §5), with "goal met" from the official judge (or the
strict goal for the ``strict_`` variants) and "ended on an invalid command"
meaning the episode's last agent turn was refused (a rule violation or an
A-B-A repetition; in ``reference`` mode exactly the episodes that ended with
``invalid_command``/``repetition``):

* True Success — goal met at the end, not ended on an invalid command;
* False Positive — ended on an invalid command after the goal had been met in
  some state of the episode (a refused command leaves the state unchanged, so
  this includes "goal met at the end");
* Goal Error — goal not met at the end, not ended on an invalid command
  (stopped early, unparseable reply, step limit, agent error);
* Planning Error — ended on an invalid command, goal never met.

Failure categories (the paper's, plus three for what they leave out), one per
episode that is not a True Success, first matching rule wins:

1. ended on an invalid command: the category of that command —
   Hallucination Error if it names an object or target not in the graph
   (``Reason.hallucination``), Common Sense Reasoning error if the rule is
   state-independent physical nonsense (``Reason.common_sense``: container
   into container, onto a cube/mug, moving fixed furniture ...), otherwise
   Planning Error (a state-dependent precondition, or an A-B-A repetition);
2. ``format`` — the reply held no command at all (unparseable), or ``grammar`` — it
   held a command-like line the grammar does not allow (``move all red_cubes into
   blue_box``, ``Action: pick up the cube``);
3. ``agent_error`` — the agent raised (a bug; infrastructure failures are not scored);
4. Goal Understanding Error — a *wrong object* was moved (an object that is not
   a goal subject ended in/on a goal target it was not at initially, or a goal
   subject was moved to a place that is neither a goal target nor the table),
   or the agent said END without the goal;
5. step limit: the category of the last refused (or, ``format``, unreadable) turn if
   there was one (feedback modes), else ``budget`` (valid commands only, goal not
   reached in time).

``refusals`` counts every refused command by the same categorisation
(interesting in ``feedback``/``perturb`` mode where refusals do not end the episode).

Episodes that ended on infrastructure (``EndReason.INFRASTRUCTURE``: the endpoint
or simulator failed, not the agent) are *unfinished*: :func:`aggregate` leaves
them out of every score and counts them as ``infrastructure``; the run reports them
separately and resumes them.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from enum import StrEnum
from typing import Any

from robosr.bench.records import EndReason, EpisodeRecord, Mode, StepRecord, StepStatus
from robosr.tasks.task import LEVELS, SUITES


class EpisodeClass(StrEnum):
    TRUE_SUCCESS = "true_success"
    FALSE_POSITIVE = "false_positive"
    GOAL_ERROR = "goal_error"
    PLANNING_ERROR = "planning_error"


class Failure(StrEnum):
    HALLUCINATION = "hallucination"
    PLANNING = "planning"
    COMMON_SENSE = "common_sense"
    GOAL_UNDERSTANDING = "goal_understanding"
    FORMAT = "format"  # no command in the reply
    GRAMMAR = "grammar"  # a command-like line the grammar does not allow
    AGENT_ERROR = "agent_error"
    BUDGET = "budget"


_REFUSED = (StepStatus.REFUSED, StepStatus.REPEATED)


_MISREAD = ("wrong", "not_parsed", "ungrounded")  # goal-accuracy outcomes that are Goal Understanding Errors


def _refused(r: EpisodeRecord, s: StepRecord) -> bool:
    """A refused command: a precondition refusal, or a refused repetition where that is a refusal
    (robosr's modes, and v1 reference runs whose guard ended the episode; GSR-bench's own guard in
    reference mode only skips the command)."""
    if s.status is StepStatus.REFUSED:
        return True
    return s.status is StepStatus.REPEATED and (r.mode is not Mode.REFERENCE or r.end_reason is EndReason.REPETITION)


_ACTION_LINE = re.compile(r"\baction\s*:\s*(\S.*)$", re.IGNORECASE)
_VERB_LINE = re.compile(r"^[\s*`>#-]*(?:\d+[.)]\s*)?(?:move|put|place|pick|open|close|take|grab|drop)\b\s+\S",
                        re.IGNORECASE)
_END_WORD = re.compile(r"^[\s*`'\".]*end[\s*`'\".!]*$", re.IGNORECASE)


def unreadable_category(reply: str) -> Failure:
    """``grammar`` when an unreadable reply still holds a command-like line (an ``Action:`` payload
    or a line starting with a manipulation verb), else ``format`` (no command at all)."""
    for line in reply.splitlines():
        m = _ACTION_LINE.search(line)
        if (m and not _END_WORD.match(m.group(1))) or _VERB_LINE.match(line):
            return Failure.GRAMMAR
    return Failure.FORMAT


def ended_on_invalid(r: EpisodeRecord) -> bool:
    return bool(r.steps) and _refused(r, r.steps[-1])


def episode_class(r: EpisodeRecord, *, strict: bool = False) -> EpisodeClass:
    met_end = r.strict_success if strict else r.official_success
    met_any = r.strict_met_any_step if strict else r.official_met_any_step
    if ended_on_invalid(r):
        return EpisodeClass.FALSE_POSITIVE if (met_any or met_end) else EpisodeClass.PLANNING_ERROR
    return EpisodeClass.TRUE_SUCCESS if met_end else EpisodeClass.GOAL_ERROR


def refusal_category(step: StepRecord) -> Failure:
    """Category of one refused command (rule 1 of the module docstring)."""
    if step.status not in _REFUSED:
        raise ValueError(f"step {step.index} was not refused (status {step.status.value})")
    if step.reason is not None and step.reason.hallucination:
        return Failure.HALLUCINATION
    if step.reason is not None and step.reason.common_sense:
        return Failure.COMMON_SENSE
    return Failure.PLANNING


def wrong_objects(r: EpisodeRecord) -> tuple[str, ...]:
    """Wrongly moved objects: a non-subject that ended on or in a goal target, or a goal subject that
    ended somewhere that is neither a goal target nor the table (the wrong destination)."""
    subjects, targets = set(r.goal_subjects), set(r.goal_targets)
    return tuple(
        o for o, _rel, parent in r.moved
        if (o not in subjects and parent in targets) or (o in subjects and parent not in targets and parent != "table")
    )


def failure_category(r: EpisodeRecord) -> Failure | None:
    """The one failure category of an episode (``None`` for a True Success, and for an unfinished
    episode, which is not the agent's to fail)."""
    if not r.finished or episode_class(r) is EpisodeClass.TRUE_SUCCESS:
        return None
    if r.goal_match in _MISREAD:  # the agent's parsed goal is not the task's: it misunderstood
        return Failure.GOAL_UNDERSTANDING
    if ended_on_invalid(r):
        return refusal_category(r.steps[-1])
    if r.end_reason is EndReason.UNPARSEABLE:
        return unreadable_category(r.steps[-1].reply) if r.steps else Failure.FORMAT
    if r.end_reason is EndReason.AGENT_ERROR:
        return Failure.AGENT_ERROR
    if wrong_objects(r) or r.end_reason is EndReason.AGENT_END:
        return Failure.GOAL_UNDERSTANDING
    bad = [s for s in r.steps if _refused(r, s) or s.status is StepStatus.UNPARSEABLE]
    if bad:
        return unreadable_category(bad[-1].reply) if bad[-1].status is StepStatus.UNPARSEABLE \
            else refusal_category(bad[-1])
    return Failure.BUDGET


def refusal_counts(r: EpisodeRecord) -> dict[Failure, int]:
    out: dict[Failure, int] = {}
    for s in r.steps:
        if _refused(r, s):
            k = refusal_category(s)
            out[k] = out.get(k, 0) + 1
    return out


def _mean(xs: Sequence[float]) -> float:
    return sum(xs) / len(xs) if xs else 0.0


def official_task_progress(records: Iterable[EpisodeRecord]) -> float:
    """TP as GSR-bench's analysis computes it: each episode's progress as a percentage rounded to one
    decimal, averaged over the episodes whose progress is defined (a 0-of-0 episode is left out)."""
    pcts = [round(100.0 * r.official_progress, 1) for r in records if r.official_progress is not None]
    return sum(pcts) / len(pcts) / 100.0 if pcts else 0.0


def aggregate(records: Iterable[EpisodeRecord]) -> dict[str, Any]:
    """TP, success, classes, failures and refusals over a group of finished episodes; episodes the
    machinery failed (``infrastructure``) are counted apart and never scored as the agent's; and the
    tokens the agent reported."""
    every = list(records)
    rs = [r for r in every if r.finished]
    n = len(rs)
    classes = {c.value: 0 for c in EpisodeClass}
    strict_classes = {c.value: 0 for c in EpisodeClass}
    failures = {f.value: 0 for f in Failure}
    refusals = {f.value: 0 for f in Failure
                if f not in (Failure.FORMAT, Failure.GRAMMAR, Failure.AGENT_ERROR, Failure.BUDGET)}
    for r in rs:
        classes[episode_class(r).value] += 1
        strict_classes[episode_class(r, strict=True).value] += 1
        f = failure_category(r)
        if f is not None:
            failures[f.value] += 1
        for k, v in refusal_counts(r).items():
            refusals[k.value] += v
    return {
        "n": n,
        "scored": sum(1 for r in rs if r.official_progress is not None),
        "undefined_progress": sum(1 for r in rs if r.official_progress is None),
        "infrastructure": len(every) - n,
        "task_progress": official_task_progress(rs),
        "task_progress_all": (official_task_progress(rs) * sum(1 for r in rs if r.official_progress is not None)
                              / max(1, sum(1 for r in every if r.official_progress is not None or not r.finished))),
        "strict_task_progress": _mean([r.strict_progress for r in rs]),
        "success_rate": classes[EpisodeClass.TRUE_SUCCESS.value] / n if n else 0.0,
        "strict_success_rate": strict_classes[EpisodeClass.TRUE_SUCCESS.value] / n if n else 0.0,
        "classes": classes,
        "strict_classes": strict_classes,
        "failures": failures,
        "refusals": refusals,
        "mean_executed": _mean([r.executed for r in rs]),
        "mean_attempts": _mean([len(r.steps) for r in rs]),
        "perturbations": sum(len(r.perturbations) for r in rs),
        "end_reasons": {e.value: sum(1 for r in rs if r.end_reason is e) for e in EndReason},
        "tokens": token_totals(every),
    }


def token_totals(records: Iterable[EpisodeRecord]) -> dict[str, int] | None:
    """Prompt/completion tokens summed over every turn that reported usage (``None``: no turn did).
    Reads ``step.usage`` (``prompt_tokens``/``completion_tokens``) where the records carry it."""
    prompt = completion = turns = 0
    for r in records:
        for s in r.steps:
            u = getattr(s, "usage", None)
            if u is None:
                continue
            get = u.get if isinstance(u, dict) else (lambda k, _u=u: getattr(_u, k, 0))
            prompt += int(get("prompt_tokens") or 0)
            completion += int(get("completion_tokens") or 0)
            turns += 1
    if not turns:
        return None
    return {"prompt_tokens": prompt, "completion_tokens": completion, "turns": turns}


def _order(keys: Iterable[str], canonical: Sequence[str]) -> list[str]:
    ks = set(keys)
    return [k for k in canonical if k in ks] + sorted(ks - set(canonical))


CELL_ORDER = tuple(f"{s}/{lv}" for s in SUITES for lv in LEVELS)


def summarise(records: Iterable[EpisodeRecord]) -> dict[str, Any]:
    """Aggregates per cell (``"SOD/simple"``), per suite, per level and overall."""
    rs = list(records)
    by_cell: dict[str, list[EpisodeRecord]] = {}
    by_suite: dict[str, list[EpisodeRecord]] = {}
    by_level: dict[str, list[EpisodeRecord]] = {}
    for r in rs:
        by_cell.setdefault(r.cell, []).append(r)
        by_suite.setdefault(r.suite or "-", []).append(r)
        by_level.setdefault(r.level or "-", []).append(r)
    return {
        "cells": {k: aggregate(by_cell[k]) for k in _order(by_cell, CELL_ORDER)},
        "suites": {k: aggregate(by_suite[k]) for k in _order(by_suite, SUITES)},
        "levels": {k: aggregate(by_level[k]) for k in _order(by_level, LEVELS)},
        "overall": aggregate(rs),
    }
