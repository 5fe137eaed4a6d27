"""``llm``: any OpenAI-compatible endpoint, few-shot prompt from :mod:`robosr.prompts.goals`.

The HTTP client is the ``llm`` agent's (:meth:`robosr.agents.llm.LLMAgent.complete`: retries, typed
errors).  With ``json_schema=True`` the request asks for a JSON object ``{"goal": "<goal text>"}``
(``response_format`` of type ``json_schema``); either way the goal text is parsed and grounded with the
goal grammar, so a malformed or ungrounded reply is a typed refusal, never a goal.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import ClassVar

from robosr.agents.goalparse.base import GOAL_PARSERS, GoalParse, GoalParserConfig, RefusalReason, from_goal_text
from robosr.errors import RobosrError
from robosr.prompts.goals import llm_goal_messages
from robosr.schema.graph import SceneGraph

GOAL_JSON_SCHEMA = {"type": "json_schema", "json_schema": {
    "name": "robosr_goal", "strict": True,
    "schema": {"type": "object", "properties": {"goal": {"type": "string"}}, "required": ["goal"],
               "additionalProperties": False}}}


class LLMGoalParser:
    name = "llm"

    def __init__(self, cfg: LLMGoalParserConfig) -> None:
        from robosr.agents.llm import LLMConfig

        extra = {"response_format": GOAL_JSON_SCHEMA} if cfg.json_schema else {}
        self.cfg = cfg
        self.client = LLMConfig(base_url=cfg.base_url, model=cfg.model, api_key_env=cfg.api_key_env,
                                temperature=0.0, top_p=1.0, max_tokens=cfg.max_tokens, timeout=cfg.timeout,
                                retries=cfg.retries, extra_body=json.dumps(extra) if extra else "").build()

    def parse(self, instruction: str, graph: SceneGraph) -> GoalParse:
        try:
            reply = self.client.complete(llm_goal_messages(graph, instruction))
        except RobosrError as exc:
            return GoalParse(self.name, None, "", RefusalReason.BACKEND, str(exc))
        text = reply
        if self.cfg.json_schema:
            try:
                doc = json.loads(reply)
                text = doc["goal"] if isinstance(doc, dict) and isinstance(doc.get("goal"), str) else reply
            except json.JSONDecodeError:
                text = reply  # a server without json_schema support answers in plain text
        return from_goal_text(self.name, text.strip().strip("`"), graph)


@GOAL_PARSERS.register("llm")
@dataclass(frozen=True)
class LLMGoalParserConfig(GoalParserConfig):
    name: ClassVar[str] = "llm"
    base_url: str = "http://127.0.0.1:8000/v1"
    model: str = ""
    api_key_env: str = "OPENAI_API_KEY"
    json_schema: bool = True
    max_tokens: int = 256
    timeout: float = 60.0
    retries: int = 2

    def build(self) -> LLMGoalParser:
        return LLMGoalParser(self)
