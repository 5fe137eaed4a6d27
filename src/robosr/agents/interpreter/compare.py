"""Goal comparison for the interpreter: the canonical form lives in :mod:`robosr.world.goal_canon`."""

from __future__ import annotations

from robosr.world.goal_canon import Canon as Signature
from robosr.world.goal_canon import canonical as goal_signature
from robosr.world.goal_canon import same_goal

__all__ = ["Signature", "goal_signature", "same_goal"]
