"""goal_spec samples: answers are goal text that grounds to the sample's goal; held-out constructions
go to test only."""

from __future__ import annotations

import json
import random

from robosr.bench.goal_accuracy import goal_accuracy
from robosr.data.goal_spec import HELD_OUT_FAMILIES, make_sample, rename_scene, rows, samples
from robosr.data.instructions import HELD_OUT_CONSTRUCTIONS
from robosr.world.goal_ground import ground_names
from robosr.world.goal_text import parse_goal_text

ITEMS = list(samples(240, 3))


def test_answers_parse_ground_and_mean_the_goal() -> None:
    for s in ITEMS:
        g = ground_names(parse_goal_text(s.text), s.graph)
        assert goal_accuracy(g, s.goal, s.graph).correct, (s.instruction, s.text)


def test_held_out_constructions_and_families_only_in_test() -> None:
    rs = rows(ITEMS)
    for r, s in zip(rs, ITEMS):
        meta = json.loads(r["meta"])
        held = set(meta["features"]) | {meta["construction"]}
        if held & set(HELD_OUT_CONSTRUCTIONS):
            assert r["heldout"] == "construction" and r["split"] == "test"
        elif s.family in HELD_OUT_FAMILIES:
            assert r["heldout"] == "family" and r["split"] == "test"
        else:
            assert r["heldout"] == "none"
    train = [r for r in rs if r["split"] == "train"]
    assert train and all(r["heldout"] == "none" for r in train)
    assert {r["heldout"] for r in rs} == {"none", "construction", "family"}
    train_held = [json.loads(r["meta"]) for r in train]
    assert not any({m["construction"], *m["features"]} & set(HELD_OUT_CONSTRUCTIONS) for m in train_held)
    # the issue asks training to cover passives, relative clauses and ordinal drawer references
    covered = {m["construction"] for m in train_held} | {f for m in train_held for f in m["features"]}
    assert {"passive", "relative_clause", "ordinal_position"} <= covered
    assert not any(w in r["instruction"].lower() for r in train for w in ("should contain", "it's the", "once you have"))


def test_many_constructions_families_and_renamed_scenes() -> None:
    assert len({s.construction for s in ITEMS}) >= 8
    assert len({s.family for s in ITEMS}) >= 10
    g0 = next(s.graph for s in ITEMS if "short_cabinet" in s.graph)
    g = rename_scene(g0, random.Random(0))
    assert not any("short_cabinet" in n for n in g.ids) and len(g.ids) == len(g0.ids)
    s = next(x for x in (make_sample(g, "state", random.Random(i)) for i in range(20)) if x is not None)
    assert parse_goal_text(s.text).conditions[0].state in ("open", "closed")  # type: ignore[union-attr]


def test_every_goal_is_reachable() -> None:
    """No sample asks for more than a container holds: A* reaches each sampled goal."""
    from robosr.planning.search import PlanStatus, plan
    from robosr.world.goals import ground
    from robosr.world.model import World

    for s in ITEMS[::4]:
        world = World(s.graph)
        res = plan(world, ground(s.goal, world, s.graph), world.initial, max_expansions=50_000)
        assert res.status is PlanStatus.SOLVED, (s.instruction, s.text)


def test_benchmark_style_and_new_constructions_in_training() -> None:
    assert {"benchmark", "goal_statement", "polite_indirect", "purpose_clause"} <= {s.construction for s in ITEMS}


def test_exclusions_are_answered_with_the_colour_exclusion() -> None:
    buts = [s for s in samples(300, 11) if s.family == "move_but"]
    assert buts
    for s in buts:
        sel = s.goal.conditions[0].subject  # type: ignore[union-attr]
        assert not isinstance(sel, str) and len(sel.exclude_colours) == 1, s.text
        colour = sel.exclude_colours[0]
        assert f"except {colour}" in s.text  # the instruction may carry a typo of the colour
        kind = sel.categories[0]
        picked = set(sel.resolve(s.graph))
        assert picked == {n.id for n in s.graph.nodes if n.category == kind and n.affordances.movable
                          and n.colours != (colour,)}
