"""A reply that merely quotes the refusal text (or any quoted ``Action: END``) does not end the episode."""

from __future__ import annotations

import pytest

from robosr.bench.runner import UNREADABLE, reply_is_end


@pytest.mark.parametrize("reply", [
    UNREADABLE,
    f"The last turn failed: {UNREADABLE}",
    "I was told: expected 'Action: End'",
    'The format is "Action: END" when done; first I move the cube.',
    "Note: \u201cAction: END\u201d finishes the task.\nmove red_cube1 in blue_box",
])
def test_quoted_end_is_not_end(reply: str) -> None:
    assert not reply_is_end(reply)


@pytest.mark.parametrize("reply", ["END", "Action: END", "**Action:** END.", "Reasoning: done\nAction: END",
                                   "Final answer: Action: END", "- Action: `END`"])
def test_an_unquoted_end_still_ends(reply: str) -> None:
    assert reply_is_end(reply)
