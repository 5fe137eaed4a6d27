"""World model: GSR-bench commands, preconditions and effects; goals and their evaluation."""

from robosr.world.commands import Command, Prep, Verb, extract_command, format_command, parse_command
from robosr.world.goal_io import goal_from_json, goal_to_json
from robosr.world.goals import (
    AnyOf,
    Assignment,
    ConditionResult,
    Goal,
    GoalEvaluation,
    GroundGoal,
    HasState,
    Located,
    NotLocated,
    Selector,
    evaluate,
    goal_objects,
    ground,
)
from robosr.world.model import Action, GraphOutcome, Note, Outcome, Reason, State, World, apply_command

__all__ = [
    "Action", "AnyOf", "Assignment", "Command", "ConditionResult", "Goal", "GoalEvaluation", "GraphOutcome",
    "GroundGoal", "HasState", "Located", "Note", "NotLocated", "Outcome", "Prep", "Reason", "Selector", "State",
    "Verb", "World", "apply_command", "evaluate", "extract_command", "format_command", "goal_from_json",
    "goal_objects", "goal_to_json", "ground", "parse_command",
]
