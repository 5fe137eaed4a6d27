"""Named semantics profiles: which rules a world model, parser and judge follow.

* ``gsr`` — bug-compatible with GSR-bench's own code: its validator's rule
  order and quirks, its simulator's effects (drops into open-top containers,
  silent refusals, unsupported objects that never signal completion), its
  reference reply parser and its judges (FORMAT.md §3-§5, and the cases in
  ``shared/gsr/conformance``, which outrank the prose).
* ``robosr`` — robosr's principled rules: GSR's preconditions plus three rules
  GSR leaves implicit (furniture and parts cannot move; nothing goes into or
  onto itself or its own contents; ``in`` a non-container lands on top of it).

A profile is chosen once per run (``--profile gsr|robosr``) and recorded in its
outputs; the reference protocol and official scores always use ``gsr``.
"""

from __future__ import annotations

from enum import StrEnum

from robosr.errors import ConfigError


class Profile(StrEnum):
    GSR = "gsr"
    ROBOSR = "robosr"


def profile_of(value: Profile | str | None, default: Profile = Profile.ROBOSR) -> Profile:
    """The :class:`Profile` named ``value`` (``None``: ``default``); unknown names are a ConfigError."""
    if value is None:
        return default
    if isinstance(value, Profile):
        return value
    try:
        return Profile(value)
    except ValueError:
        raise ConfigError(f"unknown semantics profile {value!r}; expected one of {[p.value for p in Profile]}") \
            from None


__all__ = ["Profile", "profile_of"]
