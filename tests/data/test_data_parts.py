"""Units of the data engine: families, augmentation, noise, answer formats, CLI."""

from __future__ import annotations

import random
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosr.data.augment import AugmentConfig, corrupt, random_view
from robosr.data.decompose import goal_facts
from robosr.data.families import FAMILIES
from robosr.data.records import TaskType
from robosr.data.scenes import random_scene
from robosr.planning.search import plan
from robosr.prompts import data as P
from robosr.schema.graph import Edge
from robosr.schema.wire import from_wire
from robosr.world.goals import evaluate, ground
from robosr.world.model import World, apply_command


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from(sorted(FAMILIES)))
def test_family_goals_are_open_and_solvable(seed: int, family: str) -> None:
    rng = random.Random(seed)
    for _ in range(10):
        g = random_scene(rng)
        task = FAMILIES[family](g, rng, 4)
        if task is None:
            continue
        assert task.family == family and task.instructions
        w = World(g)
        res = plan(w, ground(task.goal, w), max_expansions=4000)
        if res.solved and res.length:
            assert not evaluate(task.goal, g).satisfied
            final = w.to_graph(w.initial)
            for a in res.texts:
                out = apply_command(final, a)
                assert out.ok, (a, out.message)
                final = out.graph
            assert evaluate(task.goal, final).satisfied
        return


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000))
def test_views_rename_consistently_and_keep_the_rules(seed: int) -> None:
    rng = random.Random(seed)
    g = random_scene(rng)
    cfg = AugmentConfig(renumber_rate=1.0, recolour_rate=1.0, shuffle_rate=1.0, distractor_rate=1.0)
    v = random_view(g, rng, cfg, allow_recolour=True)
    vg = v.graph(g)
    assert len(set(vg.ids)) == len(vg.ids) == len(g.ids) + len(v.distractors)
    for n in g.nodes:
        new = vg.node(v.name(n.id))
        assert new.category == n.category and new.state == n.state
        if "recolour" not in " ".join(v.ops):
            assert new.colours == n.colours
    # every command the world model accepts in g is accepted (renamed) in the view
    w, wv = World(g), World(vg)
    cmds = [f"move {x.id} in {y.id}" for x in g.nodes for y in g.nodes if x.id != y.id][:60]
    for c in cmds:
        assert apply_command(g, c).ok == apply_command(vg, v.text(c)).ok, c
    assert wv.n == w.n + len(v.distractors)


def test_corrupt_damages_only_a_copy() -> None:
    g = from_wire(["table", "blue_box", "red_cube1", "red_cube2", "blue_lid_box(closed)"],
                  ["blue_box(on)table", "red_cube1(in)blue_box", "red_cube2(on)table", "blue_lid_box(on)table"])
    noisy, ops = corrupt(g, random.Random(1), 0.5)
    assert ops and noisy != g
    assert [str(e) for e in g.edges][1] == "red_cube1(in)blue_box"


def test_goal_answer_round_trips() -> None:
    rels = [Edge("b", "in", "box"), Edge("a", "on", "table")]
    text = P.goal_answer(rels, [("lid", "closed")], [Edge("c", "in", "box")])
    assert text.splitlines() == ["a on table", "b in box", "c not in box", "lid closed"]
    back = P.parse_goal_answer(text)
    assert sorted(back[0]) == sorted(rels) and back[1] == [("lid", "closed")] and back[2] == [Edge("c", "in", "box")]
    with pytest.raises(ValueError, match="unexpected 'beside'; expected one of"):
        P.parse_goal_answer("a beside b")  # the goal grammar's error: the token and what was expected
    with pytest.raises(ValueError, match="not 'X in"):
        P.parse_goal_answer("every cube in box")  # in the grammar, but not in the grounded subset


def test_reasoning_names_the_precondition() -> None:
    from robosr.data.decompose import RobosrTrace, reasoning_for
    from robosr.world.goals import Goal, Located

    g = from_wire(["table", "red_box", "blue_box", "red_cube1"],
                  ["red_box(on)table", "blue_box(on)red_box", "red_cube1(on)table"])
    goal = Goal((Located("red_cube1", "in", "red_box"),))
    w = World(g)
    res = plan(w, ground(goal, w))
    assert res.texts == ("move blue_box to table", "move red_cube1 in red_box")
    states = [w.initial]
    for a in res.actions:
        states.append(w.apply(states[-1], a).state)
    tr = RobosrTrace(w, states, list(res.actions))
    assert reasoning_for(tr, 0, goal) == "blue_box is on red_box, so red_box must be cleared first"
    assert "goal needs red_cube1 in red_box" in (reasoning_for(tr, 1, goal) or "")
    assert goal_facts(goal) == ([Edge("red_cube1", "in", "red_box")], [], [])


def test_cli_build_verify_stats_show(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from robosr.cli.main import app

    r = CliRunner()
    out = tmp_path / "ds"
    res = r.invoke(app, ["data", "build", "--preset", "smoke", "--samples", "120", "--out", str(out), "--jsonl"])
    assert res.exit_code == 0, res.output
    assert "120 samples" in res.output and (out / "jsonl").is_dir()
    res = r.invoke(app, ["data", "verify", str(out), "--workers", "2"])
    assert res.exit_code == 0 and "all samples verified" in res.output, res.output
    res = r.invoke(app, ["data", "stats", str(out)])
    assert res.exit_code == 0 and '"next_action": 42' in res.output, res.output
    res = r.invoke(app, ["data", "show", str(out), "--type", "forward", "--n", "2"])
    assert res.exit_code == 0 and res.output.count("[forward |") == 2


def test_custom_mix_and_bad_configs(tmp_path: Path) -> None:
    from dataclasses import replace

    from robosr.data.config import preset
    from robosr.errors import ConfigError

    cfg = replace(preset("smoke", samples=50), mix=(("forward", 1.0), ("inverse", 1.0)))
    assert cfg.targets() == {TaskType.FORWARD: 25, TaskType.INVERSE: 25}
    with pytest.raises(ConfigError, match="unknown task type"):
        replace(cfg, mix=(("juggling", 1.0),)).validate()
    with pytest.raises(ConfigError, match="split_ratios"):
        replace(cfg, split_ratios=(0.5, 0.5, 0.5)).validate()
    with pytest.raises(ConfigError, match="unknown preset"):
        preset("huge")
