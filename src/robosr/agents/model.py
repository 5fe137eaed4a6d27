"""``model``: a trained RoBoSR policy (base + LoRA adapter, or merged weights) as a benchmark agent.

It renders exactly the SFT prompt (:func:`robosr.prompts.robosr_planning_messages`),
generates greedily by default, and normalises the reply to at most one
``Reasoning:`` line plus one ``Action:`` line (the command found by
:func:`robosr.world.extract_command`, or ``END``); a reply with no command is
passed through unchanged so the runner records it as unparseable.

In GSR's reference protocol the observation carries no history, but the SFT
prompt lists the commands done so far: the agent remembers its own executed
commands (``previous_action`` with ``previous_ok``), which is its own memory,
not privileged information.

Constrained decoding (``constrained=true``, the default): every reply is generated under the
command grammar of :mod:`robosr.lm.commands` -- an optional ``Reasoning:`` line, then ``Action:``
and one command whose names are node ids of the observed graph in their role (something movable,
into/onto something that receives it; ``open``/``close`` something that opens), or ``END`` -- with
llguidance token masks (:class:`robosr.lm.constrained.GrammarLogitsProcessor`), batched, greedy or
sampled.  So a reply always parses and names only what the agent sees; whether the command is
*possible* or *useful* is still the model's business.  ``constrained=false`` decodes freely.

Backends: ``transformers`` (local weights, batched with :meth:`ModelAgent.act_batch`)
and ``openai`` (the same prompts to an OpenAI-compatible server such as vLLM
serving the merged model, through the ``llm`` agent's HTTP client).  The openai backend constrains
only where the server takes a grammar: ``server_grammar=structured_outputs`` (vLLM >= 0.10:
``{"structured_outputs": {"grammar": ...}}``) or ``guided_grammar`` (older vLLM: ``{"guided_grammar":
..., "guided_decoding_backend": "guidance"}``); the grammar is Lark in llguidance's dialect, so the
server must use its ``guidance`` backend.  With the default ``server_grammar=off`` its replies are
unconstrained, and the run's ``agent_settings`` say ``decoding: free``.
Importing this module does not import torch.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from robosr.agents.base import AGENTS, AgentConfig, Observation
from robosr.errors import ConfigError
from robosr.prompts import END, Message, robosr_action_answer, robosr_planning_messages
from robosr.schema.graph import SceneGraph
from robosr.textio import load_json
from robosr.world.commands import extract_command

if TYPE_CHECKING:
    from robosr.tasks.task import Task


class Backend(StrEnum):
    TRANSFORMERS = "transformers"
    OPENAI = "openai"


class ServerGrammar(StrEnum):
    """How the openai backend hands the grammar to the server (vLLM's request extensions)."""

    OFF = "off"
    STRUCTURED_OUTPUTS = "structured_outputs"  # vLLM >= 0.10
    GUIDED_GRAMMAR = "guided_grammar"  # vLLM < 0.10


COMMAND_TOKENS = 24  # room kept for 'Action: move <subject> in <target>' after a reasoning line


@AGENTS.register("model")
@dataclass(frozen=True, slots=True)
class ModelAgentConfig(AgentConfig):
    name: ClassVar[str] = "model"
    privileged: ClassVar[bool] = False

    model_path: str = ""  # base or merged weights dir, or an adapter dir (its adapter_config names the base)
    adapter_path: str | None = None  # a peft adapter on top of model_path
    gguf_file: str | None = None  # base given as GGUF inside model_path
    backend: str = Backend.TRANSFORMERS.value
    device: str = "cpu"  # cpu | cuda | auto
    dtype: str = "float32"
    max_new_tokens: int = 96
    temperature: float = 0.0  # 0: greedy
    batch_size: int = 8
    chat_template_kwargs: dict[str, Any] = field(default_factory=lambda: {"enable_thinking": False})
    base_url: str = "http://127.0.0.1:8000/v1"  # openai backend
    served_model: str = ""  # openai backend: the served model name
    api_key_env: str = "OPENAI_API_KEY"
    timeout_s: float = 120.0
    retries: int = 2  # openai backend: extra attempts on connection errors, 429 and 5xx
    constrained: bool = True  # decode under the command grammar over the observed names
    reasoning_tokens: int = 48  # constrained: the reasoning line's cap (0: no reasoning line)
    server_grammar: str = ServerGrammar.OFF.value  # openai backend: off | structured_outputs | guided_grammar

    def build(self) -> ModelAgent:
        try:
            backend = Backend(self.backend)
        except ValueError:
            raise ConfigError(f"model agent option backend: expected one of {[b.value for b in Backend]}, "
                              f"got {self.backend!r}") from None
        if backend is Backend.TRANSFORMERS and not self.model_path:
            raise ConfigError("model agent option model_path is required with the transformers backend")
        if backend is Backend.OPENAI and not self.served_model:
            raise ConfigError("model agent option served_model is required with the openai backend")
        if self.max_new_tokens < 1 or self.batch_size < 1 or self.retries < 0:
            raise ConfigError("model agent options need max_new_tokens >= 1, batch_size >= 1 and retries >= 0")
        if self.dtype not in ("float32", "bfloat16", "float16"):
            raise ConfigError(f"model agent option dtype: expected float32, bfloat16 or float16, got {self.dtype!r}")
        if self.reasoning_tokens < 0:
            raise ConfigError(f"model agent option reasoning_tokens must be >= 0, got {self.reasoning_tokens}")
        try:
            ServerGrammar(self.server_grammar)
        except ValueError:
            raise ConfigError(f"model agent option server_grammar: expected one of "
                              f"{[g.value for g in ServerGrammar]}, got {self.server_grammar!r}") from None
        return ModelAgent(self, backend)

    def decoding(self) -> str:
        """``constrained`` when the replies are generated under the command grammar, else ``free``."""
        if not self.constrained:
            return "free"
        if self.backend == Backend.OPENAI.value and self.server_grammar == ServerGrammar.OFF.value:
            return "free"
        return "constrained"

    def label(self) -> str:
        return self.decoding()

    def settings(self) -> dict[str, Any]:
        out: dict[str, Any] = {"decoding": self.decoding(), "backend": self.backend}
        if self.decoding() == "constrained":
            out.update(grammar="robosr.lm.commands (observed node ids by role)", reasoning_tokens=self.grammar_reasoning())
            if self.backend == Backend.OPENAI.value:
                out["server_grammar"] = self.server_grammar
        elif self.constrained:
            out["note"] = "openai backend with server_grammar=off: the server decodes freely"
        return out

    def grammar_reasoning(self) -> int:
        """The reasoning cap actually used: what ``max_new_tokens`` leaves after room for the command."""
        return max(0, min(self.reasoning_tokens, self.max_new_tokens - COMMAND_TOKENS))


_THINK = re.compile(r"<think>.*?</think>", re.DOTALL)
_REASONING = re.compile(r"^\s*reasoning\s*:\s*(.+)$", re.IGNORECASE)
_END_LINE = re.compile(r"^\s*(?:action\s*:\s*)?[`'\"*]*end[`'\".!*]*\s*$", re.IGNORECASE)


def normalise_reply(text: str) -> str:
    """One optional reasoning line + the first command (or END); unreadable text is returned as is."""
    lines = [ln for ln in text.splitlines() if ln.strip()]
    reasoning = next((m.group(1).strip() for ln in lines if (m := _REASONING.match(ln))), None)
    for ln in lines:
        if _REASONING.match(ln):
            continue
        if _END_LINE.match(ln):
            return robosr_action_answer(END, reasoning)
        cmd = extract_command(ln)
        if cmd is not None:
            return robosr_action_answer(cmd, reasoning)
    return text


def _is_domain(obs: Observation) -> bool:
    return obs.profile.startswith("domain:")


class _Generator:
    """Local weights, loaded once per (paths, device, dtype) and shared by agents of one process."""

    _cache: ClassVar[dict[tuple[Any, ...], _Generator]] = {}

    def __init__(self, cfg: ModelAgentConfig) -> None:
        import torch
        from transformers import AutoModelForCausalLM, AutoTokenizer

        from robosr.lm.models import ensure_pad, resolve_local

        base = resolve_local(cfg.model_path)
        adapter = cfg.adapter_path
        if adapter is None and (Path(base) / "adapter_config.json").is_file():
            adapter = base
            doc = load_json(Path(base) / "adapter_config.json", ConfigError)
            if not isinstance(doc, dict) or not isinstance(doc.get("base_model_name_or_path"), str):
                raise ConfigError(f"model agent: {base}/adapter_config.json names no base_model_name_or_path")
            base = doc["base_model_name_or_path"]
        if not Path(base).exists():
            raise ConfigError(f"model agent: base weights {base!r} do not exist (local paths only)")
        if not cfg.gguf_file and not (Path(base) / "config.json").is_file():
            raise ConfigError(f"model agent: {base!r} holds no config.json; model_path must be a transformers "
                              "weights folder (or an adapter folder, or gguf_file inside it)")
        kwargs: dict[str, Any] = {"dtype": getattr(torch, cfg.dtype)}
        if cfg.gguf_file:
            kwargs["gguf_file"] = cfg.gguf_file
        tok_src = adapter if adapter and (Path(adapter) / "tokenizer_config.json").is_file() else base
        tok_kwargs = {"gguf_file": cfg.gguf_file} if cfg.gguf_file and tok_src == base else {}
        try:
            self.tokenizer = AutoTokenizer.from_pretrained(tok_src, **tok_kwargs)
            model = AutoModelForCausalLM.from_pretrained(base, **kwargs)
            if adapter:
                from peft import PeftModel

                model = PeftModel.from_pretrained(model, adapter).merge_and_unload()
        except (OSError, ValueError, KeyError) as exc:  # transformers' ways of saying "not loadable weights"
            first = (str(exc).strip().splitlines() or [type(exc).__name__])[0][:300]
            raise ConfigError(f"model agent: cannot load {base!r}" + (f" + adapter {adapter!r}" if adapter else "")
                              + f": {first}") from None
        ensure_pad(self.tokenizer)
        self.tokenizer.padding_side = "left"
        device = cfg.device
        if device == "auto":
            device = "cuda" if torch.cuda.is_available() else "cpu"
        self.device = device
        self.model = model.to(device).eval()  # type: ignore[arg-type,unused-ignore]
        self.torch = torch
        self._decoder: Any = None

    @classmethod
    def get(cls, cfg: ModelAgentConfig) -> _Generator:
        key = (cfg.model_path, cfg.adapter_path, cfg.gguf_file, cfg.device, cfg.dtype)
        if key not in cls._cache:
            cls._cache.clear()  # one model resident at a time
            cls._cache[key] = cls(cfg)
        return cls._cache[key]

    def decoder(self) -> Any:
        if self._decoder is None:
            from robosr.lm.constrained import GrammarDecoder

            self._decoder = GrammarDecoder(self.tokenizer)
        return self._decoder

    def generate(self, chats: Sequence[list[Message]], cfg: ModelAgentConfig,
                 grammars: Sequence[str | None] | None = None) -> list[str]:
        tok = self.tokenizer
        texts = [tok.apply_chat_template(c, tokenize=False, add_generation_prompt=True, **cfg.chat_template_kwargs)
                 for c in chats]
        enc = tok(texts, return_tensors="pt", padding=True, add_special_tokens=False).to(self.device)
        gen: dict[str, Any] = {"max_new_tokens": cfg.max_new_tokens, "pad_token_id": tok.pad_token_id,
                               "eos_token_id": tok.eos_token_id}
        if cfg.temperature > 0:  # temperature only: a top-k/top-p cut could keep only forbidden tokens
            gen.update(do_sample=True, temperature=cfg.temperature, top_p=None, top_k=None)
        else:
            gen.update(do_sample=False, temperature=None, top_p=None, top_k=None)
        if grammars is not None and any(g is not None for g in grammars):
            from transformers import LogitsProcessorList

            gen["logits_processor"] = LogitsProcessorList([self.decoder().logits_processor(grammars, tok.eos_token_id)])
        with self.torch.inference_mode():
            out = self.model.generate(**enc, **gen)
        new = out[:, enc["input_ids"].shape[1]:]
        return [t.strip() for t in tok.batch_decode(new, skip_special_tokens=True)]


def openai_client(cfg: ModelAgentConfig) -> Any:
    """The ``llm`` agent's HTTP client (retries, backoff, typed errors) pointed at the served model.

    ``chat_template_kwargs`` (vLLM's extension, e.g. ``enable_thinking: false``) go in the request
    body (``extra_body``); a thinking model's ``<think>`` block is stripped from the reply as well."""

    from robosr.agents.llm import LLMConfig

    options: dict[str, Any] = {"base_url": cfg.base_url, "model": cfg.served_model, "api_key_env": cfg.api_key_env,
                               "temperature": cfg.temperature, "top_p": 1.0, "max_tokens": cfg.max_new_tokens,
                               "timeout": cfg.timeout_s, "retries": cfg.retries, "prompt": "robosr",
                               "sampling": "none"}
    if cfg.chat_template_kwargs:
        options["extra_body"] = json.dumps({"chat_template_kwargs": dict(cfg.chat_template_kwargs)})
    return LLMConfig(**options).build()


class ModelAgent:
    name = "model"
    privileged = False

    def __init__(self, config: ModelAgentConfig, backend: Backend) -> None:
        self.config = config
        self.backend = backend
        self._gen = _Generator.get(config) if backend is Backend.TRANSFORMERS else None
        self._client = openai_client(config) if backend is Backend.OPENAI else None
        self._history: list[str] = []
        self.last_raw = ""  # the untouched generation of the last act(), for diagnostics

    def reset(self, instruction: str, graph: SceneGraph, task: Task | None = None) -> None:
        self._history = []

    def messages(self, obs: Observation, history: Sequence[str] | None = None) -> list[Message]:
        hist = obs.history if obs.history else (self._history if history is None else history)
        if obs.profile.startswith("domain:"):  # a declarative domain: the prompt its data was built with
            from robosr.domains.load import load_domain
            from robosr.prompts.domain import planning_messages

            return planning_messages(load_domain(obs.profile), obs.graph, obs.instruction, hist, obs.feedback)
        return robosr_planning_messages(obs.graph, obs.instruction, hist, obs.feedback)

    def _remember(self, obs: Observation) -> None:
        if obs.step == 0:
            self._history = []
        elif obs.previous_action and obs.previous_ok and len(self._history) < obs.step:
            self._history.append(obs.previous_action)

    def grammar(self, graph: SceneGraph) -> str | None:
        """The reply grammar for ``graph`` (``None``: free decoding)."""
        if self.config.decoding() != "constrained":
            return None
        from robosr.lm.commands import graph_command_grammar

        return graph_command_grammar(graph, reasoning_tokens=self.config.grammar_reasoning())

    def act(self, obs: Observation) -> str:
        self._remember(obs)
        if _is_domain(obs):  # a domain's own command language: no GSR grammar, its parser reads the reply
            return self.generate([self.messages(obs)], None, tidy=False)[0]
        return self.generate([self.messages(obs)], [obs.graph])[0]

    def act_batch(self, observations: Sequence[Observation], histories: Sequence[Sequence[str]]) -> list[str]:
        """Replies for many episodes at once (one padded ``generate`` per ``batch_size`` prompts).

        ``histories`` are the executed commands of each episode (a stateless call: the
        caller runs the episodes)."""
        if len(histories) != len(observations):
            raise ConfigError(f"act_batch: {len(observations)} observations but {len(histories)} histories")
        chats = [self.messages(o, h) for o, h in zip(observations, histories)]
        if any(_is_domain(o) for o in observations):
            return self.generate(chats, None, tidy=False)
        return self.generate(chats, [o.graph for o in observations])

    def generate(self, chats: Sequence[list[Message]], graphs: Sequence[SceneGraph] | None = None, *,
                 tidy: bool = True) -> list[str]:
        """Replies to ``chats``; with ``graphs`` (one per chat) and constrained decoding, each under its
        graph's command grammar; ``tidy``: cut each reply to a reasoning line + the first GSR command."""
        cfg = self.config
        if graphs is not None and len(graphs) != len(chats):
            raise ConfigError(f"generate: {len(chats)} chats but {len(graphs)} graphs")
        grammars = [self.grammar(g) for g in graphs] if graphs is not None else [None] * len(chats)
        if self._client is not None:
            raw = [self._strip(self._complete(c, g)) for c, g in zip(chats, grammars)]
        else:
            assert self._gen is not None
            raw = []
            for i in range(0, len(chats), cfg.batch_size):
                raw.extend(self._gen.generate(chats[i:i + cfg.batch_size], cfg, grammars[i:i + cfg.batch_size]))
        self.last_raw = raw[-1] if raw else ""
        return [normalise_reply(r) for r in raw] if tidy else [r.strip() for r in raw]

    def _complete(self, chat: list[Message], grammar: str | None) -> str:
        """One request; the grammar rides in the body as the server's extension names it."""
        assert self._client is not None
        if grammar is None:
            return str(self._client.complete(chat))
        client = self._client
        body = client.config.request_body(chat)
        body.update(server_grammar_body(ServerGrammar(self.config.server_grammar), grammar))
        try:
            result = client.endpoint.complete(body, stream=False)
        finally:
            client.calls += client.endpoint.last_attempts
        return str(result.text)

    @staticmethod
    def _strip(reply: str) -> str:
        reply = _THINK.sub("", reply)
        return reply.rsplit("</think>", 1)[1] if "</think>" in reply else reply


def server_grammar_body(style: ServerGrammar, grammar: str) -> dict[str, Any]:
    """The request-body extension that hands ``grammar`` (llguidance Lark) to a vLLM server."""
    if style is ServerGrammar.STRUCTURED_OUTPUTS:
        return {"structured_outputs": {"grammar": grammar}}
    if style is ServerGrammar.GUIDED_GRAMMAR:
        return {"guided_grammar": grammar, "guided_decoding_backend": "guidance"}
    return {}
