"""A domain's command language: each action schema's ``syntax`` lines compiled to regular expressions.

``"put|move {x} on|onto {y}"``: ``{name}`` is a parameter (an object name, optionally after
``the``, with a GSR state suffix such as ``(open)`` dropped), ``a|b`` are alternative words.
Text is normalised as robosr's GSR parser does (``Action:`` prefix, quotes, case, punctuation).
A domain's ``reader`` can instead read text as GSR-bench's validator does: only case and
surrounding space normalised, names as written (``the`` is a name), anything after the
command's last word ignored (:class:`robosr.domains.spec.Reader`).
"""

from __future__ import annotations

import re

from robosr.domains.spec import Reader
from robosr.errors import CommandParseError

_NAME = r"[a-z0-9_/\-]+(?:\((?:open|closed)\))?"
_PREFIX = re.compile(r"^\s*(?:[-*>]\s*)?(?:\*\*)?action(?:\*\*)?\s*:\s*(?:\*\*)?\s*", re.IGNORECASE)
SUFFIX = re.compile(r"\((?:open|closed)\)$")
DEFAULT_READER = Reader()


def syntax_regex(syntax: str, reader: Reader = DEFAULT_READER) -> re.Pattern[str]:
    robosr = reader.normalize == "robosr"
    name = reader.name or (_NAME if robosr else r"[a-z0-9_/\-]+")
    parts: list[str] = []
    for tok in syntax.split():
        m = re.fullmatch(r"\{([a-z][a-z0-9_]*)\}", tok)
        if m:
            parts.append((r"(?:the\s+)?" if robosr else "") + rf"(?P<{m[1]}>{name})")
        else:
            parts.append("(?:" + "|".join(re.escape(a.lower()) for a in tok.split("|")) + ")")
    end = "$" if reader.match == "full" else ""
    prefix = f"(?:{reader.prefix})?" if reader.prefix else ""
    return re.compile("^" + prefix + r"\s+".join(parts) + end, re.ASCII)


def normalize_command(text: str, reader: Reader = DEFAULT_READER) -> str:
    """The command text as parsers see it: prefix, quotes, trailing punctuation and case removed
    (with a ``lower`` reader: only case and surrounding space)."""
    if not isinstance(text, str):
        raise CommandParseError(repr(text), "a command must be a string")
    if reader.normalize == "lower":
        return text.strip().lower()
    s = _PREFIX.sub("", text.strip())
    s = s.strip().strip("`'\"").strip().rstrip(".;!").strip().strip("`'\"").strip()
    return re.sub(r"\s+", " ", s).lower()


__all__ = ["DEFAULT_READER", "SUFFIX", "normalize_command", "syntax_regex"]
