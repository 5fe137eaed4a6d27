"""Secret redaction for everything a run writes (``run.json``, ``summary.json``, ``episodes.jsonl``).

One function, :func:`redact`, removes what commonly leaks from an LLM endpoint
into run files: the user:password (or token) part of a URL, query parameters
named like credentials (``?api_key=``, ``&token=``, ``sig=`` ...), an
``Authorization``/``Bearer`` header echoed back in an error body, JSON or
``key=value`` fields named like credentials (``"api_key": "..."``), tokens of
well-known shapes (``sk-...``, ``hf_...``, ``ghp_...``, ``AKIA...``) and any
literal value passed in ``known`` (the API key the agent read from the
environment).  Secrets are replaced by :data:`REDACTED`; redaction is
idempotent and never touches quotes or backslashes, so it is safe on JSON text
as well as on plain strings.  :func:`redact_json` applies it to every string of
a JSON-like document.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable
from typing import Any

REDACTED = "[REDACTED]"
_V = r"[^\s\"'\\,;&#<>{}\[\]]+"  # a secret value: stops at whitespace, quotes, separators and brackets

_PATTERNS: tuple[tuple[re.Pattern[str], str], ...] = (
    # scheme://user:password@host  and  scheme://token@host
    (re.compile(r"(\b[a-zA-Z][a-zA-Z0-9+.-]*://)[^\s/@\"'\\<>\[\]]+@"), rf"\1{REDACTED}@"),
    # Authorization: Bearer xyz / "authorization": "Basic xyz" (scheme kept)
    (re.compile(r"(\b(?:proxy-)?authorization[\"']?\s*[:=]\s*[\"']?(?:(?:bearer|basic|token|digest)\s+)?+)" + _V,
                re.IGNORECASE), rf"\1{REDACTED}"),
    (re.compile(r"(\bBearer\s+)(?!\[REDACTED\])[A-Za-z0-9._~+/=-]{4,}"), rf"\1{REDACTED}"),
    # ?api_key=..., &access_token=..., &sig=... (query strings and form bodies)
    (re.compile(r"([?&;](?:[\w.-]*?)(?:key|token|secret|password|passwd|pwd|sig|signature|credential|auth)"
                r"[\w.-]*=)[^&#\s\"'\\<>]+", re.IGNORECASE), rf"\1{REDACTED}"),
    # "api_key": "...", x-api-key: ..., password=...
    (re.compile(r"(\b(?:api[_-]?key|x[_-]api[_-]key|access[_-]token|refresh[_-]token|auth[_-]token|id[_-]token|"
                r"token|secret|client[_-]secret|password|passwd)[\"']?\s*[:=]\s*[\"']?)(?!\[REDACTED\])" + _V,
                re.IGNORECASE), rf"\1{REDACTED}"),
    # well-known token shapes
    (re.compile(r"\b(?:sk-(?:proj-|ant-)?[A-Za-z0-9_-]{16,}|hf_[A-Za-z0-9]{16,}|gh[pousr]_[A-Za-z0-9]{20,}|"
                r"AKIA[0-9A-Z]{16}|xox[abprs]-[A-Za-z0-9-]{10,})"), REDACTED),
)
# cheap substring checks (on the lower-cased text) decide whether any pattern can apply: most strings
# of a run, and whole episode documents, hold no secret
_HINTS = ("://", "authorization", "bearer", "key", "token", "secret", "passw", "pwd", "sig", "credential", "auth",
          "sk-", "hf_", "ghp_", "gho_", "ghu_", "ghs_", "ghr_", "akia", "xox")


def _may_hold_secret(text: str) -> bool:
    low = text.lower()
    return any(h in low for h in _HINTS)


def redact(text: str, known: Iterable[str] = ()) -> str:
    """``text`` with every secret replaced by :data:`REDACTED` (``known``: literal secret values too;
    values shorter than 4 characters are ignored, they would blank out ordinary text)."""
    for value in known:
        if len(value) >= 4 and value in text:
            text = text.replace(value, REDACTED)
    if not _may_hold_secret(text):
        return text
    for pattern, repl in _PATTERNS:
        text = pattern.sub(repl, text)
    return text


def redact_json(doc: Any, known: Iterable[str] = ()) -> Any:
    """A JSON-like document (dicts, lists, strings, scalars) with :func:`redact` applied to every
    string value (keys are names, not secrets, and are kept): a copy, or ``doc`` itself when nothing
    in it can be a secret."""
    values = tuple(v for v in known if len(v) >= 4)
    try:  # fast path: one search over the whole document's text (episodes are mostly scene strings)
        blob = json.dumps(doc, ensure_ascii=False)
    except (TypeError, ValueError):
        blob = None
    if blob is not None and not _may_hold_secret(blob) and not any(v in blob for v in values):
        return doc

    def walk(x: Any) -> Any:
        if isinstance(x, str):
            return redact(x, values)
        if isinstance(x, dict):
            return {k: walk(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [walk(v) for v in x]
        return x

    return walk(doc)


__all__ = ["REDACTED", "redact", "redact_json"]
