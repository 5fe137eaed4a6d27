"""``llm``: any OpenAI-compatible chat-completions endpoint (vLLM, llama.cpp server, Ollama, hosted APIs).

Requests go through the official ``openai`` client (the ``llm`` extra), bounded
and classified by :mod:`robosr.agents.endpoint`: transport failures, 5xx/429
after the client's retries (which honour ``Retry-After``), the per-turn
wall-clock ``deadline`` and the reply byte cap raise
:class:`~robosr.errors.InfrastructureError` (the episode is left unfinished
and resumed); 400/401/403/404 raise :class:`~robosr.errors.EndpointConfigError`
(the run stops); a completion with unusable content is returned as text and
scored as the agent's.  The API key is read from the environment variable
named by ``api_key_env`` (never stored in configs or records).

Sampling is a named preset (:data:`SAMPLING_PRESETS`): ``gsr`` is the
benchmark's own setting (FORMAT.md §4: temperature 1.0, top_p 0.9, top_k 5,
max_tokens 2048, thinking off) and the only paper-comparable one; ``local``
suits small local models (greedy, room for one command); ``api`` is ``gsr``
without the server extensions hosted APIs reject (top_k, chat_template_kwargs);
``none`` sends only what is set explicitly.  ``temperature``/``top_p``/
``top_k``/``max_tokens`` override the preset's value when set.

Prompts come from :mod:`robosr.prompts`: ``reference`` (default) is GSR-bench's
three-message protocol; ``robosr`` is the compact planning chat format.  Under a declarative
domain's profile (``domain:<name>``, ``robosr bench domain``) the prompt is the domain's
(:mod:`robosr.prompts.domain`: its action vocabulary, preconditions and flag states) whatever
``prompt`` says, and the runner reads the reply with the domain's command parser.  In
``feedback``/``perturb`` mode the model is shown its refused reply (as its own
assistant turn) and the reason.  ``few_shot`` names a JSON file of
``[{"user": ..., "assistant": ...}, ...]`` examples placed after the system
message.  Reasoning blocks (``<think>...</think>``) are removed from replies by
default so that an ``Action:`` line inside the model's deliberation is never
executed.  ``last_usage``/``usage`` expose the tokens of the last turn and of
the agent's life (:class:`~robosr.agents.endpoint.TokenUsage`).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from robosr.agents.base import AGENTS, AgentConfig, Observation
from robosr.agents.endpoint import Endpoint, TokenUsage
from robosr.errors import ConfigError
from robosr.prompts import Message, reference_messages, reference_refusal, robosr_planning_messages
from robosr.schema.graph import SceneGraph

if TYPE_CHECKING:
    from robosr.tasks.task import Task

PROMPT_STYLES = ("reference", "robosr")
_THINK = re.compile(r"<think>.*?</think>", re.DOTALL)
_FEW_SHOT_LIMIT = 64


@dataclass(frozen=True, slots=True)
class Sampling:
    """A named set of sampling parameters (``None``: not sent, the server's default)."""

    temperature: float | None = None
    top_p: float | None = None
    top_k: int | None = None  # a server extension (vLLM, llama.cpp): sent in the body, not by the SDK
    max_tokens: int | None = None
    thinking: bool | None = None  # False: chat_template_kwargs.enable_thinking = false (Qwen3-style templates)


SAMPLING_PRESETS: dict[str, Sampling] = {
    "gsr": Sampling(temperature=1.0, top_p=0.9, top_k=5, max_tokens=2048, thinking=False),
    "local": Sampling(temperature=0.0, max_tokens=64),
    "api": Sampling(temperature=1.0, top_p=0.9, max_tokens=2048),
    "none": Sampling(),
}


@AGENTS.register("llm")
@dataclass(frozen=True, slots=True)
class LLMConfig(AgentConfig):
    """Any OpenAI-compatible chat-completions endpoint (vLLM, llama.cpp, Ollama, hosted APIs)."""

    name: ClassVar[str] = "llm"
    privileged: ClassVar[bool] = False

    base_url: str = "http://127.0.0.1:8000/v1"
    model: str = ""
    api_key_env: str = "OPENAI_API_KEY"  # name of the environment variable; unset means no key
    sampling: str = "gsr"  # preset: gsr (paper-comparable), local, api, none
    temperature: float | None = None  # overrides the preset
    top_p: float | None = None
    top_k: int | None = None
    max_tokens: int | None = None
    timeout: float = 60.0  # longest silence (connect, first byte, between chunks), seconds
    deadline: float = 300.0  # wall-clock seconds for one turn, body included
    max_reply_bytes: int = 4_000_000  # a longer reply is cut off (InfrastructureError), never stored
    retries: int = 3  # the client's retries after the first attempt (Retry-After honoured)
    stream: bool = True  # ask for server-sent events (servers that ignore it are read as one JSON reply)
    prompt: str = "reference"  # reference (GSR-bench's three messages) or robosr (compact chat format)
    few_shot: str = ""  # JSON file of [{"user": ..., "assistant": ...}] examples after the system message
    seed: int | None = None  # passed to the endpoint when set (vLLM, OpenAI honour it)
    strip_think: bool = True  # drop <think>...</think> blocks (Qwen3, DeepSeek-R1) before the command is read
    # JSON object merged into every request body, for server extensions such as vLLM's
    # '{"chat_template_kwargs": {"enable_thinking": false}}' (a string keeps the config hashable and CLI-friendly)
    extra_body: str = ""  # JSON object merged into every request body (server extensions)

    def resolved_sampling(self) -> Sampling:
        try:
            p = SAMPLING_PRESETS[self.sampling]
        except KeyError:
            raise ConfigError(f"llm option sampling must be one of {list(SAMPLING_PRESETS)}, "
                              f"got {self.sampling!r}") from None
        return Sampling(p.temperature if self.temperature is None else self.temperature,
                        p.top_p if self.top_p is None else self.top_p,
                        p.top_k if self.top_k is None else self.top_k,
                        p.max_tokens if self.max_tokens is None else self.max_tokens, p.thinking)

    def overrides(self) -> list[str]:
        """Sampling options set on top of the preset (``temperature=0.7`` ...)."""
        return [f"{k}={getattr(self, k)}" for k in ("temperature", "top_p", "top_k", "max_tokens")
                if getattr(self, k) is not None] + (["extra_body"] if self.extra_body else [])

    def settings(self) -> dict[str, Any]:
        """What a summary records about this agent (issue 14: the preset, by name and value)."""
        s = self.resolved_sampling()
        few = None
        if self.few_shot:
            few = {"path": Path(self.few_shot).name, "examples": len(load_few_shot(self.few_shot)),
                   "sha256": hashlib.sha256(Path(self.few_shot).read_bytes()).hexdigest()[:16]}
        return {"prompt": self.prompt, "sampling": self.sampling, "overrides": self.overrides(),
                "sampling_values": {"temperature": s.temperature, "top_p": s.top_p, "top_k": s.top_k,
                                    "max_tokens": s.max_tokens, "thinking": s.thinking},
                "few_shot": few,
                "paper_comparable": self.sampling == "gsr" and self.prompt == "reference" and not self.overrides()
                and not self.few_shot}

    def label(self) -> str:
        """``<model> (<prompt>, <preset>[+overrides][, few-shot])`` for tables."""
        preset = self.sampling + ("+" + ",".join(self.overrides()) if self.overrides() else "")
        return f"{self.model} ({self.prompt}, {preset}{', few-shot' if self.few_shot else ''})"

    def build(self) -> LLMAgent:
        if not self.model:
            raise ConfigError("llm option model is required (the model name the endpoint serves)")
        if not self.base_url.startswith(("http://", "https://")):
            raise ConfigError(f"llm option base_url must start with http:// or https://, got {self.base_url!r}")
        if self.prompt not in PROMPT_STYLES:
            raise ConfigError(f"llm option prompt must be one of {list(PROMPT_STYLES)}, got {self.prompt!r}")
        s = self.resolved_sampling()
        self._extra()
        if self.retries < 0 or not self.timeout > 0 or not self.deadline > 0 or self.max_reply_bytes < 1024:
            raise ConfigError("llm options need retries >= 0, timeout > 0, deadline > 0 and max_reply_bytes >= 1024, "
                              f"got {self.retries}, {self.timeout}, {self.deadline}, {self.max_reply_bytes}")
        if s.max_tokens is not None and s.max_tokens < 1:
            raise ConfigError(f"llm option max_tokens must be >= 1, got {s.max_tokens}")
        if s.temperature is not None and not 0.0 <= s.temperature <= 2.0:
            raise ConfigError(f"llm option temperature must be in [0, 2], got {s.temperature}")
        if s.top_p is not None and not 0.0 < s.top_p <= 1.0:
            raise ConfigError(f"llm option top_p must be in (0, 1], got {s.top_p}")
        if s.top_k is not None and s.top_k < 1:
            raise ConfigError(f"llm option top_k must be >= 1, got {s.top_k}")
        examples = load_few_shot(self.few_shot) if self.few_shot else []
        return LLMAgent(self, examples)

    def _extra(self) -> dict[str, Any]:
        if not self.extra_body:
            return {}
        try:
            extra = json.loads(self.extra_body)
        except (json.JSONDecodeError, RecursionError) as exc:
            raise ConfigError(f"llm option extra_body must be a JSON object: {exc}") from None
        if not isinstance(extra, dict):
            raise ConfigError(f"llm option extra_body must be a JSON object, got {self.extra_body!r}")
        clash = set(extra) & {"model", "messages", "stream", "stream_options"}
        if clash:
            raise ConfigError(f"llm option extra_body may not override {sorted(clash)}")
        return extra

    def request_body(self, messages: list[Message]) -> dict[str, Any]:
        s = self.resolved_sampling()
        body: dict[str, Any] = {"model": self.model, "messages": messages}
        for key in ("temperature", "top_p", "top_k", "max_tokens"):
            value = getattr(s, key)
            if value is not None:
                body[key] = value
        if s.thinking is False:
            body["chat_template_kwargs"] = {"enable_thinking": False}
        if self.seed is not None:
            body["seed"] = self.seed
        body.update(self._extra())
        return body


def load_few_shot(path: str) -> list[tuple[str, str]]:
    """``[(user, assistant), ...]`` from a JSON file of ``[{"user": ..., "assistant": ...}]``."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"llm option few_shot: no file {p}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"llm option few_shot: cannot read {p}: {exc}") from None
    except (json.JSONDecodeError, RecursionError) as exc:
        raise ConfigError(f"llm option few_shot: {p} is not valid JSON: {exc}") from None
    if not isinstance(doc, list) or not doc or len(doc) > _FEW_SHOT_LIMIT:
        raise ConfigError(f"llm option few_shot: {p} must hold a list of 1..{_FEW_SHOT_LIMIT} examples")
    out = []
    for i, ex in enumerate(doc):
        if not isinstance(ex, dict) or set(ex) != {"user", "assistant"} or not all(
            isinstance(v, str) and v.strip() for v in ex.values()
        ):
            raise ConfigError(f"llm option few_shot: {p}[{i}] must be an object with exactly the non-empty "
                              "strings 'user' and 'assistant'")
        out.append((ex["user"], ex["assistant"]))
    return out


class LLMAgent:
    name = "llm"
    privileged = False

    def __init__(self, config: LLMConfig, examples: list[tuple[str, str]] | None = None) -> None:
        self.config = config
        self.examples = list(examples or [])
        key = os.environ.get(config.api_key_env, "") if config.api_key_env else ""
        self.endpoint = Endpoint(config.base_url, api_key=key, timeout=config.timeout, deadline=config.deadline,
                                 retries=config.retries, max_bytes=config.max_reply_bytes)
        self.calls = 0  # HTTP requests made (retries included)
        self.usage = TokenUsage()  # summed over every turn of this agent's life
        self.last_usage: TokenUsage | None = None  # the last turn's (None: the server reported none)
        self._last_reply: str | None = None

    def reset(self, instruction: str, graph: SceneGraph, task: Task | None = None) -> None:
        """Nothing carried between episodes (every turn is rendered from the observation)."""
        self._last_reply = None

    def messages(self, obs: Observation) -> list[Message]:
        shown_back = bool(obs.feedback) and self._last_reply is not None
        if obs.profile.startswith("domain:"):  # a declarative domain: its own vocabulary, one prompt form
            from robosr.domains.load import load_domain
            from robosr.prompts.domain import planning_messages

            msgs = planning_messages(load_domain(obs.profile), obs.graph, obs.instruction, obs.history,
                                     None if shown_back else obs.feedback)
        elif self.config.prompt == "robosr":
            # with the refused reply at hand, the refusal follows it as its own turn (as below);
            # without it, the compact format's own "Last command refused:" line carries the reason
            msgs = robosr_planning_messages(obs.graph, obs.instruction, obs.history,
                                            None if shown_back else obs.feedback)
        else:
            answered = obs.previous_ok or obs.previous_status in ("no_effect", "timeout", "repeated")
            prev = obs.previous_action if answered else None
            msgs = reference_messages(obs.graph, obs.instruction, prev, obs.previous_status)
        if obs.feedback and (shown_back or (self.config.prompt != "robosr" and not obs.profile.startswith("domain:"))):
            if shown_back:
                msgs.append({"role": "assistant", "content": str(self._last_reply)})
            msgs.append({"role": "user", "content": reference_refusal(obs.feedback, obs.previous_action)})
        if self.examples:
            shots: list[Message] = []
            for user, assistant in self.examples:
                shots += [{"role": "user", "content": user}, {"role": "assistant", "content": assistant}]
            msgs = msgs[:1] + shots + msgs[1:]
        return msgs

    def replay(self, obs: Observation, reply: str) -> None:
        """A resumed episode answers this turn with the recorded ``reply`` (robosr.bench.resume):
        remember it as if this agent had sent it (the next refusal shows it back)."""
        self._last_reply = reply

    def act(self, obs: Observation) -> str:
        reply = self.complete(self.messages(obs))
        if self.config.strip_think:
            reply = _THINK.sub("", reply)
            if "</think>" in reply:  # an opening tag swallowed by the template: keep what follows
                reply = reply.rsplit("</think>", 1)[1]
        self._last_reply = reply
        return reply

    def complete(self, messages: list[Message]) -> str:
        """One request; the reply text (see the module docstring for the errors it raises)."""
        self.last_usage = None
        try:
            result = self.endpoint.complete(self.config.request_body(messages), stream=self.config.stream)
        finally:
            self.calls += self.endpoint.last_attempts
        self.last_usage = result.usage
        if result.usage is not None:
            self.usage = self.usage + result.usage
        return result.text


__all__ = ["SAMPLING_PRESETS", "LLMAgent", "LLMConfig", "Sampling", "load_few_shot"]
