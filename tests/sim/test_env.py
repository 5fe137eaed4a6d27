"""PerceivedEnvironment: observations through render -> perceive -> belief; consistency on perceived graphs."""

from __future__ import annotations

import pytest

from robosr.bench.env import Environment, Outcome, StepOutcome
from robosr.perception.camera import overhead_camera
from robosr.schema.graph import SceneGraph
from robosr.schema.wire import to_wire
from robosr.sim.env import PerceivedEnvironment
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from robosr.tasks.task import Task
from robosr.world.consistency import DiscrepancyKind, check_consistency
from robosr.world.model import World, apply_command

CAMERA = overhead_camera(320, 240)


class Symbolic:
    """A minimal symbolic inner environment (the world model) with a perturbation hook."""

    profile = "robosr"

    def __init__(self) -> None:
        self.graph: SceneGraph | None = None

    def reset(self, task: Task) -> SceneGraph:
        self.graph = task.graph
        return self.graph

    def observe(self) -> SceneGraph:
        assert self.graph is not None
        return self.graph

    def step(self, command: str) -> StepOutcome:
        assert self.graph is not None
        out = apply_command(self.graph, command)
        if out.ok:
            self.graph = out.graph
        return StepOutcome(Outcome.EXECUTED if out.ok else Outcome.REFUSED, command, self.graph, out.reason,
                           out.message)

    def displace(self, command: str) -> None:
        assert self.graph is not None
        self.graph = apply_command(self.graph, command).graph

    def close(self) -> None:
        pass


def _task(number: int) -> Task:
    return next(t for t in load_gsr_tasks(sample_configs_path()) if t.number == number)


def test_perceived_environment_is_an_environment_and_sees_the_scene() -> None:
    env = PerceivedEnvironment(Symbolic(), camera=CAMERA)
    assert isinstance(env, Environment)
    task = _task(1)
    g = env.reset(task)
    assert set(to_wire(g)[1]) == set(to_wire(task.graph)[1])  # 10 objects on the table, all visible


def test_commands_are_grounded_by_place_and_outcomes_pass_through() -> None:
    inner = Symbolic()
    env = PerceivedEnvironment(inner, camera=CAMERA)
    g = env.reset(_task(1))
    red = sorted(n for n in g.ids if n.startswith("red_cube"))[0]
    out = env.step(f"move {red} in blue_box")
    assert out.status is Outcome.EXECUTED
    assert f"{red}(in)blue_box" in to_wire(out.graph)[1]
    true_name = env.ground(red)
    assert f"{true_name}(in)blue_box" in to_wire(inner.observe())[1]
    assert env.step("move purple_cube9 in blue_box").status is Outcome.REFUSED


def test_belief_keeps_what_a_closed_lid_hides_and_consistency_flags_perturbations() -> None:
    inner = Symbolic()
    env = PerceivedEnvironment(inner, camera=CAMERA)
    task = _task(61)
    env.reset(task)
    assert env.step("open blue_lid_box").status is Outcome.EXECUTED
    belief = env.step("move red_cube1 in blue_lid_box").graph
    cube = next(e.subject for e in belief.edges if e.object == "blue_lid_box" and e.relation == "in")
    hidden = env.step("close blue_lid_box").graph
    assert f"{cube}(in)blue_lid_box" in to_wire(hidden)[1]  # not visible any more, still believed there
    # a perturbation the agent did not command: something moved into the red box
    predicted_world = World(hidden)
    expected = predicted_world.initial
    mover = sorted(n for n in hidden.ids if n.startswith("yellow_mug"))[0]
    inner.displace(f"move {env.ground(mover)} in red_box")
    assert set(to_wire(env.observe())[1]) == set(to_wire(hidden)[1])  # seen once: not yet believed (confirm=2 outvotes one-off misperceptions)
    seen = env.observe()
    found = check_consistency(predicted_world, expected, seen)
    assert [(d.kind, d.obj) for d in found] == [(DiscrepancyKind.DISPLACED, mover)]


def test_open_world_start_does_not_know_hidden_objects() -> None:
    env = PerceivedEnvironment(Symbolic(), camera=CAMERA, initial="perceived")
    g = env.reset(_task(141))  # milk, popcorn and the book are inside covered, stacked boxes
    assert "milk" not in g and "short_cabinet" in g
    given = PerceivedEnvironment(Symbolic(), camera=CAMERA).reset(_task(141))
    assert "milk(in)blue_box" in to_wire(given)[1]


def test_moderate_noise_level_is_validated() -> None:
    from robosr.errors import ConfigError

    with pytest.raises(ConfigError, match="unknown noise level"):
        PerceivedEnvironment(Symbolic(), noise="extreme")


@pytest.mark.parametrize("profile", ["gsr", "robosr"])
def test_wraps_the_benchmark_symbolic_environment(profile: str) -> None:
    from robosr.bench.symbolic import SymbolicEnvironment

    inner = SymbolicEnvironment(profile)
    env = PerceivedEnvironment(inner, camera=CAMERA)
    assert env.profile == inner.profile
    env.reset(_task(18))
    out = env.step("move red_mug1 in blue_box")
    assert out.status is Outcome.EXECUTED
    assert "red_mug1(in)blue_box" in to_wire(inner.observe())[1]
    assert "red_mug1(in)blue_box" in to_wire(out.graph)[1]
