"""Metrics on hand-made records: each class and each failure rule, and the aggregates."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import pytest

from robosr.bench.metrics import (
    EpisodeClass,
    Failure,
    aggregate,
    episode_class,
    failure_category,
    refusal_counts,
    summarise,
    wrong_objects,
)
from robosr.bench.records import EndReason, EpisodeRecord, Mode, StepRecord, StepStatus
from robosr.world.model import Reason


def step(status: StepStatus, reason: Reason | None = None, i: int = 0) -> StepRecord:
    return StepRecord(i, ("table",), (), "reply", None if status is StepStatus.END else "move a in b", status,
                      reason)


OK = step(StepStatus.EXECUTED)
END = step(StepStatus.END)


def rec(steps: tuple[StepRecord, ...], end: EndReason, *, met: bool = False, met_any: bool | None = None,
        progress: float | None = None, **kw: Any) -> EpisodeRecord:
    base = EpisodeRecord(
        task_id="t", number=1, suite="SOD", level="simple", family="move_all", agent="x", privileged=False,
        mode=Mode.REFERENCE, seed=0, max_steps=14, instruction="i", steps=steps, end_reason=end,
        final_nodes=(), final_edges=(), official_progress=(1.0 if met else 0.5) if progress is None else progress,
        official_success=met, strict_progress=1.0 if met else 0.5, strict_success=met,
        official_met_any_step=met if met_any is None else met_any,
        strict_met_any_step=met if met_any is None else met_any,
        goal_subjects=("red_cube1", "red_cube2"), goal_targets=("red_box",), moved=(),
    )
    return replace(base, **kw)


def test_true_success_goal_met_and_last_command_valid() -> None:
    r = rec((OK, OK, END), EndReason.AGENT_END, met=True)
    assert episode_class(r) is EpisodeClass.TRUE_SUCCESS and failure_category(r) is None
    # step limit with the goal met is still a True Success (last command valid)
    assert episode_class(rec((OK, OK), EndReason.STEP_LIMIT, met=True)) is EpisodeClass.TRUE_SUCCESS


def test_false_positive_goal_met_then_invalid_command() -> None:
    r = rec((OK, OK, step(StepStatus.REFUSED, Reason.TARGET_CLOSED)), EndReason.INVALID_COMMAND, met=True)
    assert episode_class(r) is EpisodeClass.FALSE_POSITIVE
    # goal met earlier, undone by a valid move, then an invalid command: still a False Positive
    r2 = rec((OK, OK, OK, step(StepStatus.REFUSED, Reason.UNKNOWN_OBJECT)), EndReason.INVALID_COMMAND,
             met=False, met_any=True)
    assert episode_class(r2) is EpisodeClass.FALSE_POSITIVE and failure_category(r2) is Failure.HALLUCINATION


def test_goal_error_and_planning_error() -> None:
    assert episode_class(rec((OK, END), EndReason.AGENT_END)) is EpisodeClass.GOAL_ERROR
    assert episode_class(rec((step(StepStatus.UNPARSEABLE),), EndReason.UNPARSEABLE)) is EpisodeClass.GOAL_ERROR
    assert episode_class(rec((OK,) * 14, EndReason.STEP_LIMIT)) is EpisodeClass.GOAL_ERROR
    pe = rec((OK, step(StepStatus.REFUSED, Reason.SOURCE_CLOSED)), EndReason.INVALID_COMMAND)
    assert episode_class(pe) is EpisodeClass.PLANNING_ERROR
    rep = rec((OK, OK, step(StepStatus.REPEATED)), EndReason.REPETITION)
    assert episode_class(rep) is EpisodeClass.PLANNING_ERROR and failure_category(rep) is Failure.PLANNING


def test_strict_classes_use_the_strict_goal() -> None:
    r = replace(rec((OK, END), EndReason.AGENT_END, met=True), strict_success=False, strict_met_any_step=False)
    assert episode_class(r) is EpisodeClass.TRUE_SUCCESS
    assert episode_class(r, strict=True) is EpisodeClass.GOAL_ERROR


@pytest.mark.parametrize(("reason", "failure"), [
    (Reason.UNKNOWN_OBJECT, Failure.HALLUCINATION),
    (Reason.UNKNOWN_TARGET, Failure.HALLUCINATION),
    (Reason.CONTAINER_INTO_CONTAINER, Failure.COMMON_SENSE),
    (Reason.TARGET_IS_CUBE_OR_MUG, Failure.COMMON_SENSE),
    (Reason.NOT_MOVABLE, Failure.COMMON_SENSE),
    (Reason.TARGET_CLOSED, Failure.PLANNING),
    (Reason.OBJECT_COVERED, Failure.PLANNING),
    (Reason.TARGET_DRAWER_BLOCKED, Failure.PLANNING),
    (Reason.ALREADY_THERE, Failure.PLANNING),
])
def test_invalid_command_failure_categories(reason: Reason, failure: Failure) -> None:
    r = rec((OK, step(StepStatus.REFUSED, reason)), EndReason.INVALID_COMMAND)
    assert failure_category(r) is failure


def test_goal_understanding_stopped_early_or_wrong_objects() -> None:
    assert failure_category(rec((OK, END), EndReason.AGENT_END)) is Failure.GOAL_UNDERSTANDING
    wrong = rec((OK,) * 14, EndReason.STEP_LIMIT, moved=(("blue_cube1", "in", "red_box"),))
    assert wrong_objects(wrong) == ("blue_cube1",)
    assert failure_category(wrong) is Failure.GOAL_UNDERSTANDING
    wrong_target = rec((OK,) * 14, EndReason.STEP_LIMIT, moved=(("red_cube1", "in", "blue_box"),))
    assert wrong_objects(wrong_target) == ("red_cube1",)
    assert failure_category(wrong_target) is Failure.GOAL_UNDERSTANDING
    # moving a blocker to the table or a goal subject to the target is not a wrong object
    fine = rec((OK,) * 14, EndReason.STEP_LIMIT, moved=(("blue_box", "on", "table"), ("red_cube1", "in", "red_box"),
                                                      ("red_cube2", "on", "table")))
    assert wrong_objects(fine) == () and failure_category(fine) is Failure.BUDGET


def test_format_agent_error_and_feedback_mode_attribution() -> None:
    assert failure_category(rec((step(StepStatus.UNPARSEABLE),), EndReason.UNPARSEABLE)) is Failure.FORMAT
    assert failure_category(rec((step(StepStatus.ERROR),), EndReason.AGENT_ERROR,
                                error="BackendError: down")) is Failure.AGENT_ERROR
    # feedback mode: refusals then the budget runs out on a valid command -> the last refusal's category
    fb = rec((step(StepStatus.REFUSED, Reason.UNKNOWN_OBJECT), step(StepStatus.REFUSED, Reason.TARGET_CLOSED), OK),
             EndReason.STEP_LIMIT, mode=Mode.FEEDBACK)
    assert episode_class(fb) is EpisodeClass.GOAL_ERROR and failure_category(fb) is Failure.PLANNING
    assert refusal_counts(fb) == {Failure.HALLUCINATION: 1, Failure.PLANNING: 1}
    # a feedback episode that recovers from refusals is a True Success with refusals counted
    ok = rec((step(StepStatus.REFUSED, Reason.TARGET_IS_CUBE_OR_MUG), OK, END), EndReason.AGENT_END, met=True)
    assert failure_category(ok) is None and aggregate([ok])["refusals"]["common_sense"] == 1


def test_aggregate_and_summarise() -> None:
    records = [
        rec((OK, END), EndReason.AGENT_END, met=True),
        rec((OK, END), EndReason.AGENT_END, progress=0.5),
        replace(rec((OK, step(StepStatus.REFUSED, Reason.UNKNOWN_OBJECT)), EndReason.INVALID_COMMAND, progress=0.0),
                suite="GCG", level="complex"),
    ]
    agg = aggregate(records)
    assert agg["n"] == 3
    assert agg["task_progress"] == pytest.approx(0.5)
    assert agg["success_rate"] == pytest.approx(1 / 3)
    assert agg["classes"] == {"true_success": 1, "false_positive": 0, "goal_error": 1, "planning_error": 1}
    assert agg["failures"]["goal_understanding"] == 1 and agg["failures"]["hallucination"] == 1
    assert agg["end_reasons"]["invalid_command"] == 1
    s = summarise(records)
    assert list(s["cells"]) == ["SOD/simple", "GCG/complex"]
    assert s["cells"]["SOD/simple"]["n"] == 2 and s["cells"]["SOD/simple"]["task_progress"] == pytest.approx(0.75)
    assert list(s["suites"]) == ["SOD", "GCG"] and list(s["levels"]) == ["simple", "complex"]
    assert s["overall"] == agg
    assert aggregate([])["n"] == 0 and aggregate([])["task_progress"] == 0.0


def test_task_progress_as_the_benchmarks_analysis_computes_it() -> None:
    # each percentage rounded to one decimal; a 0-of-0 episode (progress undefined) is left out of the mean
    # but still counts its success; an infrastructure failure is not the agent's and is counted apart
    third = rec((OK, END), EndReason.AGENT_END, progress=1 / 3)
    empty = rec((END,), EndReason.AGENT_END, met=True, progress=None, task_id="e", official_progress=None)
    down = rec((step(StepStatus.ERROR),), EndReason.INFRASTRUCTURE, task_id="d", progress=0.0)
    agg = aggregate([third, empty, down])
    assert agg["task_progress"] == pytest.approx(0.333)  # round(33.333.., 1) = 33.3
    assert (agg["n"], agg["scored"], agg["undefined_progress"], agg["infrastructure"]) == (2, 1, 1, 1)
    assert agg["success_rate"] == pytest.approx(0.5)
    assert agg["task_progress_all"] == pytest.approx(0.333 / 2)  # the unfinished episode counted as 0
