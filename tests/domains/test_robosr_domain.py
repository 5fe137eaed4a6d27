"""The shipped ``robosr`` domain file behaves exactly like the built-in robosr world model.

Compared on every step: accepted or refused, the reason code, the message, the note
and the resulting scene graph — over the corpus plans (valid and invalid), the GSR
conformance fixtures' commands, and seeded random walks over random GSR scenes.
"""

from __future__ import annotations

import gzip
import json
import random
from functools import cache
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosr.domains import DAction, DomainWorld, DState, load_domain
from robosr.errors import CommandParseError
from robosr.schema.graph import SceneGraph
from robosr.schema.wire import from_wire
from robosr.world.commands import parse_command
from robosr.world.model import Outcome, State, World
from tests.corpus import CORPUS
from tests.scenes import all_actions, random_scene

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "gsr_conformance"


@cache
def domain():  # type: ignore[no-untyped-def]
    return load_domain("robosr")


def step_both(w: World, dw: DomainWorld, s: State, ds: DState, text: str) -> tuple[Outcome, object]:
    """Apply ``text`` in both worlds and assert they agree; returns both outcomes."""
    try:
        cmd = parse_command(text)
    except CommandParseError:
        with pytest.raises(CommandParseError):
            dw.resolve(text, ds)
        return Outcome(False, s), None
    act = w.resolve(cmd)
    out = Outcome(False, s, act.reason, act.args) if isinstance(act, Outcome) else w.apply(s, act)
    dact = dw.resolve(text, ds)
    dout = dw.apply(ds, dact) if isinstance(dact, DAction) else dact
    assert (out.ok, out.reason.value if out.reason else None, out.message,
            out.note.value if out.note else None) == (dout.ok, dout.reason, dout.message, dout.note), text
    if out.ok:
        assert w.to_graph(out.state) == dw.to_graph(dout.state), text
        assert dw.state_of(w.to_graph(out.state)) == dout.state, text
    return out, dout


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_corpus_plans_agree(name: str) -> None:
    task = CORPUS[name]
    g = task.graph()
    w, dw = World(g), DomainWorld(domain(), g)
    for commands in (task.plan, *(p.commands for p in task.invalid)):
        s, ds = w.initial, dw.initial
        for text in commands:
            out, dout = step_both(w, dw, s, ds, text)
            if not out.ok:
                break
            s, ds = out.state, dout.state  # type: ignore[attr-defined]


@cache
def _worlds(nodes: tuple[str, ...], edges: tuple[str, ...]) -> tuple[World, DomainWorld, SceneGraph]:
    g = from_wire(list(nodes), list(edges))
    return World(g), DomainWorld(domain(), g), g


@pytest.mark.parametrize("fixture", ["validator", "effects"])
def test_conformance_commands_agree(fixture: str) -> None:
    with gzip.open(FIXTURES / f"{fixture}.jsonl.gz", "rt", encoding="utf-8") as f:
        rows = [json.loads(line) for line in f]
    checked = 0
    for r in rows:
        w, dw, _ = _worlds(tuple(r["nodes"]), tuple(r["edges"]))
        step_both(w, dw, w.initial, dw.initial, r["command"])
        checked += 1
    assert checked == {"validator": 12960, "effects": 1465}[fixture]


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10**6))
def test_random_walks_agree(seed: int) -> None:
    rng = random.Random(seed)
    g = random_scene(rng)
    w, dw = World(g), DomainWorld(domain(), g)
    acts = all_actions(w)
    s, ds = w.initial, dw.initial
    accepted = 0
    for _ in range(60):
        out, dout = step_both(w, dw, s, ds, w.text(rng.choice(acts)))
        if out.ok:
            accepted += 1
            s, ds = out.state, dout.state  # type: ignore[attr-defined]
    assert dw.to_graph(ds) == w.to_graph(s)


def test_profile_name_and_text() -> None:
    g = CORPUS[sorted(CORPUS)[0]].graph()
    dw = DomainWorld(domain(), g)
    assert dw.profile == "domain:robosr"
    for a in dw.ground_actions():
        act = dw.resolve(dw.text(a))
        assert isinstance(act, DAction)
        # "move x in table" renders as "move x to table", as the built-in world writes it
        assert act == a or (a.args[1] == "table" and dw.apply(dw.initial, act) == dw.apply(dw.initial, a))


def test_shipped_robosr_tasks_plan_like_the_builtin_planner() -> None:
    from robosr.domains import load_tasks, shipped_tasks
    from robosr.domains.search import bfs, plan
    from robosr.planning.search import plan as builtin_plan
    from robosr.world.goals import Goal, HasState, Located, Selector, conjunction

    tasks = {t.id: t for t in load_tasks(shipped_tasks("robosr"), domain())}
    low = "short_cabinet/drawer_low"
    builtin: dict[str, Goal] = {
        "robosr/drawer": conjunction([Located(Selector(names=("red_cube1",)), "in", (low,)), HasState(low, "closed")]),
        "robosr/lid_box": conjunction([Located(Selector(names=("red_cube1",)), "in", ("blue_lid_box",))]),
    }
    assert sorted(tasks) == sorted(builtin)
    from robosr.world.goals import ground

    for tid, t in tasks.items():
        dw = t.world(domain())
        ours = plan(dw, t.goal(dw))
        w = World(t.graph)
        ref = builtin_plan(w, ground(builtin[tid], w))
        assert ours.length == ref.length == bfs(dw, t.goal(dw)).length == t.optimal, (ours.texts, ref.texts)


def test_profiles_name_their_world() -> None:
    from robosr.domains import world_for_profile
    from robosr.errors import ConfigError

    g = CORPUS[sorted(CORPUS)[0]].graph()
    assert isinstance(world_for_profile("robosr", g), World)
    assert isinstance(world_for_profile("gsr", g), World)
    dw = world_for_profile("domain:robosr", g)
    assert isinstance(dw, DomainWorld) and dw.profile == "domain:robosr"
    with pytest.raises(ConfigError):
        world_for_profile("household", g)
