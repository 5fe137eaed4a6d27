"""Tasks: a scene, an instruction and the evaluator's goal; GSR-bench import and scoring."""

from robosr.tasks.task import Task, load_tasks, save_tasks, task_from_json, task_to_json

__all__ = ["Task", "load_tasks", "save_tasks", "task_from_json", "task_to_json"]
