"""Optimal planning over the world model (A*), and PDDL export for classical planners."""

from robosr.planning.search import PlanResult, PlanStatus, plan, plan_graph

__all__ = ["PlanResult", "PlanStatus", "plan", "plan_graph"]
