"""The GSR-bench command language: every synonym and tolerated decoration, and clear parse errors."""

from __future__ import annotations

import pytest

from robosr.errors import CommandParseError
from robosr.world.commands import Command, Prep, Verb, extract_command, format_command, parse_command


@pytest.mark.parametrize(
    ("text", "obj", "prep", "target", "written"),
    [
        ("move red_cube1 in blue_box", "red_cube1", Prep.IN, "blue_box", "in"),
        ("move red_cube1 into blue_box", "red_cube1", Prep.IN, "blue_box", "into"),
        ("put red_cube1 in blue_box", "red_cube1", Prep.IN, "blue_box", "in"),
        ("put red_cube1 into blue_box", "red_cube1", Prep.IN, "blue_box", "into"),
        ("move blue_box on table", "blue_box", Prep.ON, "table", "on"),
        ("move blue_box to table", "blue_box", Prep.ON, "table", "to"),
        ("move milk upon yellow_book", "milk", Prep.ON, "yellow_book", "upon"),
        ("put milk to yellow_book", "milk", Prep.ON, "yellow_book", "to"),
        ("Action: move red_cube1 into blue_box", "red_cube1", Prep.IN, "blue_box", "into"),
        ("action:move red_cube1 into blue_box", "red_cube1", Prep.IN, "blue_box", "into"),
        ("**Action:** move red_cube1 into blue_box", "red_cube1", Prep.IN, "blue_box", "into"),
        ("- Action: move red_cube1 into blue_box", "red_cube1", Prep.IN, "blue_box", "into"),
        ("MOVE Red_Cube1 INTO Blue_Box", "red_cube1", Prep.IN, "blue_box", "into"),
        ("move red_cube1 into blue_box.", "red_cube1", Prep.IN, "blue_box", "into"),
        ("`move red_cube1 into blue_box`", "red_cube1", Prep.IN, "blue_box", "into"),
        ("Action: `move red_cube1 into blue_box`.", "red_cube1", Prep.IN, "blue_box", "into"),
        ('"move red_cube1 into blue_box"', "red_cube1", Prep.IN, "blue_box", "into"),
        ("  move   red_cube1\tinto  blue_box  ", "red_cube1", Prep.IN, "blue_box", "into"),
        ("move the red_cube1 into the blue_box", "red_cube1", Prep.IN, "blue_box", "into"),
        ("move red_cube1 into blue_lid_box(open)", "red_cube1", Prep.IN, "blue_lid_box", "into"),
        ("move milk in short_cabinet/drawer_low(closed)", "milk", Prep.IN, "short_cabinet/drawer_low", "in"),
        ("move milk in drawer_low", "milk", Prep.IN, "drawer_low", "in"),
    ],
)
def test_move_synonyms(text: str, obj: str, prep: Prep, target: str, written: str) -> None:
    cmd = parse_command(text)
    assert cmd == Command(Verb.MOVE, obj, target, prep, written)


@pytest.mark.parametrize(
    ("text", "verb", "obj"),
    [
        ("open blue_lid_box", Verb.OPEN, "blue_lid_box"),
        ("close blue_lid_box(open)", Verb.CLOSE, "blue_lid_box"),
        ("Action: open short_cabinet/drawer_low(closed).", Verb.OPEN, "short_cabinet/drawer_low"),
        ("OPEN the blue_lid_box", Verb.OPEN, "blue_lid_box"),
    ],
)
def test_toggles(text: str, verb: Verb, obj: str) -> None:
    assert parse_command(text) == Command(verb, obj)


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("", "empty command"),
        ("Action: ", "empty command"),
        ("move red_cube1 blue_box", "expected 'move X in|into|on|to|upon Y'"),
        ("move red_cube1 under blue_box", "expected 'move X in|into|on|to|upon Y'"),
        ("put red_cube1", "expected 'move X in|into|on|to|upon Y'"),
        ("open", "expected 'open Z' with one object name"),
        ("close a b", "expected 'close Z' with one object name"),
        ("jump red_cube1", "unknown verb 'jump'"),
        ("END", "unknown verb 'end'"),
        ("move red cube1 into blue_box", "expected 'move X in|into|on|to|upon Y'"),
    ],
)
def test_parse_errors(text: str, reason: str) -> None:
    with pytest.raises(CommandParseError) as info:
        parse_command(text)
    assert info.value.reason.startswith(reason)
    assert repr(text) in str(info.value)


def test_non_string_command() -> None:
    with pytest.raises(CommandParseError, match="must be a string"):
        parse_command(None)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("cmd", "text"),
    [
        (Command.move("red_cube1", "blue_box"), "move red_cube1 in blue_box"),
        (Command.move("red_cube1", "milk", "upon"), "move red_cube1 on milk"),
        (Command.move("blue_box", "table", Prep.IN), "move blue_box to table"),
        (Command.open("blue_lid_box"), "open blue_lid_box"),
        (Command.close("short_cabinet/drawer_low"), "close short_cabinet/drawer_low"),
    ],
)
def test_canonical_text_round_trips(cmd: Command, text: str) -> None:
    assert format_command(cmd) == str(cmd) == text
    again = parse_command(text)
    assert (again.verb, again.obj, again.target) == (cmd.verb, cmd.obj, cmd.target)


@pytest.mark.parametrize(
    ("reply", "expected"),
    [
        ("I should clear the box first.\nAction: move blue_box to table\nAction: open x", "move blue_box to table"),
        ("Reasoning: the box is closed\naction: open blue_lid_box.", "open blue_lid_box."),
        ("Action: fly away\nAction: move a to table", "move a to table"),
        ("plan:\nmove red_cube1 in blue_box", "move red_cube1 in blue_box"),
        ("Action: END", None),
        ("I am done.", None),
        ("", None),
    ],
)
def test_extract_command(reply: str, expected: str | None) -> None:
    assert extract_command(reply) == expected
