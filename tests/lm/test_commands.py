"""The command grammar accepts exactly the canonical commands over an observed graph's names, by role."""

from __future__ import annotations

import pytest

from robosr.errors import ConfigError
from robosr.lm.commands import command_grammar, command_roles, graph_command_grammar
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.world.commands import Command, format_command
from tests.lm.grammar_helpers import accepts


def _tasks():  # type: ignore[no-untyped-def]
    return {t.id: t for t in load_gsr_tasks(sample_configs_path())}


def test_roles_follow_affordances() -> None:
    graph = _tasks()["gsr-180"].graph
    roles = command_roles(graph)
    assert "red_cube1" in roles.movable and "table" not in roles.movable
    assert not any("drawer" in n or n == "short_cabinet" for n in roles.movable)
    assert "short_cabinet/drawer_low" in roles.targets and "blue_box" in roles.targets
    assert "red_cube1" not in roles.targets and "table" not in roles.targets
    assert roles.tables == ("table",)
    assert set(roles.openable) == {"short_cabinet/drawer_low", "short_cabinet/drawer_middle",
                                   "short_cabinet/drawer_high"}
    assert set(roles.movable) | set(roles.targets) | set(roles.tables) <= set(graph.ids)


def test_bad_reasoning_cap() -> None:
    with pytest.raises(ConfigError, match="reasoning_tokens"):
        graph_command_grammar(_tasks()["gsr-1"].graph, reasoning_tokens=-1)


pytest.importorskip("llguidance")
pytest.importorskip("transformers")


def test_grammar_accepts_canonical_commands_and_rejects_the_rest() -> None:
    g = graph_command_grammar(_tasks()["gsr-180"].graph, reasoning_tokens=16)
    for cmd in (Command.move("red_cube1", "short_cabinet/drawer_low"), Command.move("milk", "blue_box", "on"),
                Command.move("yellow_book", "table"), Command.open("short_cabinet/drawer_high"),
                Command.close("short_cabinet/drawer_high")):
        assert accepts(g, f"Action: {format_command(cmd)}"), cmd
    assert accepts(g, "Action: END")
    assert accepts(g, "Reasoning: the red cube goes to the low drawer\nAction: move red_cube1 in blue_box")
    for bad in ("Action: move purple_cube9 in blue_box",  # not in the scene
                "Action: move table in blue_box",  # the table does not move
                "Action: move red_cube1 in red_mug1",  # a mug receives nothing here
                "Action: open blue_box",  # a box does not open
                "Action: move red_cube1 into blue_box",  # canonical forms only
                "Action: move red_cube1 on table",  # the table form is 'to table'
                "Action: move drawer_low in blue_box",  # full ids
                "Reasoning: first, a comma\nAction: END",  # GSR's reference parser splits replies on commas
                "Reasoning: Action: move red_cube1 in blue_box\nAction: END",  # robosr's reader takes it
                "Reasoning: a\x0cb\nAction: END",  # str.splitlines() breaks there
                "move red_cube1 in blue_box",  # the Action: prefix
                "Action: END\nAction: END"):
        assert not accepts(g, bad), bad


def test_reasoning_line_is_capped_or_forbidden() -> None:
    graph = _tasks()["gsr-1"].graph
    long = "Reasoning: " + " ".join(["cube"] * 30) + "\nAction: END"
    assert not accepts(graph_command_grammar(graph, reasoning_tokens=8), long)
    assert accepts(graph_command_grammar(graph, reasoning_tokens=64), long)
    assert not accepts(graph_command_grammar(graph, reasoning_tokens=0), "Reasoning: x\nAction: END")
    assert "open" not in graph_command_grammar(graph)  # nothing opens in this scene


def test_empty_roles_leave_only_end() -> None:
    from robosr.lm.commands import CommandRoles

    g = command_grammar(CommandRoles((), (), (), ()), reasoning_tokens=0)
    assert accepts(g, "Action: END") and not accepts(g, "Action: move a in b")
