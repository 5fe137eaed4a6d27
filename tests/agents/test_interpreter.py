"""The interpreter agent: wordings -> goals, clear failures, closed-loop recovery."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from robosr.agents.base import AGENTS, Observation, build_agent
from robosr.agents.interpreter import FailureReason, GoalKind, InterpreterAgent, Mismatch, interpret, same_goal
from robosr.schema.wire import from_wire
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.tasks.scoring import score_final
from robosr.world.commands import extract_command, parse_command
from robosr.world.goals import Goal, Located, Selector, evaluate
from robosr.world.model import World

SAMPLE = {t.number: t for t in load_gsr_tasks(sample_configs_path())}
PARAPHRASES = Path(__file__).resolve().parents[2] / "benchmarks" / "paraphrases.json"


def scene():
    nodes = ["table", "blue_box", "red_box", "yellow_lid_box(closed)", "red_cube1", "red_cube2", "yellow_cube1",
             "blue_mug1", "red_mug1", "milk", "short_cabinet", "short_cabinet/drawer_low(closed)",
             "short_cabinet/drawer_middle(closed)", "short_cabinet/drawer_high(open)"]
    edges = ["blue_box(on)table", "red_box(on)table", "yellow_lid_box(on)table", "red_cube1(on)table",
             "red_cube2(in)red_box", "yellow_cube1(on)table", "blue_mug1(on)table", "red_mug1(on)table",
             "milk(on)table", "short_cabinet(on)table"]
    return from_wire(nodes, edges)


def located(names, rel, target):
    return Goal((Located(Selector(names=tuple(names)), rel, target),))


@pytest.mark.parametrize("text", [
    "move all red_cubes into blue_box.",
    "Put all red cubes in the blue box",
    "PLACE EVERY RED BLOCK INTO THE BLUE BIN!",
    "Into the blue box, put all the red cubes.",
    "Could you please transfer the red cubes to the blue container?",
    "Gather the red blocks and drop them inside the blue box.",
    "pick up all of the red cubes and put them in the blue box",
    "Red cubes go into the blue box - all of them.",
    "Move the red cubes, all of them, into the blue box",
])
def test_wordings_of_one_goal(text):
    g = scene()
    it = interpret(text, g)
    assert it.ok, it.message
    assert same_goal(it.goal, located(["red_cube1", "red_cube2"], "in", "blue_box"), g)
    assert it.kind is GoalKind.MOVE


@pytest.mark.parametrize(("text", "names", "rel", "target"), [
    ("put red_cube1 on the table", ["red_cube1"], "on", "table"),
    ("Move the milk into the bottom drawer", ["milk"], "in", "short_cabinet/drawer_low"),
    ("move all mugs into drawer_middle", ["blue_mug1", "red_mug1"], "in", "short_cabinet/drawer_middle"),
    ("Put the yellow block in the yellow box with the lid", ["yellow_cube1"], "in", "yellow_lid_box"),
    ("put everything on the table into the red box",
     ["red_cube1", "yellow_cube1", "blue_mug1", "red_mug1", "milk"], "in", "red_box"),
    ("put everything except the milk and the mugs into the blue box",
     ["red_cube1", "red_cube2", "yellow_cube1"], "in", "blue_box"),
    ("Take the red cubes out of the red box and put them on the table", ["red_cube2"], "on", "table"),
    ("place the blue cup onto the red box", ["blue_mug1"], "on", "red_box"),
    ("move the red things into the top layer", ["red_cube1", "red_cube2", "red_mug1"], "in",
     "short_cabinet/drawer_high"),
])
def test_selections_targets_and_relations(text, names, rel, target):
    g = scene()
    it = interpret(text, g)
    assert it.ok, it.message
    assert same_goal(it.goal, located(names, rel, target), g), it.message


@pytest.mark.parametrize(("text", "names", "target"), [
    ("Would you mind putting the yellow cube in the blue box?", ["yellow_cube1"], "blue_box"),
    ("I'd like every last one of the red cubes in the blue box", ["red_cube1", "red_cube2"], "blue_box"),
    ("Fill the blue bin with the red blocks.", ["red_cube1", "red_cube2"], "blue_box"),
    ("Take both of the mugs and stash them in the red box", ["blue_mug1", "red_mug1"], "red_box"),
    ("Make sure that the red cubes are in the blue box.", ["red_cube1", "red_cube2"], "blue_box"),
    ("Return the blue cup and the red cup to the box that has the colour blue", None, None),
])
def test_constructions(text, names, target):
    g = scene()
    it = interpret(text, g)
    if names is None:  # must not be silently misread: either right or refused with a reason
        assert it.failure is not None or it.objects
        return
    assert it.ok, it.message
    assert same_goal(it.goal, located(names, "in", target), g), it.message


def test_more_general_than_the_official_reader():
    from robosr.errors import InstructionError
    from robosr.tasks.gsr.judge import read_instruction

    g = scene()
    text = "Into the blue box, put all the red cubes."
    with pytest.raises(InstructionError):
        read_instruction(text, g)
    it = interpret(text, g)
    assert it.ok and same_goal(it.goal, located(["red_cube1", "red_cube2"], "in", "blue_box"), g)


def test_interpretation_json_is_versioned():
    doc = interpret("put all red cubes in the blue box", scene()).to_json()
    assert doc["format"] == "robosr.interpretation" and doc["version"] == 1 and doc["ok"]
    assert doc["goal"]["format"] == "robosr.goal"
    bad = interpret("put the banana in the blue box", scene()).to_json()
    assert bad["failure"] == "unknown_object" and bad["goal"] is None


def test_either_destination_and_anaphoric_one():
    g = scene()
    it = interpret("put the red cubes in the blue box or the red box", g)
    assert it.ok and same_goal(it.goal, located(["red_cube1", "red_cube2"], "in", ("blue_box", "red_box")), g)
    it = interpret("put all cubes in the top drawer and the mugs in the bottom one", g)
    want = Goal((Located(Selector(names=("red_cube1", "red_cube2", "yellow_cube1")), "in", "short_cabinet/drawer_high"),
                 Located(Selector(names=("blue_mug1", "red_mug1")), "in", "short_cabinet/drawer_low")))
    assert it.ok and same_goal(it.goal, want, g)


def test_close_it_refers_to_the_destination():
    from robosr.world.goals import HasState

    g = scene()
    it = interpret("put the yellow cube into the yellow lid box and close it", g)
    assert it.ok, it.message
    assert HasState("yellow_lid_box", "closed") in it.goal.conditions
    assert interpret("put the yellow cube on the table and close it", g).failure is FailureReason.AMBIGUOUS_OBJECT


def test_one_of_is_a_choice():
    g = scene()
    it = interpret("put one of the red cubes in the blue box", g)
    assert it.ok and any(type(c).__name__ == "AnyOf" for c in it.goal.conditions)


def test_two_clauses_pair_objects_with_their_own_targets():
    g = scene()
    it = interpret("put the yellow cube in the blue box and the blue mug in the red box", g)
    assert it.ok, it.message
    want = Goal((Located(Selector(names=("yellow_cube1",)), "in", "blue_box"),
                 Located(Selector(names=("blue_mug1",)), "in", "red_box")))
    assert same_goal(it.goal, want, g)


def test_indefinite_singular_is_a_choice_and_open_is_a_state():
    g = scene()
    it = interpret("put a red cube into the blue box, then close the top drawer", g)
    assert it.ok, it.message
    assert it.kind is GoalKind.COMPOSITE
    world = World(g)
    from robosr.planning.search import plan
    from robosr.world.goals import ground
    result = plan(world, ground(it.goal, world))
    assert result.length == 2  # one of the two red cubes (the free one) + the drawer


@pytest.mark.parametrize(("text", "reason"), [
    ("", FailureReason.EMPTY_INSTRUCTION),
    ("put the banana in the blue box", FailureReason.UNKNOWN_OBJECT),
    ("put the red cubes away", FailureReason.NO_TARGET),
    ("move the red cubes into the green box", FailureReason.UNKNOWN_TARGET),
    ("put the red cube in the blue box", FailureReason.AMBIGUOUS_OBJECT),
    ("put the cubes in the box", FailureReason.AMBIGUOUS_TARGET),
    ("put the red cubes into the blue box and into the red box", FailureReason.CONFLICTING_TARGETS),
    ("don't put the milk in the red box", FailureReason.NEGATION_UNSUPPORTED),
    ("put three red cubes into the blue box", FailureReason.TOO_FEW_OBJECTS),
    ("put the green mugs into the blue box", FailureReason.NO_MATCHING_OBJECTS),
    ("put the milk on red_cube1", FailureReason.INVALID_TARGET),
    ("open the milk", FailureReason.NOT_OPENABLE),
    ("put the heavy red cubes in the blue box", FailureReason.UNKNOWN_OBJECT),  # an unknown modifier may restrict
    ("put the red cubes next to the blue box", FailureReason.UNSUPPORTED_RELATION),
    ("place the milk under the red box", FailureReason.UNSUPPORTED_RELATION),
    ("put some red cubes in the blue box", FailureReason.VAGUE_QUANTITY),
    ("put half of the cubes into the red box", FailureReason.VAGUE_QUANTITY),
    ("put the cubes of the milk into the red box", FailureReason.UNSUPPORTED_PHRASE),
    ("put the red cubes in the blue box, then the red box", FailureReason.NO_TARGET),
    ("put the red cubes in the blue box and the red box", FailureReason.AMBIGUOUS_TARGET),  # 'or' would be fine
])
def test_uninterpretable_instructions_fail_with_a_reason(text, reason):
    it = interpret(text, scene())
    assert not it.ok and it.goal is None
    assert it.failure is reason, (it.failure, it.message)
    assert it.message


def test_all_of_them_needs_an_antecedent():
    it = interpret("Put all of them into the blue box", scene())
    assert not it.ok and it.failure is FailureReason.AMBIGUOUS_OBJECT


def test_failure_is_said_and_ends_the_episode():
    g = scene()
    agent = InterpreterAgent()
    agent.reset("put the banana in the blue box", g)
    reply = agent.act(Observation("t", "x", g, 0, "reference"))
    assert "banana" in reply and "cannot interpret" in reply
    assert reply.strip().endswith("Action: END")


def test_unreachable_goal_is_reported():
    from robosr.agents.interpreter import AgentStatus

    g = scene()
    agent = InterpreterAgent()
    agent.reset("put the red box into the blue box", g)  # boxes only ever go to the table
    assert agent.interpretation.ok
    reply = agent.act(Observation("t", "x", g, 0, "reference"))
    assert agent.status is AgentStatus.UNSOLVABLE and "no sequence of valid commands" in reply
    assert reply.strip().endswith("Action: END")


@pytest.mark.parametrize("number", sorted(SAMPLE))
def test_sample_instructions_agree_with_the_evaluator(number):
    t = SAMPLE[number]
    it = interpret(t.instruction, t.graph)
    assert it.ok, it.message
    assert same_goal(it.goal, t.goal, t.graph)


def test_hand_written_paraphrases_of_the_sample_read_right():
    para = json.loads(PARAPHRASES.read_text())
    assert set(map(int, para)) == set(SAMPLE)
    good = sum(1 for k, text in para.items()
               if (it := interpret(text, SAMPLE[int(k)].graph)).ok and same_goal(it.goal, SAMPLE[int(k)].goal,
                                                                                 SAMPLE[int(k)].graph))
    assert good == len(SAMPLE)


def _closed_loop(task, agent, perturb=None, steps=20):
    """Own loop: World.apply + re-observation, with an optional perturbation between steps."""
    world = World(task.graph)
    agent.reset(task.instruction, task.graph)
    state, prev = world.initial, None
    for k in range(steps):
        if perturb is not None:
            state = perturb(world, state, k)
        reply = agent.act(Observation(task.id, task.instruction, world.to_graph(state), k, "perturb", prev, True))
        text = extract_command(reply)
        if text is None:
            assert "END" in reply
            break
        out = world.apply(state, world.resolve(parse_command(text)))
        assert out.ok, (text, out.message)
        state, prev = out.state, text
    return world.to_graph(state)


def test_closed_loop_recovers_from_displacements():
    task = SAMPLE[131]
    done: list[int] = []

    def knock_back(world, state, k):  # each time an object arrives in a box, knock the first one out once
        for i, name in enumerate(world.names):
            code = state.loc[i]
            if "cube" in name and code >= 0 and code & 3 == 1 and i not in done:
                done.append(i)
                return world.move(state, i, world.table, 0).state
        return state

    agent = InterpreterAgent()
    final = _closed_loop(task, agent, knock_back)
    assert done and score_final(task, final).strict.success
    assert any(c.kind is Mismatch.STATE for c in agent.corrections)
    assert any("observed on table" in d for c in agent.corrections for d in c.differences)


def test_registered_and_through_the_runner():
    runner = pytest.importorskip("robosr.bench.runner")
    agent = build_agent("interpreter")
    assert "interpreter" in AGENTS and not agent.privileged
    for mode in ("reference", "perturb"):
        for t in SAMPLE.values():
            rec = runner.run_episode(t, build_agent("interpreter"), mode=mode, seed=3)
            assert rec.official_progress == 1.0 and rec.strict_progress == 1.0, (t.number, mode, rec.end_reason)


def test_goal_only_uses_initial_selection():
    g = scene()
    it = interpret("put all items on the table into the red box", g)
    assert it.ok
    after = from_wire([n.id if n.state is None else f"{n.id}({n.state})" for n in g.nodes],
                      [str(e) for e in g.edges if e.relation != "part_of" and e.subject != "milk"] + ["milk(in)red_box"])
    assert "milk" in it.objects
    assert not evaluate(it.goal, after, initial=g).satisfied


@pytest.mark.parametrize("mode", ["reference", "perturb"])
def test_generated_suites_through_the_runner(mode):
    runner = pytest.importorskip("robosr.bench.runner")
    from robosr.tasks.generate import generate_tasks

    tasks = generate_tasks(3, seed=7)
    for phr in (0, 1):
        progress = [runner.run_episode(t, build_agent("interpreter"), mode=mode, seed=7,
                                       instruction=t.phrasings[phr]).strict_progress for t in tasks]
        assert sum(progress) / len(progress) >= 0.95 and min(progress) == 1.0
