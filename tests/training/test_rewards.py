"""The world-model rewards on hand-made completions (pure Python: no torch needed)."""

from __future__ import annotations

import json

import pytest

from robosr.errors import DataError
from robosr.schema.jsonio import dumps
from robosr.schema.wire import from_wire
from robosr.training.rewards import (
    CompletionKind,
    GroundingReward,
    ProgressReward,
    StepReward,
    TerminationReward,
    paper_rewards,
    parse_completion,
    total_reward,
)
from robosr.world.goal_io import goal_dumps
from robosr.world.goals import Goal, Located

NODES = ["table", "blue_box", "red_cube1", "red_cube2"]
GRAPH = from_wire(NODES, ["blue_box(on)table", "red_cube1(on)table", "red_cube2(on)table"])
DONE = from_wire(NODES, ["blue_box(on)table", "red_cube1(in)blue_box", "red_cube2(on)table"])
GOAL = goal_dumps(Goal((Located("red_cube1", "in", "blue_box"),)))


def cols(graph=GRAPH, n=1):  # type: ignore[no-untyped-def]
    return {"scene_graph": [dumps(graph)] * n, "goal": [GOAL] * n, "valid_objects": [[x for x in NODES]] * n}


def score(func, text, graph=GRAPH):  # type: ignore[no-untyped-def]
    return func(None, [text], **cols(graph))[0]


def test_parse_kinds() -> None:
    assert parse_completion("Action: END").kind is CompletionKind.END
    assert parse_completion("Reasoning: all done\nAction: END").kind is CompletionKind.END
    p = parse_completion("Reasoning: cube first\nAction: move red_cube1 in blue_box")
    assert p.kind is CompletionKind.COMMAND and p.command is not None and p.command.obj == "red_cube1"
    assert p.primitives == 1
    assert parse_completion("I am not sure").kind is CompletionKind.UNPARSEABLE
    two = parse_completion("Action: move red_cube1 in blue_box\nAction: move red_cube2 in blue_box")
    assert two.primitives == 2
    bare = parse_completion("move red_cube1 in blue_box\nopen blue_box")
    assert bare.kind is CompletionKind.COMMAND and bare.primitives == 2


def test_step_reward() -> None:
    r = StepReward(alpha=0.7)
    assert score(r, "Action: END", DONE) == 1.0
    assert score(r, "Action: END", GRAPH) == 0.0
    assert score(r, "Action: move red_cube1 in blue_box") == 0.0
    assert score(r, "Action: move red_cube1 in blue_box\nAction: move red_cube2 in blue_box") == -0.7


def test_grounding_reward() -> None:
    r = GroundingReward()
    assert score(r, "Action: move red_cube1 in blue_box") == 1.0
    assert score(r, "Action: move green_cube9 in blue_box") == 0.0  # hallucinated object
    assert score(r, "Action: move red_cube1 in red_box") == 0.0  # hallucinated target
    assert score(r, "Action: END", DONE) == 0.0  # END names no object
    assert score(r, "no idea") == 0.0


def test_termination_reward() -> None:
    r = TerminationReward(beta=2.0)
    assert score(r, "Action: END", DONE) == 1.0
    assert score(r, "Action: END", GRAPH) == -2.0
    assert score(r, "Action: move red_cube1 in blue_box") == 0.0


def test_progress_reward_uses_one_world_step() -> None:
    r = ProgressReward()
    assert score(r, "Action: move red_cube1 in blue_box") == 1.0
    assert score(r, "Action: move red_cube2 in blue_box") == 0.0  # valid but no progress
    assert score(r, "Action: open red_cube1") == 0.0  # refused by the rules


def test_weighted_total_and_conversational_completions() -> None:
    funcs, weights = paper_rewards(lambda_step=2.0, lambda_grounding=0.5, lambda_termination=1.0)
    assert len(funcs) == 3 and weights == [2.0, 0.5, 1.0]
    assert [f.__name__ for f in funcs] == ["r_step", "r_grounding", "r_termination"]
    conv = [{"role": "assistant", "content": "Action: END"}]
    assert total_reward(conv, dumps(DONE), GOAL, NODES, lambda_step=2.0) == 2.0 + 0.0 + 1.0
    assert total_reward("Action: END", dumps(GRAPH), GOAL, NODES, beta=1.0) == -1.0
    assert total_reward("Action: move red_cube1 in blue_box", dumps(GRAPH), GOAL, NODES) == 0.5
    funcs4, weights4 = paper_rewards(lambda_progress=0.3)
    assert funcs4[-1].__name__ == "r_progress" and weights4[-1] == 0.3


def test_batch_of_completions_and_bad_columns() -> None:
    texts = ["Action: END", "Action: move red_cube1 in blue_box", "garbage"]
    assert TerminationReward()(None, texts, **cols(GRAPH, 3)) == [-1.0, 0.0, 0.0]
    with pytest.raises(DataError, match="scene_graph"):
        StepReward()(None, texts, goal=[GOAL] * 3)
    with pytest.raises(DataError, match="3 completions"):
        StepReward()(None, texts, **cols(GRAPH, 2))
    with pytest.raises(DataError, match="goal"):
        StepReward()(None, ["Action: END"], scene_graph=[dumps(GRAPH)], goal=[json.dumps({"x": 1})])


def test_format_reward_grades_the_way_to_one_grounded_command() -> None:
    from robosr.training.rewards import format_reward

    valid = ["table", "red_cube1", "red_box"]
    ladder = ["zz", "Action: zz qq", "Action: move zz", "Action: move red_cube1 qq",
              "Action: move red_cube1 in red_box"]
    scores = [format_reward(t, valid) for t in ladder]
    assert scores == sorted(scores) and len(set(scores)) == len(scores), scores
    assert scores[0] == 0.0 and scores[-1] == 1.0 and format_reward("Action: END", valid) == 1.0
    assert 0.0 < format_reward("move red_cube1 in red_box", valid) < 1.0  # no Action: prefix


def test_format_reward_is_off_by_default_and_weighted_when_on() -> None:
    funcs, weights = paper_rewards()
    assert "r_format" not in [f.__name__ for f in funcs]
    funcs, weights = paper_rewards(lambda_format=0.7)
    assert funcs[-1].__name__ == "r_format" and weights[-1] == 0.7
    out = funcs[-1](None, ["Action: move a in b", "zz"], scene_graph=["{}", "{}"], goal=["", ""],
                    valid_objects=[["a", "b"], ["a", "b"]])
    assert out[0] == 1.0 and out[1] == 0.0
