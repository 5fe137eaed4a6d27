"""Declarative domains: action schemas, relational states, goals and planning beyond GSR-bench.

A domain file (YAML/JSON, ``format: robosr.domain``, version 1, checked against the
JSON Schema shipped here) defines relations, states, categories and actions;
:func:`load_domain` compiles it and :class:`DomainWorld` runs it over a scene graph
as the semantics profile ``domain:<name>``.  Shipped: ``gsr`` (GSR-bench's validator and
simulator, bug for bug), ``robosr`` (the built-in robosr rules), both written as domains
and checked against the built-in profiles, and ``household`` (the paper's demonstrations).
"""

from __future__ import annotations

from robosr.domains.goals import DGoal, ground_goal, parse_goal_text
from robosr.domains.load import load_domain, shipped_domains, shipped_tasks, world_for_profile
from robosr.domains.spec import Domain
from robosr.domains.tasks import DomainTask, load_task, load_tasks
from robosr.domains.world import DAction, DomainWorld, DOutcome, DState

__all__ = ["DAction", "DGoal", "DOutcome", "DState", "Domain", "DomainTask", "DomainWorld", "ground_goal",
           "load_domain", "load_task", "load_tasks", "parse_goal_text", "shipped_domains", "shipped_tasks",
           "world_for_profile"]
