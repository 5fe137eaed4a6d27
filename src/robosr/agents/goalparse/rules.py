"""``rules``: the interpreter's reader as a goal parser that refuses rather than guesses.

Behaviour is :func:`robosr.agents.interpreter.interpret` unchanged, plus one rule: when a content word
of the instruction is left unexplained (a token the lexicon does not know and that is no scene name,
e.g. "shelf", "quickly", "heavy"), the parse is refused (``unexplained_words``) so a cascade falls
through to a learned parser instead of acting on a partial reading.  ``strict=False`` keeps the old
interpreter's leniency.  And with ``check`` (the default) a reading the model's answer check
(:func:`robosr.agents.goalparse.faithful.unaccounted`) finds wanting is refused the same way: the rules
read "the third drawer from the top" as the top one, or "each red cube" into any drawer, where the
instruction names one.  On 6,000 training rows the check turned 75 of the reader's 90 wrong answers
into refusals, and 9 more that goal accuracy passes only because a choice of drawers includes the one
named or every drawer starts closed; none of the other 2,666.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from robosr.agents.goalparse.base import GOAL_PARSERS, GoalParse, GoalParserConfig, RefusalReason
from robosr.agents.interpreter.interpret import Interpretation, interpret
from robosr.agents.interpreter.lexicon import Tag
from robosr.agents.interpreter.parse import parse
from robosr.errors import GoalError
from robosr.schema.graph import SceneGraph
from robosr.world.goal_text import render_goal
from robosr.world.goals import Assignment


def unexplained_words(instruction: str, graph: SceneGraph) -> tuple[str, ...]:
    """Words of ``instruction`` the rules reader has no reading for."""
    if not instruction.strip():
        return ()
    return tuple(dict.fromkeys(t.text for t in parse(instruction, graph).tokens if t.tag is Tag.UNKNOWN))


class RulesParser:
    name = "rules"

    def __init__(self, strict: bool = True, check: bool = True) -> None:
        self.strict, self.check = strict, check
        self.last: Interpretation | None = None

    def parse(self, instruction: str, graph: SceneGraph) -> GoalParse:
        it = interpret(instruction, graph)
        self.last = it
        if it.goal is None:
            why = it.failure.value if it.failure else "not understood"
            return GoalParse(self.name, None, "", RefusalReason.NOT_UNDERSTOOD, f"{why}: {it.message}")
        if any(isinstance(c, Assignment) and not c.groups for c in it.goal.conditions):
            # "milk, the popcorn, plus the book ... in separate layers": the groups were lost on the way
            return GoalParse(self.name, None, "", RefusalReason.NOT_UNDERSTOOD,
                             "the reading sends no group to the distinct places")
        if self.strict and (words := unexplained_words(instruction, graph)):
            return GoalParse(self.name, None, "", RefusalReason.UNEXPLAINED_WORDS,
                             f"no reading for {', '.join(repr(w) for w in words)}")
        try:
            text = render_goal(it.goal)
        except GoalError:
            text = it.message
        if self.strict and self.check:
            from robosr.agents.goalparse.faithful import unaccounted

            if left := unaccounted(instruction, it.goal, graph):
                return GoalParse(self.name, None, text, RefusalReason.UNEXPLAINED_WORDS,
                                 f"the reading {text!r} leaves {', '.join(left)} unexplained")
        return GoalParse(self.name, it.goal, text)


@GOAL_PARSERS.register("rules")
@dataclass(frozen=True)
class RulesParserConfig(GoalParserConfig):
    """``strict``: refuse when a word has no reading; ``check``: also when the answer check finds the
    reading wanting (both only when ``strict``)."""

    name: ClassVar[str] = "rules"
    strict: bool = True
    check: bool = True

    def build(self) -> RulesParser:
        return RulesParser(self.strict, self.check)
