"""Goal parsers: (instruction, observed scene graph) -> a robosr ``Goal`` or a typed refusal.

Registered config classes (``GOAL_PARSERS``): ``rules`` (the interpreter's reader, refusing on any
unexplained content word), ``model`` (the shipped fine-tuned SmolLM2 with grammar-constrained
decoding), ``llm`` (an OpenAI-compatible endpoint, few-shot) and ``cascade`` (an ordered fall-through).
Importing this package registers them all; none imports torch until a model parser is built.
"""

from robosr.agents.goalparse.base import (
    GOAL_PARSERS,
    GoalParse,
    GoalParser,
    GoalParserConfig,
    RefusalReason,
    build_parser,
    parser_config,
)
from robosr.agents.goalparse.cascade import CascadeConfig
from robosr.agents.goalparse.llm import LLMGoalParserConfig
from robosr.agents.goalparse.model import ModelGoalParserConfig
from robosr.agents.goalparse.rules import RulesParserConfig

__all__ = ["GOAL_PARSERS", "CascadeConfig", "GoalParse", "GoalParser", "GoalParserConfig", "LLMGoalParserConfig",
           "ModelGoalParserConfig", "RefusalReason", "RulesParserConfig", "build_parser", "parser_config"]
