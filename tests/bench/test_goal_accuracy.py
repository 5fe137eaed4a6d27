"""Goal accuracy: canonical comparison, semantic equivalence, refusals and ungrounded goals."""

from __future__ import annotations

from robosr.bench.goal_accuracy import GoalMatch, canonical, goal_accuracy
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.world.goal_ground import compact_goal, ground_names
from robosr.world.goal_text import parse_goal_text
from robosr.world.goals import Goal, Located

TASKS = {t.number: t for t in load_gsr_tasks(sample_configs_path())}


def _g(text: str, n: int) -> Goal:
    return ground_names(parse_goal_text(text), TASKS[n].graph)


def test_a_goal_matches_itself_and_its_compact_form_exactly() -> None:
    for t in TASKS.values():
        assert goal_accuracy(t.goal, t.goal, t.graph).match is GoalMatch.EXACT
        assert goal_accuracy(ground_names(compact_goal(t.goal, t.graph), t.graph), t.goal, t.graph).match \
            is GoalMatch.EXACT


def test_order_and_form_do_not_matter_but_content_does() -> None:
    t = TASKS[131]
    shuffled = Goal(tuple(reversed(t.goal.conditions)))
    assert canonical(shuffled, t.graph) == canonical(t.goal, t.graph)
    wrong = _g("every red cube/mug in blue_box\nevery yellow cube/mug in yellow_box\nevery blue cube/mug in red_box", 131)
    assert goal_accuracy(wrong, t.goal, t.graph).match is GoalMatch.WRONG
    partial = _g("every red cube/mug in red_box", 131)
    assert not goal_accuracy(partial, t.goal, t.graph).correct


def test_a_different_form_with_the_same_meaning_is_equivalent() -> None:
    t = TASKS[141]  # distinct drawers: without "only" the optimal plan still leaves the drawers to the three
    loose = _g("each of milk, popcorn, yellow_book in distinct {drawer_low, drawer_middle, drawer_high}", 141)
    assert goal_accuracy(loose, t.goal, t.graph).match is GoalMatch.EQUIVALENT


def test_refused_and_ungrounded() -> None:
    t = TASKS[1]
    assert goal_accuracy(None, t.goal, t.graph).match is GoalMatch.NOT_PARSED
    assert goal_accuracy(Goal((Located("ghost", "in", "blue_box"),)), t.goal, t.graph).match is GoalMatch.UNGROUNDED
