"""The goal-parser seam: a typed outcome, the registry, and text -> grounded goal."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, ClassVar, Protocol

from robosr.errors import ConfigError, GoalError
from robosr.registry import Registry
from robosr.schema.graph import SceneGraph
from robosr.world.goal_ground import ground_names
from robosr.world.goal_text import GoalGroundingError, GoalSyntaxError, parse_goal_text, render_goal
from robosr.world.goals import Goal


class RefusalReason(StrEnum):
    NOT_UNDERSTOOD = "not_understood"  # the rules reader failed (its own reason is in ``detail``)
    UNEXPLAINED_WORDS = "unexplained_words"  # content words the rules reader could not account for
    SYNTAX = "syntax"  # the reply is not goal text
    GROUNDING = "grounding"  # goal text naming what the scene does not have (or ambiguously)
    BACKEND = "backend"  # the endpoint or model failed
    ALL_REFUSED = "all_refused"  # a cascade whose every parser refused


@dataclass(frozen=True, slots=True)
class GoalParse:
    """A parse: ``goal`` (grounded on the observed graph) or a refusal with a reason."""

    parser: str
    goal: Goal | None
    text: str = ""  # the goal text (what the model wrote / the rules goal rendered)
    reason: RefusalReason | None = None
    detail: str = ""
    tried: tuple[str, ...] = ()  # cascade: the parsers asked, in order

    @property
    def ok(self) -> bool:
        return self.goal is not None

    def to_json(self) -> dict[str, Any]:
        return {"parser": self.parser, "ok": self.ok, "text": self.text,
                "reason": self.reason.value if self.reason else None, "detail": self.detail,
                "tried": list(self.tried)}


class GoalParser(Protocol):
    name: str

    def parse(self, instruction: str, graph: SceneGraph) -> GoalParse: ...


GOAL_PARSERS: Registry[type[GoalParserConfig]] = Registry("goal parser")


@dataclass(frozen=True)
class GoalParserConfig:
    name: ClassVar[str] = ""

    def build(self) -> GoalParser:
        raise NotImplementedError


def parser_config(name: str, options: dict[str, Any] | None = None) -> GoalParserConfig:
    cls = GOAL_PARSERS.get(name)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    opts = dict(options or {})
    unknown = sorted(set(opts) - set(fields))
    if unknown:
        raise ConfigError(f"goal parser {name!r} has no option(s) {unknown}; options: {sorted(fields)}")
    return cls(**opts)


def build_parser(name: str, **options: Any) -> GoalParser:
    return parser_config(name, options).build()


def from_goal_text(parser: str, text: str, graph: SceneGraph) -> GoalParse:
    """Goal text -> a grounded parse, or a refusal that says what failed (syntax token / missing names)."""
    text = text.strip()
    try:
        goal = ground_names(parse_goal_text(text), graph)
    except GoalSyntaxError as exc:
        return GoalParse(parser, None, text, RefusalReason.SYNTAX, str(exc))
    except GoalGroundingError as exc:
        return GoalParse(parser, None, text, RefusalReason.GROUNDING, str(exc))
    except GoalError as exc:
        return GoalParse(parser, None, text, RefusalReason.SYNTAX, str(exc))
    try:
        rendered = render_goal(goal)
    except GoalError:
        rendered = text
    return GoalParse(parser, goal, rendered)
