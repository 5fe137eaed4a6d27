"""GSR-bench's reference protocol (FORMAT.md §4) as the runner plays it under the ``gsr`` profile."""

from __future__ import annotations

import pytest

from robosr.bench.records import EndReason, StepStatus
from robosr.bench.runner import run_episode
from robosr.errors import ConfigError, EndpointConfigError, InfrastructureError
from robosr.prompts import reference_observation
from tests.bench.tiny import Scripted, tiny_task

ITEMS = ("table", "red_box", "milk", "red_cube1", "red_cube2", "blue_cube1")
ITEM_EDGES = ("red_box(on)table", "milk(on)table", "red_cube1(on)table", "red_cube2(on)table", "blue_cube1(on)table")


def test_reference_mode_is_gsr_only() -> None:
    assert run_episode(tiny_task(), Scripted(["Action: END"])).profile == "gsr"
    with pytest.raises(ConfigError, match="gsr"):
        run_episode(tiny_task(), Scripted(["Action: END"]), profile="robosr")
    assert run_episode(tiny_task(), Scripted(["END"]), mode="feedback").profile == "robosr"


def test_sixth_identical_command_in_a_row_is_skipped_and_the_guard_resets() -> None:
    task = tiny_task(nodes=ITEMS, edges=ITEM_EDGES)
    rec = run_episode(task, Scripted(["move red_cube1 in milk"] * 7 + ["Action: END"]))
    kinds = [s.status for s in rec.steps]
    # "in" a non-container: accepted, nothing happens, no completion signal (the episode goes on)
    assert kinds[:5] == [StepStatus.NO_EFFECT] * 5 and kinds[5] is StepStatus.REPEATED
    assert "was repeated" in rec.steps[5].message
    assert kinds[6] is StepStatus.NO_EFFECT and kinds[7] is StepStatus.END  # the guard reset after firing


def test_timeout_is_reported_and_the_episode_goes_on() -> None:
    task = tiny_task(nodes=ITEMS, edges=ITEM_EDGES)
    agent = Scripted(["move red_cube1 on milk", "move red_cube1 to table", "move red_cube1 in red_box",
                      "move red_cube2 in red_box", "Action: END"])
    rec = run_episode(task, agent)
    assert [s.status for s in rec.steps] == [StepStatus.TIMEOUT, StepStatus.EXECUTED, StepStatus.EXECUTED,
                                             StepStatus.EXECUTED, StepStatus.END]
    assert "red_cube1(out)table" in rec.steps[1].edges  # unsupported on the milk: the trigger never came
    obs = agent.seen[1]
    assert obs.previous_status == "timeout" and obs.previous_action == "move red_cube1 on milk"
    text = reference_observation(obs.graph, obs.previous_action, obs.previous_status)
    assert text.startswith("The action 'move red_cube1 on milk' timed out waiting for completion signal.")
    assert rec.official_success and rec.end_reason is EndReason.AGENT_END


def test_repetition_observation_has_no_graph() -> None:
    text = reference_observation(tiny_task().graph, "move red_cube1 in red_box", "repeated")
    assert text == "invalid, reason: The action \"{'query': 'move red_cube1 in red_box'}\" is the same as the " \
                   "one before last." and "scene graph" not in text


def test_budget_counts_agent_turns_not_executed_commands() -> None:
    task = tiny_task(nodes=ITEMS, edges=ITEM_EDGES)
    replies = ["move red_cube1 in milk", "move red_cube2 in milk"]  # alternating no-ops, then A-B-A
    rec = run_episode(task, Scripted(replies * 20))
    assert len(rec.steps) == 14 and rec.end_reason is EndReason.STEP_LIMIT and rec.executed == 0
    assert {s.status for s in rec.steps} == {StepStatus.NO_EFFECT, StepStatus.REPEATED}


def test_reply_goes_through_the_reference_parser() -> None:
    # case-sensitive verbs: 'Move' is no command for GSR-bench's parser (robosr's lenient one reads it)
    rec = run_episode(tiny_task(), Scripted(["Move red_cube1 in red_box"]))
    assert rec.end_reason is EndReason.UNPARSEABLE and rec.steps[0].status is StepStatus.UNPARSEABLE
    rec = run_episode(tiny_task(), Scripted(["Move red_cube1 in red_box", "END"]), mode="feedback")
    assert rec.steps[0].status is StepStatus.EXECUTED
    # comma pieces are tried in order
    rec = run_episode(tiny_task(), Scripted(["First, move red_cube1 in red_box", "Action: END"]))
    assert rec.steps[0].status is StepStatus.EXECUTED and rec.steps[0].command == "move red_cube1 in red_box"


class Failing(Scripted):
    def __init__(self, exc: Exception) -> None:
        super().__init__(["END"])
        self.exc = exc

    def act(self, obs):  # type: ignore[no-untyped-def]
        raise self.exc


def test_machinery_failures_are_infrastructure_not_the_agents() -> None:
    rec = run_episode(tiny_task(), Failing(InfrastructureError("endpoint down after 3 retries")))
    assert rec.end_reason is EndReason.INFRASTRUCTURE and not rec.finished
    assert rec.steps[0].status is StepStatus.ERROR and "endpoint down" in (rec.error or "")
    with pytest.raises(EndpointConfigError):
        run_episode(tiny_task(), Failing(EndpointConfigError("HTTP 401: bad key")))
    rec = run_episode(tiny_task(), Failing(RuntimeError("bug")))
    assert rec.end_reason is EndReason.AGENT_ERROR and rec.finished


class Counting(Scripted):
    """Reports token usage per turn, as the llm agent does (``last_usage``)."""

    def act(self, obs):  # type: ignore[no-untyped-def]
        from robosr.agents.endpoint import TokenUsage

        reply = super().act(obs)
        self.last_usage = TokenUsage(100 + len(self.seen), 5)
        return reply


def test_token_usage_is_recorded_per_turn_and_totalled() -> None:
    import json

    from robosr.bench.metrics import aggregate
    from robosr.bench.records import episode_from_json, episode_to_json

    rec = run_episode(tiny_task(), Counting(["move red_cube1 in red_box", "move red_cube2 in red_box", "END"]))
    assert [s.usage.prompt_tokens for s in rec.steps if s.usage] == [101, 102, 103]
    assert episode_from_json(json.loads(json.dumps(episode_to_json(rec)))) == rec
    assert aggregate([rec])["tokens"] == {"prompt_tokens": 306, "completion_tokens": 15, "turns": 3}
