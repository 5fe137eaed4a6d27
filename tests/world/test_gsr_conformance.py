"""The ``gsr`` profile against ground truth from GSR-bench's own code (``tests/fixtures/gsr_conformance``,
a copy of ``shared/gsr/conformance``): every line must be reproduced.  Plus a regression table per
divergence class found by the state-by-state comparison, and a property test that ``gsr`` and
``robosr`` agree everywhere outside the documented classes."""

from __future__ import annotations

import gzip
import json
import random
import re
from functools import cache
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosr.errors import CommandParseError
from robosr.schema.wire import from_wire, to_wire
from robosr.tasks.gsr.judge import official_score, read_instruction
from robosr.world import gsr
from robosr.world.model import MOVE, Note, Outcome, Reason, World, apply_command
from tests.scenes import all_actions, random_scene

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "gsr_conformance"


@cache
def rows(name: str) -> tuple[dict[str, Any], ...]:
    with gzip.open(FIXTURES / f"{name}.jsonl.gz", "rt", encoding="utf-8") as f:
        return tuple(json.loads(line) for line in f)


# the validator's messages, by the reason robosr gives them
_MESSAGE_REASON = [
    (r"^Cannot parse action", None),
    (r"^Cannot place objects on (cube|mug)", Reason.TARGET_IS_CUBE_OR_MUG),
    (r"does not have open/close state", Reason.NOT_OPENABLE),
    (r"^Source object .* not found", Reason.UNKNOWN_OBJECT),
    (r"^Object .* not found in scene graph", Reason.UNKNOWN_OBJECT),
    (r"^Target location .* not found", Reason.UNKNOWN_TARGET),
    (r"^Cannot move container", Reason.CONTAINER_INTO_CONTAINER),
    (r"^Cannot place on .*because it is closed", Reason.TARGET_CLOSED),
    (r"^Cannot place on .*Cannot access", Reason.TARGET_DRAWER_BLOCKED),
    (r"^Cannot place on .*blocked by objects on top", Reason.TARGET_COVERED),
    (r"^Action already completed", Reason.ALREADY_THERE),
    (r"^Cannot move cube .*Container .* is blocked by", Reason.CUBE_IN_COVERED_CONTAINER),
    (r"^Cannot move .* is blocked by .* on top of it", Reason.OBJECT_COVERED),
    (r"^Cannot move .*Cannot access", Reason.SOURCE_DRAWER_BLOCKED),
    (r"^Cannot move .*cannot be moved because its container", Reason.SOURCE_COVERED),
    (r"^Cannot move .*because the container is closed", Reason.SOURCE_CLOSED),
    (r"is already open", Reason.ALREADY_OPEN),
    (r"is already closed", Reason.ALREADY_CLOSED),
]


def _expected_reason(message: str) -> Reason | str | None:
    for pattern, reason in _MESSAGE_REASON:
        if re.search(pattern, message):
            return reason
    return "unmapped"


def _validate(nodes: list[str], edges: list[str], command: str) -> tuple[bool, Reason | str | None]:
    world = World(from_wire(nodes, edges), "gsr")
    try:
        act = world.resolve(gsr.parse_validator_command(command))
    except CommandParseError:
        return False, None
    out = act if isinstance(act, Outcome) else world.apply(world.initial, act)
    return out.ok, out.reason


def test_validator_every_case() -> None:
    cases = rows("validator")
    assert len(cases) == 12960
    wrong = []
    for r in cases:
        ok, reason = _validate(r["nodes"], r["edges"], r["command"])
        want = None if r["gsr_valid"] else _expected_reason(r["gsr_reason"])
        if ok != r["gsr_valid"] or (not ok and reason != want):
            wrong.append((r["command"], r["gsr_reason"], reason))
    assert not wrong, f"{len(wrong)} differ, e.g. {wrong[:3]}"


def test_reply_parser_every_case() -> None:
    cases = rows("reply_parser")
    assert len(cases) == 253
    wrong = [(r["reply"], r["gsr_command"], got) for r in cases
             if (got := gsr.reply_command(r["reply"])) != r["gsr_command"]]
    assert not wrong, wrong[:5]


def _effect_ok(r: dict[str, Any]) -> bool:
    world = World(from_wire(r["nodes"], r["edges"]), "gsr")
    cmd = gsr.parse_validator_command(r["command"])
    act = world.resolve(cmd)
    assert not isinstance(act, Outcome)
    out = world.apply(world.initial, act)
    assert out.ok, (r["command"], out.message)
    nodes, edges = to_wire(world.to_graph(out.state))
    kind, detail, x, y = r["kind"], r["detail"], cmd.obj, cmd.target
    if kind == "moved":
        return out.note in (None, Note.OVERFLOW_TO_TABLE) and (nodes, edges) == (r["next_nodes"], r["next_edges"])
    if kind == "noop":
        return out.note is Note.NO_EFFECT and out.state == world.initial
    # physics: the deterministic readings fixed by the conformance README
    es = set(edges)
    if "falls inside" in detail:
        return out.note is None and f"{x}(in){y}" in es
    if "box placed" in detail or "analyzer has no" in detail:
        return out.note is Note.NO_COMPLETION and f"{x}(out)table" in es
    if "contents not carried" in detail:
        inside = [e.split("(")[0] for e in r["edges"] if e.endswith(f"(in){x}")]
        return out.note is None and bool(inside) and all(f"{i}(on)table" in es for i in inside)
    raise AssertionError(f"unknown effect detail {detail!r}")


def test_effects_every_case() -> None:
    cases = rows("effects")
    assert len(cases) == 1465
    wrong = [(r["command"], r["kind"], r["detail"]) for r in cases if not _effect_ok(r)]
    assert not wrong, wrong[:5]


def test_judge_every_case() -> None:
    cases = rows("judge")
    assert len(cases) == 780
    wrong = []
    for r in cases:
        graph = from_wire(r["nodes"], r["edges"])
        score = official_score(read_instruction(r["instruction"], graph), graph)
        total = r["gsr_total"]
        progress = None if total == 0 else r["gsr_correct"] / total
        if score.success != r["gsr_success"] or (progress is None) != (score.progress is None) or (
            progress is not None and score.progress is not None and abs(score.progress - progress) > 1e-9
        ):
            wrong.append((r["instruction"], r["gsr_message"], score))
    assert not wrong, wrong[:3]


# -- regression table: one row per divergence class ------------------------------------------------
BOXES = (["table", "red_box", "blue_lid_box(open)", "plate", "milk", "ketchup", "red_cube1", "red_mug1",
          "yellow_cube1"],
         ["red_box(on)table", "blue_lid_box(on)table", "plate(on)table", "milk(on)table", "ketchup(on)table",
          "red_cube1(on)table", "red_mug1(in)plate", "yellow_cube1(on)ketchup"])


@pytest.mark.parametrize(
    ("command", "gsr_edge", "gsr_note", "robosr_edge"),
    [
        # effects: "on" an open-top container drops inside
        ("move red_cube1 on red_box", "red_cube1(in)red_box", None, "red_cube1(on)red_box"),
        ("move red_cube1 to blue_lid_box", "red_cube1(in)blue_lid_box", None, "red_cube1(on)blue_lid_box"),
        # "in" a non-container: a silent refusal (robosr: lands on top)
        ("move red_cube1 in milk", "red_cube1(on)table", Note.NO_EFFECT, "red_cube1(on)milk"),
        # a full plate (1) refuses silently (robosr: overflow to the table)
        ("move red_cube1 in plate", "red_cube1(on)table", Note.NO_EFFECT, "red_cube1(on)table"),
        # "on" a non-container asset: unsupported, no completion (robosr: on it)
        ("move red_cube1 on milk", "red_cube1(out)table", Note.NO_COMPLETION, "red_cube1(on)milk"),
        # a box anywhere but the table ends (out)table (robosr: on it)
        ("move red_box on milk", "red_box(out)table", Note.NO_COMPLETION, "red_box(on)milk"),
        # a moved plate leaves its contents on the table (robosr: they travel)
        ("move plate in red_box", "red_mug1(on)table", None, "red_mug1(in)plate"),
    ],
)
def test_effect_classes(command: str, gsr_edge: str, gsr_note: Note | None, robosr_edge: str) -> None:
    g = from_wire(*BOXES)
    out = apply_command(g, command, profile="gsr")
    assert out.ok and out.note is gsr_note and gsr_edge in to_wire(out.graph)[1]
    ref = apply_command(g, command, profile="robosr")
    assert ref.ok and robosr_edge in to_wire(ref.graph)[1]


def test_validator_quirks() -> None:
    g = from_wire(*BOXES)
    # rule 2: a cube (on) an object other than the table is blocked "by itself"
    out = apply_command(g, "move yellow_cube1 to table", profile="gsr")
    assert not out.ok and out.reason is Reason.CUBE_IN_COVERED_CONTAINER
    assert apply_command(g, "move yellow_cube1 to table", profile="robosr").ok
    # open/close look names up as substrings of the edges: 'cube' is found (stateless), 'floor' is not
    assert apply_command(g, "open cube", profile="gsr").reason is Reason.NOT_OPENABLE
    assert apply_command(g, "open floor", profile="gsr").reason is Reason.UNKNOWN_OBJECT
    # "the" is read as a name; prefixes, backticks, quotes and state suffixes are unparseable
    out = apply_command(g, "move red_cube1 in the red_box", profile="gsr")
    assert not out.ok and out.reason is Reason.UNKNOWN_TARGET
    for text in ("Action: move red_cube1 in red_box", "`move red_cube1 in red_box`", '"move red_cube1 in red_box"',
                 "move red_cube1(open) in red_box", "move the red_cube1 in red_box"):
        with pytest.raises(CommandParseError):
            gsr.parse_validator_command(text)
    # trailing words after a complete command are ignored; case is folded
    assert apply_command(g, "MOVE red_cube1 IN red_box now, please", profile="gsr").ok
    # no robosr extra rules: an object onto itself is accepted (and does nothing)
    out = apply_command(g, "move milk on milk", profile="gsr")
    assert out.ok and out.note is Note.NO_EFFECT
    assert not apply_command(g, "move milk on milk", profile="robosr").ok


def test_reply_parser_rules() -> None:
    assert gsr.reply_command("<think>Action: move a in b</think>\nI think so, move red_cube1 into red_box") == \
        "move red_cube1 into red_box"
    assert gsr.reply_command("Put red_cube1 on red_box") == "move red_cube1 on red_box"
    assert gsr.reply_command("Action: open drawer_low.") == "open short_cabinet/drawer_low"
    for reply in ("Move red_cube1 in red_box", "MOVE red_cube1 IN red_box", "move red_cube1 upon red_box",
                  "move red_cube1 in red_box;", "**Action:** move red_cube1 in red_box", "Action: END"):
        assert gsr.reply_command(reply) is None, reply


# -- property: outside the documented classes the profiles agree ---------------------------------
@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_profiles_agree_outside_the_documented_classes(seed: int) -> None:
    rng = random.Random(seed)
    graph = random_scene(rng, cabinet=seed % 2 == 0)
    wg, wr = World(graph, "gsr"), World(graph, "robosr")
    state = wr.initial
    compared = 0
    for _ in range(6):
        actions = all_actions(wr)
        for a in actions:
            if a.verb == MOVE and (gsr.divergence(wr, state, a.x, a.y, a.rel) is not None or a.x == wr.table):
                continue
            og, orr = wg.apply(state, a), wr.apply(state, a)
            assert (og.ok, og.reason, og.state, og.note) == (orr.ok, orr.reason, orr.state, orr.note), \
                (wr.text(a), og.message, orr.message)
            compared += 1
        valid = [a for a in actions if (o := wr.apply(state, a)).ok and o.note is None]
        if not valid:
            break
        state = wr.apply(state, rng.choice(valid)).state
    assert compared > 0
