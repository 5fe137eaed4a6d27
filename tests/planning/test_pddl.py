"""PDDL export and the unified-planning + Fast Downward baseline against robosr's world model and A*."""

from __future__ import annotations

import importlib.util
import random
from pathlib import Path

import pytest

from robosr.errors import BackendError, PlanningError
from robosr.planning.pddl import DOMAIN, PddlTask, export_pddl, parse_pddl_plan
from robosr.planning.search import PlanStatus, plan
from robosr.schema.graph import SceneGraph
from robosr.schema.wire import from_wire
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.world.commands import Command
from robosr.world.goals import AnyOf, Condition, Goal, GroundGoal, HasState, Located, NotLocated, Selector, ground
from robosr.world.model import World
from tests.corpus import CORPUS, replay
from tests.scenes import random_scene

HAVE_FD = all(importlib.util.find_spec(m) is not None for m in ("unified_planning", "up_fast_downward"))
needs_fd = pytest.mark.skipif(not HAVE_FD, reason="needs unified-planning + up-fast-downward (robosr[planning])")

GSR_TASKS = {t.number: t for t in load_gsr_tasks(sample_configs_path())}


def _check_baseline(world: World, goal_g: GroundGoal, label: str) -> None:
    """FD's plan replays validly in robosr, reaches the goal and is as short as robosr's A* plan."""
    from robosr.planning.classical import ClassicalStatus, solve_classical

    astar = plan(world, goal_g)
    assert astar.status is PlanStatus.SOLVED, label
    fd = solve_classical(world, goal_g, name=label)
    assert fd.status is ClassicalStatus.SOLVED and fd.optimal, (label, fd.status)
    run = replay(world, fd.texts)
    assert run.ok, (label, fd.texts, [o.message for o in run.outcomes if not o.ok])
    assert all(o.note is None for o in run.outcomes), (label, "plan relies on a capacity overflow")
    assert goal_g.satisfied(run.final), (label, fd.texts)
    assert fd.length == astar.length, (label, fd.texts, astar.texts)


# -- the baseline on real tasks -----------------------------------------------------------------------
@pytest.mark.planning
@needs_fd
@pytest.mark.parametrize("number", sorted(GSR_TASKS))
def test_fast_downward_matches_astar_on_gsr_samples(number: int) -> None:
    task = GSR_TASKS[number]
    world = World(task.graph)
    _check_baseline(world, ground(task.goal, world), f"gsr-{number}")


@pytest.mark.planning
@needs_fd
@pytest.mark.parametrize("name", sorted(CORPUS))
def test_fast_downward_matches_astar_on_corpus(name: str) -> None:
    task = CORPUS[name]
    world = task.world()
    _check_baseline(world, task.ground_goal(world), name)


def _random_goal(rng: random.Random, graph: SceneGraph) -> Goal:
    """A random goal mixing every condition form the exporter encodes."""
    places = [n.id for n in graph.nodes if n.category in ("box", "lid_box", "drawer", "item", "book")]
    small = [n.id for n in graph.nodes if n.category in ("cube", "mug", "item", "book")]
    openables = [n.id for n in graph.nodes if n.affordances.openable]

    def located() -> Located:
        subject = Selector(names=tuple(rng.sample(small, min(len(small), rng.randint(1, 2)))))
        targets = tuple(rng.sample(places, min(len(places), rng.randint(1, 2))))
        return Located(subject, rng.choice(("in", "in", "on", "at")), targets if len(targets) > 1 else targets[0])

    conds: list[Condition] = [located()]
    if rng.random() < 0.3:
        conds.append(AnyOf((Goal((located(),)), Goal((located(),)))))
    if rng.random() < 0.3:
        conds.append(NotLocated(rng.choice(small), "at", rng.choice(places)))
    if openables and rng.random() < 0.4:
        conds.append(HasState(rng.choice(openables), rng.choice(("open", "closed"))))
    return Goal(tuple(conds))


@pytest.mark.slow
@pytest.mark.planning
@needs_fd
def test_fast_downward_matches_astar_on_random_scenes_and_goals() -> None:
    rng = random.Random(7)
    checked = 0
    for k in range(80):
        graph = random_scene(rng)
        categories = {n.category for n in graph.nodes}
        if not categories & {"cube", "mug", "item", "book"} or not categories & {"box", "lid_box", "drawer"}:
            continue
        world = World(graph)
        goal = ground(_random_goal(rng, graph), world)
        if plan(world, goal, max_expansions=20_000).status is not PlanStatus.SOLVED:
            continue
        try:
            export_pddl(world, goal)
        except PlanningError:
            continue
        _check_baseline(world, goal, f"random-{k}")
        checked += 1
    assert checked >= 25


@pytest.mark.slow
@pytest.mark.planning
@needs_fd
def test_fast_downward_matches_astar_on_generated_tasks() -> None:
    generate = pytest.importorskip("robosr.tasks.generate")
    for task in generate.generate_tasks(1, seed=3):
        world = World(task.graph)
        _check_baseline(world, ground(task.goal, world), task.id)


@pytest.mark.planning
@needs_fd
def test_objects_in_hand_or_fallen_off_are_planned_from() -> None:
    graph = from_wire(["table", "red_box", "blue_lid_box(closed)", "red_cube1", "blue_cube1", "milk"],
                      ["red_box(on)table", "blue_lid_box(on)table", "red_cube1(in)hand", "blue_cube1(out)table",
                       "milk(on)blue_lid_box"])
    goal = Goal((Located(Selector(names=("red_cube1", "blue_cube1")), "in", "blue_lid_box"),
                 HasState("blue_lid_box", "closed"), Located("milk", "on", "red_box")))
    pt = export_pddl(graph, goal)
    assert "(loose red_cube1)" in pt.problem and "(loose blue_cube1)" in pt.problem
    world = World(graph)
    _check_baseline(world, ground(goal, world), "loose")


# -- PDDL text -----------------------------------------------------------------------------------------------
@pytest.mark.planning
@needs_fd
def test_exported_text_parses_with_unified_planning() -> None:
    from robosr.planning.classical import read_pddl

    task = GSR_TASKS[180]
    pt = export_pddl(task.graph, task.goal, name="gsr 180")
    problem = read_pddl(pt)
    assert {a.name for a in problem.actions} >= {"move-in-from-in", "move-table-from-on", "open-drawer",
                                                  "close-object"}
    assert len(problem.all_objects) == len(pt.object_names) + 8  # one cabinet: 2**3 drawer configurations
    assert "DISJUNCTIVE_CONDITIONS" in problem.kind.features  # the assignment's options


def test_domain_is_shared_and_problem_names_every_object() -> None:
    task = GSR_TASKS[141]
    world = World(task.graph)
    pt = export_pddl(world, ground(task.goal, world), name="t141")
    assert pt.domain == DOMAIN
    assert "(define (problem t141)" in pt.problem
    # every node except the table is an object; drawer ids lose their '/' but map back
    assert set(pt.object_names.values()) == set(world.names) - {"table"}
    assert pt.pddl_names["short_cabinet/drawer_low"] == "short_cabinet__drawer_low"
    assert "(open short_cabinet__drawer_low)" in pt.problem  # drawer_low starts open
    assert "(on yellow_box red_box)" in pt.problem and "(clear red_box)" not in pt.problem
    assert "(in milk blue_box)" in pt.problem


def test_write_puts_domain_and_problem_files(tmp_path: Path) -> None:
    pt = export_pddl(GSR_TASKS[1].graph, GSR_TASKS[1].goal, name="gsr-1")
    domain, problem = pt.write(tmp_path / "pddl", stem="gsr-1")
    assert domain.read_text() == pt.domain and problem.read_text() == pt.problem
    assert problem.name == "gsr-1.pddl"


def test_graph_and_world_forms_export_the_same_text() -> None:
    task = GSR_TASKS[131]
    world = World(task.graph)
    assert export_pddl(task.graph, task.goal) == export_pddl(world, ground(task.goal, world))


def test_goal_forms_become_pddl_formulas() -> None:
    graph = CORPUS["colour_boxes"].graph()
    goal = Goal((AnyOf((Goal((Located("red_cube1", "in", "red_box"),)), Goal((Located("red_cube1", "at", "blue_box"),)))),
                 NotLocated("blue_cube1", "on", "red_box"), Located("red_mug1", "on", "table")))
    text = export_pddl(graph, goal).problem
    goal_text = text[text.index("(:goal"):]
    assert "(or (in red_cube1 red_box) (or (on red_cube1 blue_box) (in red_cube1 blue_box)))" in goal_text
    assert "(not (on blue_cube1 red_box))" in goal_text
    assert "(on-table red_mug1)" in goal_text


def test_ground_goal_from_another_world_is_refused() -> None:
    task = GSR_TASKS[1]
    with pytest.raises(PlanningError, match="different World"):
        export_pddl(World(task.graph), ground(task.goal, World(task.graph)))


# -- what the PDDL model omits is refused -----------------------------------------------------------------
def test_goal_that_could_overflow_a_container_is_refused() -> None:
    task = GSR_TASKS[59]  # has a plate (capacity 1) and two white cubes
    goal = Goal((Located(Selector(names=("white_cube1", "white_cube2")), "in", "plate"),))
    with pytest.raises(PlanningError, match=r"'plate' holds at most 1 objects but 2 could be in it"):
        export_pddl(task.graph, goal)
    # one cube fits: exported
    export_pddl(task.graph, Goal((Located("white_cube1", "in", "plate"),)))


def test_capacity_counts_what_is_already_inside() -> None:
    cubes = [f"red_cube{k}" for k in range(1, 8)]
    graph = from_wire(["table", "blue_box", *cubes, "milk"],
                      ["blue_box(on)table", *(f"{c}(in)blue_box" for c in cubes[:6]), "red_cube7(on)table",
                       "milk(on)table"])
    export_pddl(graph, Goal((Located("red_cube7", "in", "blue_box"),)))  # 7th object: fits
    with pytest.raises(PlanningError, match="'blue_box' holds at most 7"):
        export_pddl(graph, Goal((Located(Selector(names=("red_cube7", "milk")), "in", "blue_box"),)))


def test_two_objects_on_one_node_are_refused() -> None:
    graph = from_wire(["table", "red_box", "red_cube1", "blue_cube1"],
                      ["red_box(on)table", "red_cube1(on)red_box", "blue_cube1(on)red_box"])
    with pytest.raises(PlanningError, match=r"'red_box' starts with 2 objects on it"):
        export_pddl(graph, Goal((Located("red_cube1", "on", "table"),)))


def test_move_into_own_contents_is_refused() -> None:
    graph = CORPUS["into_own_contents"].graph()  # milk is in red_box
    with pytest.raises(PlanningError, match=r"'milk' could end up inside 'red_box'"):
        export_pddl(graph, Goal((Located("red_box", "on", "milk"),)))


# -- plans back to commands ---------------------------------------------------------------------------------
def _t141() -> PddlTask:
    task = GSR_TASKS[141]
    return export_pddl(task.graph, task.goal)


def test_parse_fast_downward_plan_file_and_up_forms() -> None:
    pt = _t141()
    sas_plan = ["(move-table-from-on yellow_box red_box)", "(open-drawer short_cabinet__drawer_middle cfg0_1 cfg0_3)",
                "(move-in-from-in popcorn red_box short_cabinet__drawer_middle)", "; cost = 3 (unit cost)"]
    cmds = parse_pddl_plan(pt, sas_plan)
    assert parse_pddl_plan(pt, "\n".join(sas_plan) + "\n") == cmds  # a whole plan file
    assert [str(c) for c in cmds] == ["move yellow_box to table", "open short_cabinet/drawer_middle",
                                      "move popcorn in short_cabinet/drawer_middle"]
    up_form = ["move-table-from-on(yellow_box, red_box)", "close-drawer(short_cabinet__drawer_low, cfg0_1, cfg0_0)"]
    assert parse_pddl_plan(pt, up_form) == (Command.move("yellow_box", "table", "on"),
                                            Command.close("short_cabinet/drawer_low"))
    assert parse_pddl_plan(pt, [("move-on-from-table", ["blue_mug1", "red_box"])]) == (
        Command.move("blue_mug1", "red_box", "on"),)


@pytest.mark.parametrize(("step", "message"), [
    ("(fly milk red_box)", "unknown action 'fly'"),
    ("(move-in-from-table milk)", "has 1 arguments; expected 2"),
    ("(move-in-from-table milk green_box)", "names 'green_box', which is not an object"),
    ("(open-drawer short_cabinet__drawer_low)", "has 1 arguments; expected 3"),
    ("(!!)", "cannot read plan step"),
])
def test_plan_mapping_errors_name_the_step(step: str, message: str) -> None:
    with pytest.raises(PlanningError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse_pddl_plan(_t141(), [step])


@pytest.mark.planning
@needs_fd
def test_unknown_engine_is_a_backend_error() -> None:
    from robosr.planning.classical import solve_pddl

    with pytest.raises(BackendError, match="'no-such-planner' is not installed"):
        solve_pddl(_t141(), engine="no-such-planner")


@pytest.mark.planning
@needs_fd
def test_impossible_goal_is_unsolvable_for_both_planners() -> None:
    from robosr.planning.classical import ClassicalStatus, solve_classical

    graph = CORPUS["colour_boxes"].graph()
    goal = Goal((Located("red_cube1", "in", "red_mug1"),))  # rule 6: nothing goes into a mug
    world = World(graph)
    assert plan(world, ground(goal, world)).status is PlanStatus.UNSOLVABLE
    result = solve_classical(graph, goal)
    assert result.status is ClassicalStatus.UNSOLVABLE and result.commands == ()


@pytest.mark.planning
@needs_fd
def test_translator_output_stays_out_of_the_working_directory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """FD's driver writes output.sas into the cwd; parallel runs there used to read each other's task."""
    from robosr.planning.classical import solve_pddl

    monkeypatch.chdir(tmp_path)
    other = tmp_path / "output.sas"
    other.write_text("another run's translator output\n")
    result = solve_pddl(export_pddl(CORPUS["colour_boxes"].graph(), CORPUS["colour_boxes"].goal))
    assert result.solved and result.length == 3
    assert other.read_text() == "another run's translator output\n"
