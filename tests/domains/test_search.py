"""A* over domain worlds is optimal: it agrees with BFS on random small household scenes and goals,
and the schema-derived heuristic never exceeds the true distance."""

from __future__ import annotations

import random
from functools import cache

from hypothesis import given, settings
from hypothesis import strategies as st

from robosr.domains import Domain, DomainWorld, ground_goal, load_domain, parse_goal_text
from robosr.domains.goals import effect_bounds, heuristic
from robosr.domains.search import bfs, plan
from robosr.domains.tasks import scene_from_document
from robosr.planning.search import PlanStatus


@cache
def household() -> Domain:
    return load_domain("household")


def random_task(rng: random.Random) -> tuple[DomainWorld, str]:
    small = rng.sample(["red_cube", "blue_cube", "cup1", "plate1", "green_block"], rng.randint(2, 3) if rng.random() < 0.3 else 2)
    holders = ["table", "shelf", rng.choice(["lid_box", "basket"]), "placemat"]
    objects = [{"id": "table", "category": "table"}, {"id": "shelf", "category": "shelf"},
               {"id": "placemat", "category": "placemat"}]
    cat = {"red_cube": "cube", "blue_cube": "cube", "cup1": "cup", "plate1": "plate", "green_block": "block",
           "lid_box": "lid_box", "basket": "basket"}
    objects.append({"id": holders[2], "category": cat[holders[2]],
                    **({"state": rng.choice(["open", "closed"])} if holders[2] == "lid_box" else {})})
    relations = [[holders[2], "on", "table"]]
    for o in small:
        objects.append({"id": o, "category": cat[o]})
        where = rng.choice(holders[:3])
        relations.append([o, "in" if where == holders[2] else "on", where])
    graph = scene_from_document({"objects": objects, "relations": relations}, household(), "random")
    w = DomainWorld(household(), graph)
    parts = []
    for _ in range(rng.randint(1, 3)):
        kind = rng.random()
        a, b = rng.sample(small, 2)
        if kind < 0.3:
            parts.append(f"on({a}, {rng.choice(['shelf', 'table', b])})")
        elif kind < 0.5:
            parts.append(f"in({a}, {holders[2]})")
        elif kind < 0.7:
            parts.append(f"adjacent({a}, {b})")
        elif kind < 0.8 and holders[2] == "lid_box":
            parts.append(rng.choice(["open(lid_box)", "!open(lid_box)"]))
        else:
            parts.append(f"seq(on, placemat: {a} < {b})")
    return w, " & ".join(parts)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10**6))
def test_astar_matches_bfs(seed: int) -> None:
    w, text = random_task(random.Random(seed))
    goal = ground_goal(text, w)
    truth = bfs(w, goal, max_states=4_000)
    if truth.status is PlanStatus.LIMIT:
        return
    got = plan(w, goal)
    assert got.status is truth.status, text
    assert got.length == truth.length, (text, got.texts, truth.texts)
    if truth.solved:
        assert heuristic(goal, w, w.initial, effect_bounds(w.domain)) <= truth.length
        # the heuristic is admissible along the optimal path too
        s = w.initial
        for k, a in enumerate(truth.actions):
            s = w.apply(s, a).state
            assert heuristic(goal, w, s, effect_bounds(w.domain)) <= truth.length - k - 1


def test_goal_text_and_json_forms_agree() -> None:
    w, _ = random_task(random.Random(3))
    names = [n for n in w.names if n not in ("table", "shelf", "placemat")]
    a, b = names[-2], names[-1]
    text = f"on({a}, shelf) & !adjacent({a}, {b}) & seq(on, placemat: {a} < {b})"
    doc = {"all": [["on", a, "shelf"], {"not": ["adjacent", a, b]},
                   {"sequence": {"rel": "on", "target": "placemat", "order": [[a], [b]]}}]}
    assert parse_goal_text(text) == {"all": [["on", a, "shelf"], {"not": ["adjacent", a, b]},
                                              {"sequence": {"rel": "on", "target": "placemat", "order": [[a], [b]]}}]}
    assert ground_goal(text, w) == ground_goal(doc, w)
    assert ground_goal(f"adjacent({a}, {b})", w) == ground_goal(f"adjacent({b}, {a})", w)  # symmetric


def test_ordering_is_a_sequence_constraint() -> None:
    w, _ = random_task(random.Random(5))
    small = [n for n in w.names if n not in ("table", "shelf", "placemat", "lid_box", "basket")]
    a, b = small[0], small[1]
    goal = ground_goal(f"seq(on, placemat: {a} < {b})", w)
    from robosr.domains import DAction

    s = w.initial
    for x in (b, a):  # wrong order: b first
        out = w.apply(s, DAction("place_on", (x, "placemat")))
        s = out.state if out.ok else s
    if ("on", a, "placemat") in s.facts and ("on", b, "placemat") in s.facts:
        assert not goal.satisfied(w, s)
        ev = goal.evaluate(w, s)
        assert [c.met for c in ev] == [False]
    best = plan(w, goal)
    assert best.solved and best.texts[-2:] == (f"put {a} on placemat", f"put {b} on placemat")
