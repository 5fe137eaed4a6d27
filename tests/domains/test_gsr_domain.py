"""The shipped ``gsr`` domain file behaves exactly like the built-in ``gsr`` profile (GSR-bench's code).

Compared on every step: accepted or refused, the reason code, the message, the note and the
resulting scene graph — on the GSR conformance fixtures (the validator cases: valid flag and
reason against the benchmark's own message too; every effects case), the corpus plans and seeded
random walks over random GSR scenes.  All 12,960 validator cases run in the default suite (about
a second).
"""

from __future__ import annotations

import gzip
import json
import random
from functools import cache
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosr.domains import DAction, DomainWorld, DOutcome, DState, load_domain
from robosr.errors import CommandParseError
from robosr.schema.graph import SceneGraph
from robosr.schema.wire import from_wire, to_wire
from robosr.world import gsr
from robosr.world.model import Outcome, State, World
from tests.corpus import CORPUS
from tests.scenes import all_actions, random_scene
from tests.world.test_gsr_conformance import _expected_reason

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "gsr_conformance"


@cache
def domain():  # type: ignore[no-untyped-def]
    return load_domain("gsr")


@cache
def rows(name: str) -> tuple[dict[str, Any], ...]:
    with gzip.open(FIXTURES / f"{name}.jsonl.gz", "rt", encoding="utf-8") as f:
        return tuple(json.loads(line) for line in f)


def step_both(w: World, dw: DomainWorld, s: State, ds: DState, text: str) -> tuple[Outcome | None, DOutcome | None]:
    """Apply ``text`` in both worlds (each reading it its own way) and assert they agree."""
    try:
        cmd = gsr.parse_validator_command(text)
    except CommandParseError:
        with pytest.raises(CommandParseError):
            dw.resolve(text, ds)
        return None, None
    act = w.resolve(cmd, state=s)
    out = act if isinstance(act, Outcome) else w.apply(s, act)
    dact = dw.resolve(text, ds)
    dout = dw.apply(ds, dact) if isinstance(dact, DAction) else dact
    assert (out.ok, out.reason.value if out.reason else None, out.message,
            out.note.value if out.note else None) == (dout.ok, dout.reason, dout.message, dout.note), text
    if out.ok:
        assert w.to_graph(out.state) == dw.to_graph(dout.state), text
        assert dw.state_of(w.to_graph(out.state)) == dout.state, text
    return out, dout


@cache
def _worlds(nodes: tuple[str, ...], edges: tuple[str, ...]) -> tuple[World, DomainWorld, SceneGraph]:
    g = from_wire(list(nodes), list(edges))
    return World(g, "gsr"), DomainWorld(domain(), g), g


def _validator_case(r: dict[str, Any]) -> None:
    w, dw, _ = _worlds(tuple(r["nodes"]), tuple(r["edges"]))
    _, dout = step_both(w, dw, w.initial, dw.initial, r["command"])
    # and against the benchmark's own verdict: valid flag and the reason its message names
    want = None if r["gsr_valid"] else _expected_reason(r["gsr_reason"])
    if dout is None:
        assert not r["gsr_valid"] and want is None, r["command"]
    else:
        assert dout.ok == r["gsr_valid"], (r["command"], r["gsr_reason"], dout.message)
        assert dout.ok or dout.reason == want, (r["command"], r["gsr_reason"], dout.reason)


def test_validator_every_case_agrees() -> None:
    cases = rows("validator")
    assert len(cases) == 12960
    for r in cases:
        _validator_case(r)


def test_effects_every_case_agrees() -> None:
    cases = rows("effects")
    assert len(cases) == 1465
    for r in cases:
        w, dw, _ = _worlds(tuple(r["nodes"]), tuple(r["edges"]))
        _, dout = step_both(w, dw, w.initial, dw.initial, r["command"])
        assert dout is not None and dout.ok, r["command"]
        if r["kind"] == "moved":  # deterministic: the benchmark's own next graph
            assert to_wire(dw.to_graph(dout.state)) == (r["next_nodes"], r["next_edges"]), r["command"]
        elif r["kind"] == "noop":
            assert dout.note == "no_effect" and dout.state == dw.initial, r["command"]


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_corpus_plans_agree(name: str) -> None:
    task = CORPUS[name]
    g = task.graph()
    w, dw = World(g, "gsr"), DomainWorld(domain(), g)
    for commands in (task.plan, *(p.commands for p in task.invalid)):
        s, ds = w.initial, dw.initial
        for text in commands:
            out, dout = step_both(w, dw, s, ds, text)
            if out is None or dout is None or not out.ok:
                break
            s, ds = out.state, dout.state


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10**6))
def test_random_walks_agree(seed: int) -> None:
    rng = random.Random(seed)
    g = random_scene(rng, cabinet=seed % 2 == 0)
    w, dw = World(g, "gsr"), DomainWorld(domain(), g)
    acts = all_actions(w)
    s, ds = w.initial, dw.initial
    for _ in range(60):
        out, dout = step_both(w, dw, s, ds, w.text(rng.choice(acts)))
        if out is not None and dout is not None and out.ok:
            s, ds = out.state, dout.state
    assert dw.to_graph(ds) == w.to_graph(s)


@pytest.mark.parametrize("text", [
    "move red_cube1 in the red_box",  # `the` is a name: an unknown target
    "MOVE red_cube1 IN red_box now, please",  # case folded, trailing words ignored
    "action type 1: move red_cube1 in red_box",
    "Action: move red_cube1 in red_box",  # unparseable for the validator
    "`move red_cube1 in red_box`", "move red_cube1(open) in red_box", "move the red_cube1 in red_box",
    "open cube", "open floor", "move table to red_box", "move yellow_cube1 to table", "move milk on milk",
    "move red_cube1 on milk", "move red_box on milk", "move plate in red_box", "move red_cube1 in plate",
])
def test_validator_reading_and_quirks(text: str) -> None:
    from tests.world.test_gsr_conformance import BOXES

    g = from_wire(*BOXES)
    w, dw = World(g, "gsr"), DomainWorld(domain(), g)
    step_both(w, dw, w.initial, dw.initial, text)


def test_texts_read_back_and_profile() -> None:
    g = CORPUS[sorted(CORPUS)[0]].graph()
    dw = DomainWorld(domain(), g)
    assert dw.profile == "domain:gsr"
    for a in dw.ground_actions():
        act = dw.resolve(dw.text(a))
        assert isinstance(act, DAction | DOutcome)


def test_full_box_from_the_table_keeps_spatial_relations() -> None:
    """A full box (7) sends the object to the table; one already there keeps its relations (nothing moved)."""
    nodes = ["table", "red_box", "milk", *(f"blue_cube{i}" for i in range(1, 8)), "red_cube1"]
    edges = ["red_box(on)table", "milk(on)table", *(f"blue_cube{i}(in)red_box" for i in range(1, 8)),
             "red_cube1(on)table", "red_cube1(adjacent)milk"]
    g = from_wire(nodes, edges)
    w, dw = World(g, "gsr"), DomainWorld(domain(), g)
    _, dout = step_both(w, dw, w.initial, dw.initial, "move red_cube1 in red_box")
    assert dout is not None and dout.ok and "red_cube1(adjacent)milk" in to_wire(dw.to_graph(dout.state))[1]


def test_environment_outcomes_follow_the_notes() -> None:
    """Silent refusals are ``no_effect``, unsupported drops ``timeout`` (as SymbolicEnvironment under gsr);
    refusals carry the domain's typed reason."""
    from robosr.bench.env import DomainReason
    from robosr.bench.env import Outcome as Env
    from robosr.domains import DomainTask
    from robosr.domains.env import DomainEnvironment
    from tests.world.test_gsr_conformance import BOXES

    task = DomainTask("boxes", "", from_wire(*BOXES), "on(milk, table)")
    env = DomainEnvironment(domain())
    cases = [("move red_cube1 in milk", Env.NO_EFFECT, None), ("move red_cube1 in plate", Env.NO_EFFECT, None),
             ("move milk on milk", Env.NO_EFFECT, None), ("move red_cube1 on milk", Env.TIMEOUT, None),
             ("move red_cube1 on red_box", Env.EXECUTED, None),
             ("move yellow_cube1 to table", Env.REFUSED, "cube_in_covered_container"),
             ("move red_cube1 in the red_box", Env.REFUSED, "unknown_target"),
             ("open cube", Env.REFUSED, "not_openable"), ("Action: open blue_lid_box", Env.UNPARSEABLE, None)]
    for text, status, code in cases:
        env.reset(task)
        out = env.step(text)
        assert out.status is status and out.reason == (None if code is None else DomainReason(code)), (text, out)
    env.reset(task)
    assert env.step("move red_cube1 on milk").status is Env.TIMEOUT
    assert env.step("move red_mug1 to table").status is Env.TIMEOUT  # nothing completes while red_cube1 is (out)


def test_shipped_gsr_tasks_plan_optimally_and_complete() -> None:
    from robosr.agents.base import build_agent
    from robosr.bench.records import StepStatus
    from robosr.bench.runner import run_episode
    from robosr.domains import load_tasks, shipped_tasks
    from robosr.domains.env import DomainEnvironment
    from robosr.domains.search import bfs, plan

    tasks = load_tasks(shipped_tasks("gsr"), domain())
    assert sorted(t.id for t in tasks) == ["gsr/drawer", "gsr/drop_in", "gsr/lid_box", "gsr/plate"]
    for t in tasks:
        dw = t.world(domain())
        assert plan(dw, t.goal(dw)).length == bfs(dw, t.goal(dw)).length == t.optimal, t.id
    # the plate leaves the mug behind under gsr: one command more than under robosr
    plate = next(t for t in tasks if t.id == "gsr/plate")
    rw = plate.world(load_domain("robosr"))
    assert plan(rw, plate.goal(rw)).length == 1
    for agent in ("domain-planner", "domain-goal-planner"):  # through the standard runner
        for t in tasks:
            r = run_episode(t, build_agent(agent), mode="feedback", max_steps=30, env=DomainEnvironment(domain()))
            assert r.strict_success and r.executed == t.optimal, (agent, t.id)
            assert not any(s.status is StepStatus.REFUSED for s in r.steps), (agent, t.id)


def test_shipped_gsr_tasks_plan_like_the_builtin_gsr_planner() -> None:
    from robosr.domains import load_tasks, shipped_tasks
    from robosr.domains.search import plan
    from robosr.planning.search import plan as builtin_plan
    from robosr.world.goals import Goal, HasState, Located, Selector, conjunction, ground

    def at(x: str, rel: str, y: str) -> Located:
        return Located(Selector(names=(x,)), rel, (y,))

    low = "short_cabinet/drawer_low"
    builtin: dict[str, Goal] = {
        "gsr/drawer": conjunction([at("red_cube1", "in", low), HasState(low, "closed")]),
        "gsr/lid_box": conjunction([at("red_cube1", "in", "blue_lid_box")]),
        "gsr/drop_in": conjunction([at("red_cube1", "in", "blue_box"), at("yellow_cube1", "in", "bowl")]),
        "gsr/plate": conjunction([at("plate", "in", "red_box"), at("red_mug1", "in", "plate")]),
    }
    for t in load_tasks(shipped_tasks("gsr"), domain()):
        dw = t.world(domain())
        w = World(t.graph, "gsr")
        ref = builtin_plan(w, ground(builtin[t.id], w))
        ours = plan(dw, t.goal(dw))
        assert ours.length == ref.length == t.optimal, (t.id, ours.texts, ref.texts)


def test_known_difference_spatial_relations_after_a_return() -> None:
    """The one difference found (the ``robosr`` domain shares it): ``World.to_graph`` keeps a spatial
    relation of an object that is back at its initial location (it compares with the initial scene);
    a domain drops the relation when the object moves, for good.  No conformance case reaches it
    (each is one step)."""
    g = from_wire(["table", "red_box", "milk", "red_cube1"],
                  ["red_box(on)table", "milk(on)table", "red_cube1(on)table", "red_cube1(adjacent)milk"])
    w, dw = World(g, "gsr"), DomainWorld(domain(), g)
    out, dout = step_both(w, dw, w.initial, dw.initial, "move red_cube1 in red_box")  # agree: relation dropped
    assert out is not None and dout is not None
    act = w.resolve(gsr.parse_validator_command("move red_cube1 to table"), state=out.state)
    dact = dw.resolve("move red_cube1 to table", dout.state)
    assert not isinstance(act, Outcome) and isinstance(dact, DAction)
    back, dback = w.apply(out.state, act), dw.apply(dout.state, dact)
    assert back.state == w.initial and "red_cube1(adjacent)milk" in to_wire(w.to_graph(back.state))[1]
    assert "red_cube1(adjacent)milk" not in to_wire(dw.to_graph(dback.state))[1]
