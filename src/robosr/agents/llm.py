"""``llm``: any OpenAI-compatible chat-completions endpoint (vLLM, llama.cpp server, Ollama, hosted APIs).

Standard library only (``urllib``): one POST to ``{base_url}/chat/completions``
per turn.  Connection errors, timeouts, HTTP 429 and 5xx are retried with
exponential backoff (``backoff * 2**attempt`` seconds); other HTTP errors and
malformed responses raise :class:`~robosr.errors.BackendError` at once, with the
status and the start of the body.  The API key is read from the environment
variable named by ``api_key_env`` (never stored in configs or records).

Prompts come from :mod:`robosr.prompts`: ``reference`` (default) is
GSR-bench's three-message protocol; ``robosr`` is the compact planning chat
format (history and refusal feedback included).  With the reference prompt in
``feedback``/``perturb`` mode a refusal is passed on as one extra user message,
since the reference protocol has no slot for it.  Reasoning blocks
(``<think>...</think>``) are removed from replies by default so that an
``Action:`` line inside the model's deliberation is never executed.
"""

from __future__ import annotations

import http.client
import json
import os
import re
import time
import urllib.error
import urllib.request
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from robosr.agents.base import AGENTS, AgentConfig, Observation
from robosr.errors import BackendError, ConfigError
from robosr.prompts import Message, reference_messages, robosr_planning_messages
from robosr.schema.graph import SceneGraph

if TYPE_CHECKING:
    from robosr.tasks.task import Task

PROMPT_STYLES = ("reference", "robosr")
_RETRY_STATUS = frozenset({408, 409, 429, 500, 502, 503, 504})
_THINK = re.compile(r"<think>.*?</think>", re.DOTALL)


@AGENTS.register("llm")
@dataclass(frozen=True, slots=True)
class LLMConfig(AgentConfig):
    name: ClassVar[str] = "llm"
    privileged: ClassVar[bool] = False

    base_url: str = "http://127.0.0.1:8000/v1"
    model: str = ""
    api_key_env: str = "OPENAI_API_KEY"  # name of the environment variable; unset means no key
    temperature: float = 1.0
    top_p: float = 0.9
    max_tokens: int = 1024  # a cap, not a target: thinking models need room before the Action line
    timeout: float = 60.0  # seconds per HTTP request
    retries: int = 3  # extra attempts after the first
    backoff: float = 1.0  # seconds before the first retry; doubles each time
    prompt: str = "reference"
    seed: int | None = None  # passed to the endpoint when set (vLLM, OpenAI honour it)
    strip_think: bool = True  # drop <think>...</think> blocks (Qwen3, DeepSeek-R1) before the command is read
    # JSON object merged into every request body, for server extensions such as vLLM's
    # '{"chat_template_kwargs": {"enable_thinking": false}}' (a string keeps the config hashable and CLI-friendly)
    extra_body: str = ""

    def build(self) -> LLMAgent:
        if not self.model:
            raise ConfigError("llm option model is required (the model name the endpoint serves)")
        if not self.base_url.startswith(("http://", "https://")):
            raise ConfigError(f"llm option base_url must start with http:// or https://, got {self.base_url!r}")
        if self.prompt not in PROMPT_STYLES:
            raise ConfigError(f"llm option prompt must be one of {list(PROMPT_STYLES)}, got {self.prompt!r}")
        if self.extra_body:
            try:
                extra = json.loads(self.extra_body)
            except json.JSONDecodeError as exc:
                raise ConfigError(f"llm option extra_body must be a JSON object: {exc}") from None
            if not isinstance(extra, dict):
                raise ConfigError(f"llm option extra_body must be a JSON object, got {self.extra_body!r}")
            clash = set(extra) & {"model", "messages"}
            if clash:
                raise ConfigError(f"llm option extra_body may not override {sorted(clash)}")
        if self.retries < 0 or self.timeout <= 0 or self.backoff < 0 or self.max_tokens < 1:
            raise ConfigError("llm options need retries >= 0, timeout > 0, backoff >= 0 and max_tokens >= 1")
        return LLMAgent(self)


class LLMAgent:
    name = "llm"
    privileged = False

    def __init__(self, config: LLMConfig) -> None:
        self.config = config
        self.url = config.base_url.rstrip("/") + "/chat/completions"
        self.calls = 0  # HTTP requests made (retries included)
        self.usage: dict[str, int] = {}

    def reset(self, instruction: str, graph: SceneGraph, task: Task | None = None) -> None:
        """Nothing to keep: every turn is rendered from the observation alone."""

    def messages(self, obs: Observation) -> list[Message]:
        if self.config.prompt == "robosr":
            return robosr_planning_messages(obs.graph, obs.instruction, obs.history, obs.feedback)
        answered = obs.previous_ok or obs.previous_status in ("no_effect", "timeout", "repeated")
        prev = obs.previous_action if answered else None
        msgs = reference_messages(obs.graph, obs.instruction, prev, obs.previous_status)
        if obs.feedback:
            what = f"The previous action '{obs.previous_action}'" if obs.previous_action else "The previous reply"
            msgs.append({"role": "user", "content": f"{what} was refused: {obs.feedback}"})
        return msgs

    def act(self, obs: Observation) -> str:
        reply = self.complete(self.messages(obs))
        if self.config.strip_think:
            reply = _THINK.sub("", reply)
            if "</think>" in reply:  # an opening tag swallowed by the template: keep what follows
                reply = reply.rsplit("</think>", 1)[1]
        return reply

    def complete(self, messages: list[Message]) -> str:
        cfg = self.config
        body: dict[str, Any] = {"model": cfg.model, "messages": messages, "temperature": cfg.temperature,
                                "top_p": cfg.top_p, "max_tokens": cfg.max_tokens}
        if cfg.seed is not None:
            body["seed"] = cfg.seed
        if cfg.extra_body:
            body.update(json.loads(cfg.extra_body))
        data = json.dumps(body).encode("utf-8")
        headers = {"Content-Type": "application/json"}
        key = os.environ.get(cfg.api_key_env, "") if cfg.api_key_env else ""
        if key:
            headers["Authorization"] = f"Bearer {key}"
        last = ""
        for attempt in range(cfg.retries + 1):
            if attempt:
                time.sleep(cfg.backoff * 2 ** (attempt - 1))
            self.calls += 1
            req = urllib.request.Request(self.url, data=data, headers=headers, method="POST")
            try:
                with urllib.request.urlopen(req, timeout=cfg.timeout) as resp:
                    raw = resp.read()
            except urllib.error.HTTPError as exc:
                text = exc.read().decode("utf-8", "replace")[:500]
                last = f"HTTP {exc.code} from {self.url}: {text}"
                if exc.code in _RETRY_STATUS:
                    continue
                raise BackendError(last) from None
            except (urllib.error.URLError, http.client.HTTPException, OSError) as exc:
                reason = getattr(exc, "reason", exc)
                last = f"cannot reach {self.url}: {reason}"
                continue
            return self._content(raw)
        raise BackendError(f"{last} (gave up after {cfg.retries + 1} attempts)")

    def _content(self, raw: bytes) -> str:
        try:
            doc = json.loads(raw)
            content = doc["choices"][0]["message"]["content"]
        except (json.JSONDecodeError, KeyError, IndexError, TypeError):
            raise BackendError(f"{self.url} did not answer in the chat-completions format: "
                               f"{raw[:300].decode('utf-8', 'replace')!r}") from None
        if not isinstance(content, str):
            raise BackendError(f"{self.url} returned message content {content!r}, expected a string")
        usage = doc.get("usage")
        if isinstance(usage, dict):
            for k, v in usage.items():
                if isinstance(v, int):
                    self.usage[k] = self.usage.get(k, 0) + v
        return content
