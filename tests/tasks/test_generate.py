"""Procedural GSR suites: determinism, validity, solvability, judge agreement, YAML round trip, CLI."""

from __future__ import annotations

import pytest

from robosr.errors import ConfigError
from robosr.planning.search import plan
from robosr.schema.validate import validate
from robosr.tasks.generate import ALL_CELLS, MAX_PLAN, generate_tasks
from robosr.tasks.gsr.configs import cell_of, load_gsr_tasks, number_range
from robosr.tasks.gsr.judge import read_instruction
from robosr.tasks.gsr.writer import write_gsr_yaml
from robosr.tasks.paraphrase import paraphrase, paraphrase_map
from robosr.tasks.task import task_from_json, task_to_json
from robosr.world.goal_io import goal_to_json
from robosr.world.goals import ground
from robosr.world.model import World


@pytest.fixture(scope="module")
def tasks():
    return generate_tasks(4, seed=11)


def test_deterministic_and_independent_of_per_cell(tasks):
    again = generate_tasks(4, seed=11)
    assert [task_to_json(t) for t in tasks] == [task_to_json(t) for t in again]
    fewer = generate_tasks(2, seed=11, cells=[("GCG", "complex")])
    same = [t for t in tasks if t.cell == "GCG/complex"][:2]
    assert [task_to_json(t)["graph"] for t in fewer] == [task_to_json(t)["graph"] for t in same]
    other = generate_tasks(4, seed=12)
    assert [task_to_json(t)["graph"] for t in other] != [task_to_json(t)["graph"] for t in tasks]


def test_every_task_valid_solvable_and_judge_readable(tasks):
    assert {(t.suite, t.level) for t in tasks} == set(ALL_CELLS)
    for t in tasks:
        assert validate(t.graph).ok, t.id
        assert 10 <= len(t.graph) <= 17, (t.id, len(t.graph))
        assert len(t.phrasings) >= 3 and t.phrasings[0] == t.instruction
        assert len(set(t.phrasings)) == len(t.phrasings)
        assert read_instruction(t.instruction, t.graph) == t.judge
        world = World(t.graph)
        result = plan(world, ground(t.goal, world))
        assert result.solved and 1 <= result.length <= MAX_PLAN, t.id
        assert cell_of(t.number) == (t.suite, t.level)
        assert task_from_json(task_to_json(t)) == t


def test_cell_contents_follow_the_paper(tasks):
    by = {}
    for t in tasks:
        by.setdefault(t.cell, []).append(t)
    assert all(any(n.category == "lid_box" and n.state == "closed" for n in t.graph.nodes) for t in by["SAS/simple"])
    assert all(any(e.relation == "on" and t.graph.node(e.object).category == "box" for e in t.graph.edges)
               for t in by["SAS/general"])
    for t in by["SAS/complex"]:
        target = t.judge.target
        world = World(t.graph)
        assert world.drawer_blocker(world.initial, world.index[target]) >= 0  # blocked by an open drawer above
    assert {t.judge.kind.value for t in by["GCG/simple"]} == {"colour_box"}
    assert {t.judge.kind.value for t in by["GCG/general"]} == {"distinct_drawer"}
    assert {t.judge.kind.value for t in by["GCG/complex"]} == {"colour_per_drawer"}
    assert any(n.id in ("porcelain_mug", "white_yellow_mug", "red_coffee_mug", "milk", "ketchup", "plate",
                        "chocolate_pudding", "orange_juice") for t in by["SOD/complex"] for n in t.graph.nodes)


def test_numbering_inside_and_beyond_the_ranges():
    small = generate_tasks(2, seed=0, cells=[("SOD", "simple"), ("GCG", "complex")])
    assert [t.number for t in small] == [1, 2, 151, 152]
    big = generate_tasks(16, seed=0, cells=[("SOD", "simple"), ("SOD", "complex")])
    assert [t.number for t in big[:16]] == list(range(181, 197))  # SOD simple has only 15 numbers
    lo, _ = number_range("SOD", "complex")
    assert [t.number for t in big[16:]] == list(range(lo, lo + 16))
    assert all(t.suite == "SOD" and t.level == "simple" for t in big[:16])
    with pytest.raises(ConfigError):
        generate_tasks(1, seed=0, cells=[("SOD", "hard")])


def test_yaml_round_trip(tasks, tmp_path):
    path = tmp_path / "saved_configs.yaml"
    assert write_gsr_yaml(tasks, path) == len(tasks)
    back = {t.number: t for t in load_gsr_tasks(path)}
    for t in tasks:
        b = back[t.number]
        assert b.graph == t.graph and b.instruction == t.instruction and b.judge == t.judge
        assert goal_to_json(b.goal) == goal_to_json(t.goal)
    text = path.read_text(encoding="utf-8")
    assert "配置_" in text and "isOpen" in text and "colorIndex" in text


def test_writer_synthesises_poses_for_tasks_without_geometry(tmp_path):
    from dataclasses import replace

    from robosr.schema.wire import from_wire, to_wire
    from robosr.tasks.gsr.configs import sample_configs_path

    bare = [replace(t, graph=from_wire(*to_wire(t.graph))) for t in load_gsr_tasks(sample_configs_path())]
    path = tmp_path / "again.yaml"
    write_gsr_yaml(bare, path)
    back = load_gsr_tasks(path)
    assert [to_wire(b.graph) for b in back] == [to_wire(t.graph) for t in bare]
    for b in back:  # every object got a pose; stacked boxes sit higher than what they stand on
        for e in b.graph.edges:
            node, under = b.graph.node(e.subject), b.graph.get(e.object)
            if e.relation == "on" and node.category == "box" and under is not None and under.category == "box":
                assert node.geometry.pose.position[1] > under.geometry.pose.position[1]


def test_paraphrases_are_deterministic_and_differ_from_the_phrasings(tasks):
    from robosr.errors import InstructionError

    m = paraphrase_map(tasks, seed=1)
    assert m == paraphrase_map(tasks, seed=1) and set(m) == {t.number for t in tasks}
    b = paraphrase_map(tasks, seed=1, style="b")
    assert set(b.values()).isdisjoint(m.values())
    for t in tasks:
        assert paraphrase(t, 1) not in t.phrasings
    with pytest.raises(InstructionError):
        paraphrase(tasks[0], 1, style="z")


def test_config_fields_and_numbers_beyond_180():
    from robosr.tasks.gsr.writer import config_from_task

    t = generate_tasks(16, seed=3, cells=[("SAS", "simple")])[-1]
    cfg = config_from_task(t)
    assert cfg["number"] == 196 and cfg["name"] == "配置_196"
    assert cfg["suite"] == "SAS" and cfg["level"] == "simple"
    lid = cfg["boxes_with_lid"][0]
    assert lid["isOpen"] is False and lid["colorIndex"] in range(3) and lid["color"].startswith("#")
    inside = generate_tasks(1, seed=3, cells=[("SAS", "simple")])[0]
    assert "suite" not in config_from_task(inside)


def test_cli_generate(tmp_path):
    from typer.testing import CliRunner

    from robosr.cli.main import app

    out = tmp_path / "gen.yaml"
    res = CliRunner().invoke(app, ["gsr", "generate", "--per-cell", "1", "--seed", "5", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert len(load_gsr_tasks(out)) == 9
