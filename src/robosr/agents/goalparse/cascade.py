"""``cascade``: ask parsers in order; fall through on any refusal (not understood, unexplained words,
syntax, grounding, backend).  Default: ``rules`` then ``model``; ``llm`` is appended only when an
endpoint is configured (``llm_model`` set)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

from robosr.agents.goalparse.base import GOAL_PARSERS, GoalParse, GoalParser, GoalParserConfig, RefusalReason
from robosr.errors import ConfigError
from robosr.schema.graph import SceneGraph


class _Lazy:
    """A parser built on first use (the model parser's weights load only if the rules refuse)."""

    def __init__(self, name: str, make: Callable[[], GoalParser]) -> None:
        self.name = name
        self._make = make
        self._parser: GoalParser | None = None

    def parse(self, instruction: str, graph: SceneGraph) -> GoalParse:
        if self._parser is None:
            self._parser = self._make()
        return self._parser.parse(instruction, graph)


class CascadeParser:
    name = "cascade"

    def __init__(self, parsers: list[GoalParser]) -> None:
        self.parsers = parsers

    def parse(self, instruction: str, graph: SceneGraph) -> GoalParse:
        tried: list[str] = []
        why: list[str] = []
        for p in self.parsers:
            out = p.parse(instruction, graph)
            tried.append(p.name)
            if out.ok:
                return GoalParse(out.parser, out.goal, out.text, None, out.detail, tuple(tried))
            why.append(f"{p.name}: {out.reason.value if out.reason else '?'} ({out.detail})")
        return GoalParse(self.name, None, "", RefusalReason.ALL_REFUSED, "; ".join(why), tuple(tried))


@GOAL_PARSERS.register("cascade")
@dataclass(frozen=True)
class CascadeConfig(GoalParserConfig):
    name: ClassVar[str] = "cascade"
    order: str = "rules,model"  # comma-separated parser names (each with its default options)
    llm_base_url: str = "http://127.0.0.1:8000/v1"
    llm_model: str = ""  # set: 'llm' is appended (unless already in ``order``)
    model_adapter: str = ""  # the model parser's adapter (default: the shipped one)
    model_quantize: str = ""  # the model parser's ``quantize`` ("" or "int8")

    def build(self) -> CascadeParser:
        from robosr.agents.goalparse.base import build_parser, parser_config
        from robosr.agents.goalparse.llm import LLMGoalParserConfig
        from robosr.agents.goalparse.model import model_options

        names = [n.strip() for n in self.order.split(",") if n.strip()]
        if not names or "cascade" in names:
            raise ConfigError(f"cascade order {self.order!r} must list parsers other than 'cascade'")
        if "llm" in names and not self.llm_model:
            raise ConfigError("cascade lists 'llm' but llm_model is not set")
        if self.llm_model and "llm" not in names:
            names.append("llm")
        llm = LLMGoalParserConfig(base_url=self.llm_base_url, model=self.llm_model)
        parsers: list[GoalParser] = []
        for n in names:
            if n == "llm":
                parsers.append(_Lazy(n, llm.build))
            else:
                opts = model_options(self.model_adapter, self.model_quantize) if n == "model" else {}
                parser_config(n, opts)  # unknown names or options fail now, not at the first refusal
                parsers.append(_Lazy(n, lambda n=n, opts=opts: build_parser(n, **opts)))  # type: ignore[misc]
        return CascadeParser(parsers)
