"""The shared corpus keeps its promises (see the invariants in tests/corpus.py)."""

from __future__ import annotations

import random

import pytest

from robosr.planning.search import plan
from robosr.schema.validate import validate
from robosr.world.model import Reason
from tests.corpus import CORPUS, CorpusTask, replay
from tests.scenes import random_scene

TASKS = sorted(CORPUS)


@pytest.mark.parametrize("name", TASKS)
def test_graph_validates(name: str) -> None:
    report = validate(CORPUS[name].graph())
    assert report.ok, [str(p) for p in report.problems]


@pytest.mark.parametrize("name", TASKS)
def test_valid_plan_reaches_goal_with_declared_notes(name: str) -> None:
    task = CORPUS[name]
    world = task.world()
    run = replay(world, task.plan)
    assert run.ok, [o.message for o in run.outcomes]
    assert task.ground_goal(world).satisfied(run.final)
    notes = tuple((i, o.note) for i, o in enumerate(run.outcomes) if o.note is not None)
    assert notes == task.notes


@pytest.mark.parametrize("name", TASKS)
def test_valid_plan_is_optimal(name: str) -> None:
    task = CORPUS[name]
    world = task.world()
    result = plan(world, task.ground_goal(world))
    assert result.solved
    assert result.length == len(task.plan)


@pytest.mark.parametrize(
    ("name", "k"), [(n, k) for n in TASKS for k in range(len(CORPUS[n].invalid))], ids=lambda v: str(v)
)
def test_invalid_plan_fails_at_its_last_step(name: str, k: int) -> None:
    task: CorpusTask = CORPUS[name]
    bad = task.invalid[k]
    run = replay(task.world(), bad.commands)
    assert run.first_failure == bad.failing_step, [o.message for o in run.outcomes]
    assert run.outcomes[-1].reason is bad.reason, run.outcomes[-1].message


def test_corpus_covers_the_rules() -> None:
    reasons = {bad.reason for t in CORPUS.values() for bad in t.invalid}
    # rule 10 (TARGET_FULL) is unreachable from valid scenes: see the corpus docstring
    rules = {r.rule for r in reasons if r.rule is not None}
    assert rules == set(range(1, 12)) - {10}
    assert Reason.TARGET_FULL not in reasons


def test_random_scenes_are_valid() -> None:
    for seed in range(200):
        g = random_scene(random.Random(seed))
        report = validate(g)
        assert report.ok, (seed, [str(p) for p in report.problems])
