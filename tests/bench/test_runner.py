"""The episode runner: protocol of each mode, end reasons, repetition rule, records."""

from __future__ import annotations

import pytest

from robosr.agents.base import build_agent
from robosr.bench.records import EndReason, Mode, StepStatus
from robosr.bench.runner import DEFAULT_MAX_STEPS, goal_roles, reply_is_end, run_episode
from robosr.errors import ConfigError
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.world import gsr
from robosr.world.commands import parse_command
from robosr.world.model import Outcome, Reason, World
from tests.bench.tiny import Scripted, tiny_task
from tests.corpus import CORPUS

SAMPLE = load_gsr_tasks(sample_configs_path())


@pytest.mark.parametrize("mode", list(Mode))
def test_planner_solves_every_sample_config_in_every_mode(mode: Mode) -> None:
    agent = build_agent("planner")
    for task in SAMPLE:
        rec = run_episode(task, agent, mode=mode, seed=3)
        assert rec.end_reason is EndReason.AGENT_END, (task.number, rec.end_reason)
        assert rec.official_success and rec.strict_success and rec.official_progress == 1.0
        assert rec.strict_met_any_step and rec.official_met_any_step
        assert rec.steps[-1].status is StepStatus.END
        assert rec.privileged and rec.agent == "planner"


def test_reference_observation_has_no_history_or_feedback() -> None:
    agent = Scripted(["Action: move red_cube1 in red_box", "move red_cube2 into red_box", "Action: END"])
    rec = run_episode(tiny_task(), agent, mode="reference")
    assert rec.end_reason is EndReason.AGENT_END and rec.official_success
    first, second, third = agent.seen
    assert first.previous_action is None and first.step == 0 and first.mode == "reference"
    assert second.previous_action == "move red_cube1 in red_box" and second.previous_ok is True
    assert third.history == () and third.feedback is None and third.step == 2
    assert "red_cube1(in)red_box" in [str(e) for e in second.graph.edges]
    assert rec.steps[1].command == "move red_cube2 into red_box"
    assert "red_cube1(in)red_box" in rec.steps[1].edges and "red_cube1(in)red_box" in rec.final_edges
    assert rec.moved == (("red_cube1", "in", "red_box"), ("red_cube2", "in", "red_box"))


def test_non_privileged_agents_never_get_the_task() -> None:
    task = tiny_task()
    plain, priv = Scripted(["END"]), Scripted(["END"], privileged=True)
    run_episode(task, plain)
    run_episode(task, priv)
    assert plain.reset_args[0][2] is None and priv.reset_args[0][2] is task


def test_every_corpus_invalid_plan_ends_with_the_corpus_reason() -> None:
    checked = 0
    for ct in CORPUS.values():
        for bad in ct.invalid:
            task = tiny_task(f"c-{ct.name}", nodes=ct.nodes, edges=ct.edges, goal=ct.goal)
            # the corpus states robosr's reasons; the reference protocol runs GSR-bench's rules (gsr profile),
            # which order some checks differently or accept the command (documented divergence classes)
            world = World(task.graph, "gsr")
            if any(gsr.reply_command(f"Action: {c}") is None for c in bad.commands):
                continue  # a form GSR-bench's reply parser does not read (e.g. 'upon')
            state, expect = world.initial, None
            for c in bad.commands:
                act = world.resolve(parse_command(c))
                out = act if isinstance(act, Outcome) else world.apply(state, act)
                if not out.ok:
                    expect = out.reason
                    break
                state = out.state
            if expect is None:
                continue
            rec = run_episode(task, Scripted([f"Action: {c}" for c in bad.commands]), max_steps=50)
            last = rec.steps[-1]
            assert rec.end_reason is EndReason.INVALID_COMMAND and last.status is StepStatus.REFUSED
            assert last.reason is expect, (ct.name, bad)
            assert len(rec.steps) == len(bad.commands) and rec.executed == len(bad.commands) - 1
            assert last.message.startswith(f"rule {bad.reason.rule}:") or bad.reason.rule is None
            checked += 1
    assert checked >= 5


def test_hallucinated_name_is_refused_with_rule_1() -> None:
    rec = run_episode(tiny_task(), Scripted(["Action: move green_cube9 in red_box"]))
    assert rec.end_reason is EndReason.INVALID_COMMAND and rec.steps[0].reason is Reason.UNKNOWN_OBJECT
    assert rec.steps[0].message.startswith("rule 1")


def test_unparseable_reply_ends_reference_but_not_feedback() -> None:
    rec = run_episode(tiny_task(), Scripted(["I would pick up the cube"]))
    assert rec.end_reason is EndReason.UNPARSEABLE and rec.steps[0].status is StepStatus.UNPARSEABLE
    agent = Scripted(["hmm", "Action: move red_cube1 in red_box", "Action: move red_cube2 in red_box", "END"])
    rec = run_episode(tiny_task(), agent, mode="feedback")
    assert rec.end_reason is EndReason.AGENT_END and rec.official_success
    assert agent.seen[1].feedback and "Action:" in agent.seen[1].feedback and agent.seen[1].previous_ok is False


def test_reference_aba_repetition_is_skipped_and_the_episode_goes_on() -> None:
    # GSR-bench's guard: A-B-A is not executed, the agent is told so (no graph), the episode goes on
    replies = ["Action: move red_cube1 in red_box", "Action: move red_cube1 in blue_box",
               "Action: move red_cube1 in red_box", "Action: move red_cube1 in red_box", "Action: END"]
    agent = Scripted(replies)
    rec = run_episode(tiny_task(), agent)
    assert [s.status for s in rec.steps] == [StepStatus.EXECUTED, StepStatus.EXECUTED, StepStatus.REPEATED,
                                             StepStatus.EXECUTED, StepStatus.END]
    assert "is the same as the one before last" in rec.steps[2].message
    assert agent.seen[3].previous_status == "repeated"
    assert rec.executed == 3 and "red_cube1(in)red_box" in rec.final_edges


def test_feedback_aba_is_refused_only_when_it_loops_back_to_the_same_state() -> None:
    # A, B, A where B moved the cube elsewhere: the state differs from when A was issued -> allowed.
    replies = ["Action: move red_cube1 in red_box", "Action: move red_cube1 in blue_box",
               "Action: move red_cube1 in red_box", "Action: move red_cube2 in red_box", "END"]
    rec = run_episode(tiny_task(), Scripted(replies), mode="feedback")
    assert [s.status for s in rec.steps[:3]] == [StepStatus.EXECUTED] * 3 and rec.official_success
    # A, B, A where B undid A: a loop -> refused with feedback, the agent continues.
    replies = ["Action: move red_cube1 in red_box", "Action: move red_cube1 to table",
               "Action: move red_cube1 in red_box", "Action: move red_cube2 in red_box", "END"]
    agent = Scripted(replies)
    rec = run_episode(tiny_task(), agent, mode="feedback")
    assert rec.steps[2].status is StepStatus.REPEATED and "A-B-A" in agent.seen[3].feedback
    assert rec.end_reason is EndReason.AGENT_END and rec.executed == 3


def test_feedback_refusal_is_shown_and_the_agent_continues() -> None:
    agent = Scripted(["Action: move red_cube1 in red_cube2", "Action: move red_cube1 in red_box",
                      "Action: move red_cube2 in red_box", "Action: END"])
    rec = run_episode(tiny_task(), agent, mode="feedback")
    assert rec.steps[0].status is StepStatus.REFUSED and rec.steps[0].reason is Reason.TARGET_IS_CUBE_OR_MUG
    obs = agent.seen[1]
    assert obs.previous_ok is False and obs.previous_action == "move red_cube1 in red_cube2"
    assert obs.feedback == rec.steps[0].message and obs.history == ()
    assert agent.seen[2].history == ("move red_cube1 in red_box",)
    assert rec.official_success and rec.end_reason is EndReason.AGENT_END


def test_budget_counts_executed_commands_in_reference_and_attempts_in_feedback() -> None:
    cycle = ["Action: move blue_cube1 in red_box", "Action: move blue_cube1 in blue_box"]
    rec = run_episode(tiny_task(), Scripted(cycle * 3 + ["Action: move blue_cube1 in red_box"]), max_steps=3,
                      mode="feedback")
    assert rec.end_reason is EndReason.STEP_LIMIT and len(rec.steps) == 3
    refusing = Scripted(["Action: open red_box"])  # not openable: refused every time
    rec = run_episode(tiny_task(), refusing, mode="feedback", max_steps=4)
    assert rec.end_reason is EndReason.STEP_LIMIT and len(rec.steps) == 4 and rec.executed == 0
    assert DEFAULT_MAX_STEPS[Mode.REFERENCE] == 14
    steps = [f"Action: move {c} in {b}" for c, b in [("blue_cube1", "red_box"), ("blue_cube1", "blue_box")] * 2]
    rec = run_episode(tiny_task(), Scripted(steps[:2] + ["Action: move red_cube1 in blue_box"] * 3), max_steps=3)
    assert rec.executed == 3 and rec.end_reason is EndReason.STEP_LIMIT


def test_agent_exceptions_become_agent_error_records() -> None:
    class Boom(Scripted):
        def act(self, obs):  # type: ignore[no-untyped-def]
            raise RuntimeError("backend exploded")

    rec = run_episode(tiny_task(), Boom([]))
    assert rec.end_reason is EndReason.AGENT_ERROR and "backend exploded" in (rec.error or "")
    assert rec.steps[0].status is StepStatus.ERROR


def test_instruction_override_is_shown_but_the_goal_is_unchanged() -> None:
    agent = Scripted(["END"])
    rec = run_episode(tiny_task(), agent, instruction="put every red block in the red crate")
    assert agent.seen[0].instruction == "put every red block in the red crate"
    assert rec.instruction == "put every red block in the red crate" and not rec.official_success
    assert rec.goal_subjects == ("red_cube1", "red_cube2") and rec.goal_targets == ("red_box",)


def test_reply_end_rule() -> None:
    assert reply_is_end("END") and reply_is_end("Action: END") and reply_is_end("Reasoning: done\nAction: END")
    assert reply_is_end("**Action:** END.")
    assert not reply_is_end("Action: move a in b\nAction: END")
    assert not reply_is_end("The task will END when all cubes are in")
    assert not reply_is_end("")


def test_bad_arguments_are_config_errors() -> None:
    with pytest.raises(ConfigError, match="mode"):
        run_episode(tiny_task(), Scripted(["END"]), mode="chaos")
    with pytest.raises(ConfigError, match="max_steps"):
        run_episode(tiny_task(), Scripted(["END"]), max_steps=0)


def test_goal_roles_of_sample_tasks() -> None:
    task = next(t for t in SAMPLE if t.number == 141)
    subjects, targets = goal_roles(task.goal, task.graph)
    assert set(subjects) == {"milk", "popcorn", "yellow_book"}
    assert all("drawer" in t for t in targets) and len(targets) == 3


def test_perturb_mode_is_deterministic_and_logged() -> None:
    agent = build_agent("planner")
    task = next(t for t in SAMPLE if t.number == 180)
    a = run_episode(task, agent, mode="perturb", seed=11, perturb_probability=0.6)
    b = run_episode(task, agent, mode="perturb", seed=11, perturb_probability=0.6)
    c = run_episode(task, agent, mode="perturb", seed=12, perturb_probability=0.6)
    assert a.perturbations and a.steps == b.steps
    assert a.steps != c.steps
    assert a.steps[0].perturbation is None  # never before the first observation
    assert a.official_success
    none = run_episode(task, agent, mode="perturb", seed=11, perturb_probability=0.0)
    assert not none.perturbations


def test_perturb_aba_after_the_environment_undid_it_is_not_a_repetition(monkeypatch: pytest.MonkeyPatch) -> None:
    from robosr.bench import runner
    from robosr.bench.records import Perturbation, PerturbKind
    from robosr.world.commands import parse_command

    script = {2: "move red_cube1 to table", 3: "move blue_cube1 to table"}

    def scripted(world, state, *, seed, task_id, turn, probability):  # type: ignore[no-untyped-def]
        if turn not in script:
            return None
        out = world.apply(state, world.resolve(parse_command(script[turn])))
        return out.state, Perturbation(PerturbKind.DROP_TO_TABLE, script[turn])

    monkeypatch.setattr(runner, "perturb", scripted)
    replies = ["Action: move red_cube1 in red_box", "Action: move blue_cube1 in blue_box",
               "Action: open red_box",  # refused (not openable); the environment acts meanwhile
               "Action: move red_cube1 in red_box", "Action: move red_cube2 in red_box", "END"]
    rec = run_episode(tiny_task(), Scripted(replies), mode="perturb")
    assert [s.status for s in rec.steps] == [StepStatus.EXECUTED, StepStatus.EXECUTED, StepStatus.REFUSED,
                                             StepStatus.EXECUTED, StepStatus.EXECUTED, StepStatus.END]
    assert [p.command for p in rec.perturbations] == list(script.values()) and rec.official_success
