"""Official and strict scores of a task's final scene graph."""

from __future__ import annotations

from dataclasses import dataclass

from robosr.schema.graph import SceneGraph
from robosr.tasks.gsr.judge import JudgeKind, Score, official_score
from robosr.tasks.task import Task
from robosr.world.goals import GoalEvaluation, GroundGoal, evaluate
from robosr.world.model import State


@dataclass(frozen=True, slots=True)
class TaskScores:
    official: Score
    strict: Score
    evaluation: GoalEvaluation


def strict_score(task: Task, final: SceneGraph) -> tuple[Score, GoalEvaluation]:
    """The evaluator goal checked exactly: ``in`` means in, colours per drawer are checked, and an
    empty selection is not a success (the task selects nothing, so nothing was achieved)."""
    return _strict(task, evaluate(task.goal, final, initial=task.graph))


def _strict(task: Task, ev: GoalEvaluation) -> tuple[Score, GoalEvaluation]:
    if task.judge is not None and task.judge.kind is JudgeKind.MOVE_ALL and not task.judge.objects:
        return Score(0.0, False, "empty selection"), ev
    return Score(ev.progress, ev.satisfied, "; ".join(ev.unmet[:5])), ev


def score_final(task: Task, final: SceneGraph) -> TaskScores:
    strict, ev = strict_score(task, final)
    official = official_score(task.judge, final) if task.judge is not None else strict
    return TaskScores(official, strict, ev)


def score_state(task: Task, goal: GroundGoal, state: State, final: SceneGraph) -> TaskScores:
    """:func:`score_final` for a caller that already holds the task's compiled goal and the final
    state (``final`` must be that state's graph): no recompiling per episode."""
    strict, ev = _strict(task, goal.evaluate(state))
    official = official_score(task.judge, final) if task.judge is not None else strict
    return TaskScores(official, strict, ev)
