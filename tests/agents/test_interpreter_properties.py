"""Invariants of the interpreter on arbitrary input: it never raises, and every goal it returns is groundable."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from robosr.agents.interpreter import interpret
from robosr.agents.interpreter.lexicon import COLOURS, KINDS, PREPOSITIONS, QUANTIFIERS, VERBS
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.world.goals import ground
from robosr.world.model import World

SAMPLE = load_gsr_tasks(sample_configs_path())
WORDS = sorted(set(VERBS) | set(PREPOSITIONS) | set(KINDS) | set(COLOURS) | set(QUANTIFIERS)) + [
    "the", "a", "and", ",", ".", "except", "not", "it", "them", "drawer_low", "red_cube1", "blue_box", "milk",
    "corresponding", "different", "by", "colour", "one", "per", "of", "banana", "next", "to", "some", "—", "'s"]


@settings(max_examples=150, deadline=None)
@given(st.integers(0, len(SAMPLE) - 1), st.lists(st.sampled_from(WORDS), min_size=0, max_size=14))
def test_never_raises_and_goals_ground(index, words):
    task = SAMPLE[index]
    it = interpret(" ".join(words), task.graph)
    assert (it.goal is None) == (it.failure is not None)
    assert it.message
    if it.goal is not None:
        world = World(task.graph)
        ground(it.goal, world, task.graph)  # every name it uses exists; raises GoalError otherwise


@settings(max_examples=40, deadline=None)
@given(st.integers(0, len(SAMPLE) - 1), st.sampled_from(["upper", "lower", "title", "same"]),
       st.sampled_from(["", ".", "!", " please", ", thanks"]))
def test_case_and_punctuation_do_not_change_the_goal(index, case, tail):
    from robosr.agents.interpreter import same_goal

    task = SAMPLE[index]
    text = {"upper": str.upper, "lower": str.lower, "title": str.title, "same": str}[case](task.instruction) + tail
    it = interpret(text, task.graph)
    assert it.ok, (text, it.message)
    assert same_goal(it.goal, task.goal, task.graph)
