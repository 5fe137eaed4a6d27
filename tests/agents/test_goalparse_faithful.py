"""The answer check: a goal must account for the instruction's colour, kind, drawer-level and state words."""

from __future__ import annotations

import pytest

from robosr.agents.goalparse.faithful import unaccounted
from robosr.data.goal_spec import samples
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.world.goal_ground import ground_names
from robosr.world.goal_text import parse_goal_text


@pytest.fixture(scope="module")
def scene():  # type: ignore[no-untyped-def]
    """Red, yellow and blue boxes, one mug and one cube of each colour, a three-drawer cabinet."""
    return load_gsr_tasks(sample_configs_path())[6].graph


def _check(instruction: str, goal: str, graph) -> tuple[str, ...]:  # type: ignore[no-untyped-def]
    return unaccounted(instruction, ground_names(parse_goal_text(goal), graph), graph)


@pytest.mark.parametrize(("instruction", "right", "wrong"), [
    # colours bind to what they describe: an object's colour to what moves, a box's to the target
    ("put the blue cube into the red box", "blue_cube1 in red_box", "red_cube1 in red_box"),
    ("put the blue cube into the red box", "blue_cube1 in red_box", "red_cube1 in blue_box"),
    ("the yellow crate should hold the red block", "red_cube1 in yellow_box", "yellow_cube1 in yellow_box"),
    # where every mention of a kind has a colour, what moves of that kind has it
    ("the blue crate should get the red cubes", "every red cube in blue_box", "every cube in blue_box"),
    ("put the red and the blue cubes into the yellow box", "{red_cube1, blue_cube1} in yellow_box",
     "every cube in yellow_box"),
    # a selector's colour must be one the instruction gives to objects
    ("put the mugs into the blue box", "every mug in blue_box", "every blue mug in blue_box"),
    # ... or from matching the target's colour, when the instruction names no colour for it
    ("sort the mugs into the boxes of their colours", "every red mug in red_box\nevery blue mug in blue_box\n"
     "every yellow mug in yellow_box", "every red mug in blue_box\nevery blue mug in red_box\n"
     "every yellow mug in yellow_box"),
    # kind words: what moves must be of the kinds named
    ("put the mugs in the bottom drawer", "every mug in drawer_low", "every cube in drawer_low"),
    # a container word needs a place of that kind in the goal: a drawer, or the cabinet it is part of
    ("put the red mug in any drawer", "red_mug1 in one of {drawer_low, drawer_middle, drawer_high}",
     "red_mug1 in red_box"),
    ("put the red mug in the cabinet's top drawer", "red_mug1 in drawer_high", "red_mug1 in red_box"),
    # drawer levels, plain and ordinal
    ("put the red mug into the second drawer from the top", "red_mug1 in drawer_middle", "red_mug1 in drawer_high"),
    ("put the red mug into the first drawer from the top", "red_mug1 in drawer_high", "red_mug1 in drawer_low"),
    ("stick the cube of blue colour into the uppermost drawer", "blue_cube1 in drawer_high",
     "blue_cube1 in drawer_middle"),
    # a state needs an open/close word ("push in" closes a drawer)
    ("push in the top drawer", "drawer_high closed", "drawer_low closed"),
    ("put the mugs in the bottom drawer", "every mug in drawer_low", "drawer_low closed"),
    ("put the red cube in the top drawer and close it", "red_cube1 in drawer_high\ndrawer_high closed",
     "red_cube1 in drawer_high"),
    ("put the red cube in drawer_high, then shut drawer_high", "red_cube1 in drawer_high\ndrawer_high closed",
     "red_cube1 in drawer_high"),
    # a number on a kind is how many of them move
    ("put the three mugs into the red box", "every mug in red_box", "{red_mug1, blue_mug1} in red_box"),
    ("the yellow box should get the 2 mugs which are red or blue", "{red_mug1, blue_mug1} in yellow_box",
     "every mug in yellow_box"),
    # "the red things": every red thing but the containers
    ("put the red things in the blue box", "every red cube/mug in blue_box", "red_cube1 in blue_box"),
    # "the blue and yellow ones": every one of those colours, of the kind last named
    ("the cubes: the red box takes the blue and the yellow ones", "{blue_cube1, yellow_cube1} in red_box",
     "blue_cube1 in red_box"),
    # a placement apart needs a distinct assignment
    ("split the red cube and the blue cube up across the drawers",
     "each of red_cube1, blue_cube1 in distinct {drawer_low, drawer_middle, drawer_high} only",
     "{red_cube1, blue_cube1} in one of {drawer_low, drawer_middle, drawer_high}"),
    ("give the red cube and the blue cube a drawer each",
     "each of red_cube1, blue_cube1 in distinct {drawer_low, drawer_middle, drawer_high}",
     "{red_cube1, blue_cube1} in drawer_middle"),
    # a drawer named by its level is not any drawer
    ("into the top drawer in the cabinet, drop each red cube", "red_cube1 in drawer_high",
     "red_cube1 in one of {drawer_low, drawer_middle, drawer_high}"),
    # "looking at the blocks, ... the blue ones": only the blue ones
    ("looking at the blocks, the yellow box should end up with the blue ones", "blue_cube1 in yellow_box",
     "every cube in yellow_box"),
    # what an exclusion leaves out must not move
    ("put every cube but not the yellow ones into the blue box", "every cube except yellow in blue_box",
     "every cube in blue_box"),
    # ... and what it leaves in must
    ("put all the cubes other than the yellow ones into the blue box", "{red_cube1, blue_cube1} in blue_box",
     "red_cube1 in blue_box"),
    # a plural means all of them: "the cubes" is not one cube by name
    ("put the cubes into the red box", "every cube in red_box", "red_cube1 in red_box"),
    ("move the mugs and the cubes to the blue box", "every cube/mug in blue_box", "every mug in blue_box"),
    ("every drawer should end up with the cubes and mugs of one colour",
     "each of {red_mug1, red_cube1}, {yellow_mug1, yellow_cube1}, {blue_mug1, blue_cube1} in distinct "
     "{drawer_low, drawer_middle, drawer_high} only",
     "each of {red_mug1, red_cube1}, {yellow_mug1, yellow_cube1}, {blue_mug1} in distinct "
     "{drawer_low, drawer_middle, drawer_high} only"),
    # what moves must be named, or be of a kind the instruction speaks of
    ("put the milk and the popcorn into the red box", "{milk, popcorn} in red_box",
     "{milk, popcorn, yellow_book} in red_box"),
    ("the red crate needs the book plus the milk", "{yellow_book, milk} in red_box", "every book/item in red_box"),
    # a place named by id must be in the goal
    ("the milk goes in yellow_box", "milk in yellow_box", "milk in red_box"),
    # where things go to boxes and drawers both, each place must be spoken of
    ("put the cubes into the top drawer", "every cube in drawer_high",
     "red_cube1 in drawer_high\n{blue_cube1, yellow_cube1} in yellow_box"),
    # small typos (neighbouring letters swapped) still count as the word
    ("put the bleu cube into the red box", "blue_cube1 in red_box", "red_cube1 in red_box"),
    ("put the red mug into the top drawer and clsoe it", "red_mug1 in drawer_high\ndrawer_high closed",
     "red_mug1 in drawer_high"),
])
def test_right_answers_pass_and_wrong_ones_are_caught(scene, instruction: str, right: str, wrong: str) -> None:  # type: ignore[no-untyped-def]
    assert _check(instruction, right, scene) == ()
    assert _check(instruction, wrong, scene), wrong


def test_exclusions_may_be_answered_by_names_and_rhetorical_negation_is_no_exclusion(scene) -> None:  # type: ignore[no-untyped-def]
    assert _check("move all cubes other than the yellow one into the blue box", "{red_cube1, blue_cube1} in blue_box",
                  scene) == ()
    # "why don't you" is a request, not an exclusion of the red mug
    assert _check("why don't you put the red mug in the yellow box?", "red_mug1 in yellow_box", scene) == ()
    assert _check("pull out the middle drawer", "drawer_middle open", scene) == ()
    assert _check("put the red cube into the open drawer", "red_cube1 in drawer_low", scene) == ()  # an adjective


@pytest.mark.parametrize(("instruction", "goal"), [
    ("put two of the cubes into the red box", "{red_cube1, blue_cube1} in red_box"),  # a number
    ("put some cubes into the red box", "red_cube1 in red_box"),  # a vague quantity
    ("put the cubes that are red into the blue box", "red_cube1 in blue_box"),  # restricted after the noun
    ("see the cubes? put the red ones into the blue box", "red_cube1 in blue_box"),  # "ones" takes the kind up
    ("put the red cubes and mugs into the blue box", "{red_cube1, red_mug1} in blue_box"),  # are the mugs red?
    ("put the cubes into the box of their colour", "red_cube1 in red_box"),  # no box of theirs: they stay
    ("put all cubes except the red one into the blue box", "{blue_cube1, yellow_cube1} in blue_box"),
    ("put the cubes apart from the red ones in the blue box", "every cube except red in blue_box"),  # no placement
    ("put the red cube in any drawer but the top one", "red_cube1 in one of {drawer_low, drawer_middle}"),
    # a box named only by its colour and a noun the lexicon does not know
    ("put the red cube in the top drawer and the blue cube in the blue tub",
     "red_cube1 in drawer_high\nblue_cube1 in blue_box"),
])
def test_plurals_and_places_are_not_overread(scene, instruction: str, goal: str) -> None:  # type: ignore[no-untyped-def]
    assert _check(instruction, goal, scene) == ()


@pytest.mark.parametrize(("instruction", "partial"), [
    ("put every red cube into the blue box", True),
    ("put each red cube into the blue box", True),
    ("put all of the red cubes into the blue box", True),
    ("put every last one of the red cubes into the blue box", True),
    ("put one of the red cubes into the blue box", False),
    ("put a red cube into the blue box", False),
])
def test_every_and_all_of_mean_all_of_them_a_partitive_does_not(instruction: str, partial: bool) -> None:
    g = load_gsr_tasks(sample_configs_path())[0].graph  # six red cubes, a blue box
    assert _check(instruction, "every red cube in blue_box", g) == ()
    assert bool(_check(instruction, "red_cube1 in blue_box", g)) is partial


def test_words_inside_an_asset_phrase_are_not_kind_words() -> None:
    graph = load_gsr_tasks(sample_configs_path())[2].graph  # chocolate_pudding, plate, mugs
    assert _check("put the pudding cup on the plate", "chocolate_pudding on plate", graph) == ()
    assert _check("put the cup on the plate", "chocolate_pudding on plate", graph)


def test_the_generators_own_answers_pass() -> None:
    """The check must not second-guess right answers: the goal_spec generator's answers (every family and
    construction, renamed scenes included) pass it nearly always."""
    items = list(samples(300, 11))
    flagged = [s for s in items if unaccounted(s.instruction, s.goal, s.graph)]
    assert len(flagged) <= 0.03 * len(items), [(s.instruction, s.text) for s in flagged[:5]]


def test_benchmark_goals_pass_on_their_own_instructions() -> None:
    for t in load_gsr_tasks(sample_configs_path()):
        assert unaccounted(t.instruction, t.goal, t.graph) == (), t.instruction


def test_typo_mending_leaves_real_words_alone() -> None:
    from robosr.agents.goalparse.reading import _spelled

    assert [_spelled(w) for w in ("whtie", "yelolw", "excpet", "cbues")] == ["white", "yellow", "except", "cubes"]
    assert [_spelled(w) for w in ("place", "that", "then", "apiece", "red")] == ["place", "that", "then", "apiece",
                                                                              "red"]
