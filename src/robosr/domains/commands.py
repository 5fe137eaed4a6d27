"""A domain's command language: each action schema's ``syntax`` lines compiled to regular expressions.

``"put|move {x} on|onto {y}"``: ``{name}`` is a parameter (an object name, optionally after
``the``, with a GSR state suffix such as ``(open)`` dropped), ``a|b`` are alternative words.
Text is normalised as robosr's GSR parser does (``Action:`` prefix, quotes, case, punctuation).
"""

from __future__ import annotations

import re

from robosr.errors import CommandParseError

_NAME = r"[a-z0-9_/\-]+(?:\((?:open|closed)\))?"
_PREFIX = re.compile(r"^\s*(?:[-*>]\s*)?(?:\*\*)?action(?:\*\*)?\s*:\s*(?:\*\*)?\s*", re.IGNORECASE)
SUFFIX = re.compile(r"\((?:open|closed)\)$")


def syntax_regex(syntax: str) -> re.Pattern[str]:
    parts: list[str] = []
    for tok in syntax.split():
        m = re.fullmatch(r"\{([a-z][a-z0-9_]*)\}", tok)
        if m:
            parts.append(rf"(?:the\s+)?(?P<{m[1]}>{_NAME})")
        else:
            parts.append("(?:" + "|".join(re.escape(a.lower()) for a in tok.split("|")) + ")")
    return re.compile("^" + r"\s+".join(parts) + "$")


def normalize_command(text: str) -> str:
    """The command text as parsers see it: prefix, quotes, trailing punctuation and case removed."""
    if not isinstance(text, str):
        raise CommandParseError(repr(text), "a command must be a string")
    s = _PREFIX.sub("", text.strip())
    s = s.strip().strip("`'\"").strip().rstrip(".;!").strip().strip("`'\"").strip()
    return re.sub(r"\s+", " ", s).lower()


__all__ = ["SUFFIX", "normalize_command", "syntax_regex"]
