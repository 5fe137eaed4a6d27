"""The ``interpreter`` agent: instruction + observed scene graph -> goal -> plan, re-checked every step.

Goal inference (:func:`interpret`) is separate from acting (:class:`InterpreterAgent`) so the
data engine can reuse it; importing this package registers the agent as ``interpreter``.
"""

from robosr.agents.interpreter.agent import AgentStatus, Correction, InterpreterAgent, InterpreterConfig, Mismatch
from robosr.agents.interpreter.compare import goal_signature, same_goal
from robosr.agents.interpreter.interpret import FailureReason, GoalKind, Interpretation, interpret

__all__ = ["AgentStatus", "Correction", "FailureReason", "GoalKind", "Interpretation", "InterpreterAgent",
           "InterpreterConfig", "Mismatch", "goal_signature", "interpret", "same_goal"]
