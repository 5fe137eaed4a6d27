"""Goal parsers: rules refuses on unexplained words, the cascade falls through, goal-planner plans."""

from __future__ import annotations

import pytest

from robosr.agents.base import build_agent
from robosr.agents.goalparse import GoalParse, RefusalReason, build_parser
from robosr.agents.goalparse.base import from_goal_text
from robosr.agents.goalparse.cascade import CascadeParser
from robosr.bench.goal_accuracy import goal_accuracy
from robosr.bench.runner import run_episode
from robosr.errors import ConfigError, RegistryError
from robosr.schema.graph import SceneGraph
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path

TASKS = load_gsr_tasks(sample_configs_path())


def test_rules_parses_every_bundled_instruction_to_the_evaluators_goal() -> None:
    p = build_parser("rules")
    for t in TASKS:
        out = p.parse(t.instruction, t.graph)
        assert out.ok, out.detail
        assert goal_accuracy(out.goal, t.goal, t.graph).correct


def test_rules_refuses_when_a_content_word_is_unexplained() -> None:
    t = TASKS[0]
    out = build_parser("rules").parse("yesterday move all red cubes into the blue box", t.graph)
    assert not out.ok and out.reason is RefusalReason.UNEXPLAINED_WORDS and "yesterday" in out.detail
    lenient = build_parser("rules", strict=False).parse("yesterday move all red cubes into the blue box", t.graph)
    assert lenient.ok


def test_rules_refuses_a_reading_the_answer_check_finds_wanting() -> None:
    g = TASKS[6].graph  # a three-drawer cabinet
    ins = "close the third drawer from the top, thanks"
    lenient = build_parser("rules", check=False).parse(ins, g)
    assert lenient.ok and set(lenient.text.splitlines()) == {"short_cabinet/drawer_high closed"}  # misread
    out = build_parser("rules").parse(ins, g)
    assert not out.ok and out.reason is RefusalReason.UNEXPLAINED_WORDS and "the low drawer" in out.detail
    assert build_parser("rules").parse("close the top drawer", g).text == "short_cabinet/drawer_high closed"


class _Fixed:
    def __init__(self, name: str, text: str | None) -> None:
        self.name, self.text = name, text

    def parse(self, instruction: str, graph: SceneGraph) -> GoalParse:
        if self.text is None:
            return GoalParse(self.name, None, "", RefusalReason.NOT_UNDERSTOOD, "no")
        return from_goal_text(self.name, self.text, graph)


def test_cascade_falls_through_refusals_and_grounding_failures() -> None:
    t = TASKS[0]
    c = CascadeParser([_Fixed("a", None), _Fixed("b", "purple_cube9 in blue_box"), _Fixed("c", "every red cube in blue_box")])
    out = c.parse(t.instruction, t.graph)
    assert out.ok and out.parser == "c" and out.tried == ("a", "b", "c")
    assert goal_accuracy(out.goal, t.goal, t.graph).correct
    none = CascadeParser([_Fixed("a", None), _Fixed("b", "every red cube into blue_box")]).parse("x", t.graph)
    assert none.reason is RefusalReason.ALL_REFUSED and "syntax" in none.detail


def test_parser_options_and_names_are_checked() -> None:
    with pytest.raises(RegistryError):
        build_parser("nope")
    with pytest.raises(ConfigError):
        build_parser("rules", colour="red")
    with pytest.raises(ConfigError):
        build_parser("cascade", order="rules,llm")  # llm without an endpoint model
    with pytest.raises(ConfigError, match="quantize"):  # the model's options reach it through a cascade
        build_agent("goal-planner", parser="cascade", quantize="int4")
    with pytest.raises(ConfigError, match="quantize"):
        build_agent("goal-planner", parser="model", quantize="int4")


def test_goal_planner_with_rules_solves_the_bundled_sample_and_says_its_goal() -> None:
    for t in TASKS:
        agent = build_agent("goal-planner", parser="rules")
        rec = run_episode(t, agent, mode="reference", seed=0)
        assert rec.official_progress == 1.0
        assert agent.goal_parse is not None and agent.goal_parse.ok
    agent = build_agent("goal-planner", parser="rules")
    agent.reset(TASKS[0].instruction, TASKS[0].graph)
    from robosr.agents.base import Observation

    reply = agent.act(Observation("t", TASKS[0].instruction, TASKS[0].graph, 0, "reference"))
    assert reply.startswith("Reasoning: goal (rules): {red_cube1")


def test_goal_planner_refusal_ends_with_a_reason() -> None:
    agent = build_agent("goal-planner", parser="rules")
    t = TASKS[0]
    agent.reset("juggle the teapots", t.graph)
    from robosr.agents.base import Observation

    reply = agent.act(Observation("t", "juggle the teapots", t.graph, 0, "reference"))
    assert "cannot interpret the instruction (unknown_object)" in reply and reply.endswith("Action: END")


def test_goal_planner_runs_are_labelled_by_their_parser() -> None:
    from robosr.agents.base import agent_config
    from robosr.bench.report import run_label

    def label(**opts: str) -> str:
        assert agent_config("goal-planner", opts) is not None
        return run_label({"agent": "goal-planner", "options": opts})

    assert label() == "goal-planner:cascade"
    assert label(parser="model") == "goal-planner:model"
    assert label(parser="model", quantize="int8", adapter="runs/goals/sft3/") == "goal-planner:model+adapter:sft3+int8"
    assert label(llm_model="Qwen/Qwen3-8B") == "goal-planner:cascade+llm:Qwen/Qwen3-8B"
    assert label(parser="llm", llm_model="m") == "goal-planner:llm:m"
    assert label(parser="rules", quantize="int8") == "goal-planner:rules"  # rules have no weights


def test_rules_refuse_a_reading_that_lost_its_groups() -> None:
    """A distinct assignment of no groups says nothing: the cascade must fall through, not plan to it."""
    g = load_gsr_tasks(sample_configs_path())[6].graph
    rules = build_parser("rules")
    lost = rules.parse("Get milk, the popcorn, plus the yellow_book in the cabinet, in separate layers.", g)
    assert not lost.ok and "no group" in lost.detail
    ok = rules.parse("put the milk, the popcorn and the yellow book in separate drawers", g)
    assert ok.ok and ok.text.startswith("each of milk, popcorn, yellow_book in distinct")
