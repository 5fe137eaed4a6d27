"""One chat-completions call through the official ``openai`` client, bounded and classified.

The client's own retries are used (connection errors, timeouts, 408/409/429
and 5xx, honouring ``Retry-After``); its ``timeout`` bounds each silence
(connect, first byte, the gap between two chunks) but restarts on every chunk,
so a trickling server could hold a turn indefinitely.  The body is therefore
read here, chunk by chunk, under a wall-clock ``deadline`` for the whole call
and a byte cap (a 30 MB reply is cut off, never stored); a retry whose wait
would end past the deadline is cancelled.  A turn thus lasts at most about
``deadline + timeout`` (an attempt started before the deadline may stay silent
for up to ``timeout``).  Replies may be
server-sent events (``stream=True``, what vLLM, llama.cpp and Ollama send) or
one JSON document (servers that ignore ``stream``); both are parsed.

Every failure is classified (issue 10):

* :class:`~robosr.errors.InfrastructureError` — transport errors, 5xx and 429
  after the retries, the deadline or byte cap, a body that is not UTF-8 text
  or not a chat completion: the machinery failed, the turn is not the agent's;
* :class:`~robosr.errors.EndpointConfigError` — any other 4xx (400, 401, 403,
  404 ...): the request itself is wrong, the run must stop;
* a chat completion whose content is empty or unusable is returned as text
  (``""`` for a missing content): the agent's failure, scored by the runner.

Error messages carry the start of the endpoint's body, redacted
(:func:`robosr.redact.redact`) so an echoed ``Authorization`` header never
reaches a record.
"""

from __future__ import annotations

import json
import re
import time
from dataclasses import dataclass
from typing import Any

from robosr.errors import ConfigError, EndpointConfigError, InfrastructureError
from robosr.redact import redact

_RETRIED_STATUS = frozenset({408, 409, 429})
_SNIPPET = 300  # characters of an endpoint's body quoted in an error
_LINES = re.compile(r"\r\n|\r|\n")


@dataclass(frozen=True, slots=True)
class TokenUsage:
    """Tokens the endpoint reported for one turn (or summed over a run)."""

    prompt_tokens: int = 0
    completion_tokens: int = 0

    def __add__(self, other: TokenUsage) -> TokenUsage:
        return TokenUsage(self.prompt_tokens + other.prompt_tokens, self.completion_tokens + other.completion_tokens)

    def to_json(self) -> dict[str, int]:
        return {"prompt_tokens": self.prompt_tokens, "completion_tokens": self.completion_tokens}


@dataclass(frozen=True, slots=True)
class Completion:
    text: str
    usage: TokenUsage | None  # None when the server reported no usage
    attempts: int  # HTTP requests the client sent for this call (retries included)
    seconds: float


def import_openai() -> Any:
    """The ``openai`` module, or a clear error naming the extra to install."""
    try:
        import openai
    except ModuleNotFoundError as exc:
        if exc.name not in ("openai", "httpx2", "httpx"):
            raise
        raise ConfigError("the llm agent needs the 'openai' package: pip install 'robosr[llm]' "
                          f"(missing module {exc.name!r})") from None
    return openai


class Endpoint:
    """An OpenAI-compatible chat-completions endpoint (``base_url`` ends in ``/v1``)."""

    def __init__(self, base_url: str, *, api_key: str, timeout: float, deadline: float, retries: int,
                 max_bytes: int) -> None:
        from urllib.parse import parse_qsl, urlsplit, urlunsplit

        openai = import_openai()
        self._openai = openai
        parts = urlsplit(base_url)
        # a query in the base URL (?api-version=..., ?token=...) is sent as a query, not glued to the path
        query = dict(parse_qsl(parts.query, keep_blank_values=True))
        self.base_url = urlunsplit((parts.scheme, parts.netloc, parts.path.rstrip("/"), "", ""))
        self.shown_url = redact(base_url)  # what error messages name
        self.api_key = api_key
        self.deadline = deadline
        self.max_bytes = max_bytes
        self._attempts = 0
        self._known = (api_key,) if api_key else ()
        self._t0 = 0.0
        self._cut: Any = None  # the retry that the deadline cancelled
        self.client = openai.OpenAI(
            api_key=api_key or "unused", base_url=self.base_url, timeout=timeout, max_retries=retries,
            default_query=query or None, on_call_finished=self._finished, on_retry=self._retrying,
        )
        self.retries = retries
        self.timeout = timeout

    def _retrying(self, event: Any) -> None:
        """Cancel a retry whose wait (``Retry-After`` or backoff) would end past the deadline."""
        import concurrent.futures

        if time.monotonic() - self._t0 + float(event.planned_delay) > self.deadline:
            self._cut = event
            raise concurrent.futures.CancelledError  # the one exception the client lets an observer raise

    def _finished(self, event: Any) -> None:
        self._attempts = int(getattr(event, "attempts_sent", 1))

    @property
    def last_attempts(self) -> int:
        """HTTP requests the client sent for the last call (retries included)."""
        return self._attempts

    def _redact(self, text: str) -> str:
        return redact(text, self._known)

    def complete(self, body: dict[str, Any], *, stream: bool) -> Completion:
        """Send one request (``body``: model, messages and sampling fields) and read the reply."""
        openai = self._openai
        known = {"model", "messages", "temperature", "top_p", "max_tokens", "seed"}
        kwargs = {k: v for k, v in body.items() if k in known}
        extra = {k: v for k, v in body.items() if k not in known}
        if stream:
            kwargs["stream"] = True
            kwargs["stream_options"] = {"include_usage": True}
        headers = None if self.api_key else {"Authorization": openai.omit}
        import concurrent.futures

        t0 = self._t0 = time.monotonic()
        self._attempts = 0
        self._cut = None
        try:
            with self.client.chat.completions.with_streaming_response.create(
                **kwargs, extra_body=extra or None, extra_headers=headers, timeout=min(self.timeout, self.deadline),
            ) as resp:
                raw = self._read(resp, t0)
                ctype = str(resp.headers.get("content-type", ""))
        except concurrent.futures.CancelledError:
            cut = self._cut
            if cut is None:
                raise
            what = f"HTTP {cut.status_code}" if cut.status_code else str(cut.reason)
            raise InfrastructureError(
                f"{self.shown_url} failed ({what}) and the next retry, in {float(cut.planned_delay):.3g} s "
                f"({cut.delay_source}), would pass the {self.deadline:g} s deadline; "
                f"gave up after {cut.attempt} attempt{'s' if cut.attempt != 1 else ''}") from None
        except openai.APIStatusError as exc:
            raise self._status_error(exc) from None
        except openai.APITimeoutError:
            raise InfrastructureError(
                f"{self.shown_url} sent nothing for {self.timeout:g} s (timeout), "
                f"{self._tries()}") from None
        except openai.APIConnectionError as exc:
            cause = exc.__cause__ or exc.__context__ or exc
            raise InfrastructureError(f"cannot reach {self.shown_url}: {self._redact(str(cause))[:_SNIPPET]} "
                                      f"({type(cause).__name__}), {self._tries()}") from None
        text, usage = self._parse(raw, ctype)
        return Completion(text, usage, max(1, self._attempts), time.monotonic() - t0)

    def _tries(self) -> str:
        n = self._attempts or self.retries + 1
        return f"gave up after {n} attempt{'s' if n != 1 else ''}"

    def _read(self, resp: Any, t0: float) -> bytes:
        import httpx2

        chunks: list[bytes] = []
        size = 0
        try:
            for chunk in resp.iter_bytes():
                size += len(chunk)
                if size > self.max_bytes:
                    raise InfrastructureError(f"{self.shown_url} sent more than {self.max_bytes} bytes "
                                              "(max_reply_bytes); the reply was cut off and discarded")
                chunks.append(chunk)
                if time.monotonic() - t0 > self.deadline:
                    raise InfrastructureError(f"{self.shown_url} did not finish its reply within the "
                                              f"{self.deadline:g} s deadline ({size} bytes received)")
        except (httpx2.HTTPError, OSError) as exc:
            raise InfrastructureError(f"the connection to {self.shown_url} failed mid-reply after {size} bytes: "
                                      f"{self._redact(str(exc))[:_SNIPPET]} ({type(exc).__name__})") from None
        return b"".join(chunks)

    def _status_error(self, exc: Any) -> Exception:
        status = int(exc.status_code)
        try:
            body = exc.response.text
        except Exception:  # a body that cannot be decoded is no reason to lose the status
            body = ""
        snippet = self._redact(" ".join(body.split()))[:_SNIPPET]
        where = f"HTTP {status} from {self.shown_url}: {snippet or '(empty body)'}"
        if status in _RETRIED_STATUS or status >= 500:
            return InfrastructureError(f"{where} ({self._tries()})")
        hint = {401: "check the API key (api_key_env)", 403: "the key may not use this model",
                404: "check base_url (it usually ends in /v1) and the model name",
                400: "the server rejected the request; if it does not accept top_k or chat_template_kwargs, "
                     "use -O sampling=api; if it does not stream, -O stream=false"}.get(status, "the server rejected the request")
        return EndpointConfigError(f"{where} ({hint})")

    def _parse(self, raw: bytes, ctype: str) -> tuple[str, TokenUsage | None]:
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            raise InfrastructureError(f"{self.shown_url} sent {len(raw)} bytes that are not UTF-8 text "
                                      f"(binary reply starting {raw[:16]!r})") from None
        if "\x00" in text:
            raise InfrastructureError(f"{self.shown_url} sent a binary reply ({len(raw)} bytes with NUL "
                                      f"characters, starting {raw[:16]!r})")
        stripped = text.lstrip()
        if "text/event-stream" in ctype or stripped.startswith("data:"):
            return self._parse_events(text)
        try:
            doc = json.loads(text)
        except (json.JSONDecodeError, RecursionError):
            raise self._format_error(text) from None
        return self._message(doc, text)

    def _format_error(self, text: str) -> InfrastructureError:
        snippet = self._redact(" ".join(text.split()))[:_SNIPPET]
        return InfrastructureError(f"{self.shown_url} did not answer in the chat-completions format: {snippet!r}")

    def _message(self, doc: Any, text: str) -> tuple[str, TokenUsage | None]:
        if not isinstance(doc, dict) or not isinstance(doc.get("choices"), list) or not doc["choices"]:
            raise self._format_error(text)
        choice = doc["choices"][0]
        msg = choice.get("message") if isinstance(choice, dict) else None
        if not isinstance(msg, dict):
            raise self._format_error(text)
        content = msg.get("content")
        return (content if isinstance(content, str) else ""), _usage(doc.get("usage"))

    def _parse_events(self, text: str) -> tuple[str, TokenUsage | None]:
        parts: list[str] = []
        usage: TokenUsage | None = None
        seen = False
        for line in _LINES.split(text):  # SSE lines end in CR, LF or CRLF only (str.splitlines also splits
            if not line.startswith("data:"):  # on U+2028, U+0085 ... which a model may emit raw in JSON)
                continue  # comments (': keep-alive'), event names, ids, blank separators
            payload = line[5:].strip()
            if payload == "[DONE]":
                break
            try:
                event = json.loads(payload)
            except (json.JSONDecodeError, RecursionError):
                raise self._format_error(payload) from None
            if not isinstance(event, dict):
                raise self._format_error(payload)
            if "error" in event:
                raise InfrastructureError(f"{self.shown_url} reported an error mid-stream: "
                                          f"{self._redact(json.dumps(event['error']))[:_SNIPPET]}")
            usage = _usage(event.get("usage")) or usage
            choices = event.get("choices")
            if not isinstance(choices, list):
                raise self._format_error(payload)
            seen = True
            for ch in choices:
                delta = ch.get("delta") if isinstance(ch, dict) else None
                if isinstance(delta, dict) and isinstance(delta.get("content"), str):
                    parts.append(delta["content"])
        if not seen:
            raise self._format_error(text)
        return "".join(parts), usage


def _usage(doc: Any) -> TokenUsage | None:
    if not isinstance(doc, dict):
        return None
    p, c = doc.get("prompt_tokens"), doc.get("completion_tokens")
    if not isinstance(p, int) or not isinstance(c, int) or isinstance(p, bool) or isinstance(c, bool):
        return None
    return TokenUsage(p, c)


__all__ = ["Completion", "Endpoint", "TokenUsage", "import_openai"]
