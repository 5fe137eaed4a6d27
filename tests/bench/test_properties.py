"""Runner invariants on random scenes with the random agent, in every mode."""

from __future__ import annotations

import json
import random

from hypothesis import given, settings
from hypothesis import strategies as st

from robosr.agents.base import build_agent
from robosr.bench.records import EndReason, Mode, StepStatus, episode_from_json, episode_to_json
from robosr.bench.runner import run_episode
from robosr.schema.wire import to_wire
from robosr.tasks.task import Task
from robosr.world.goals import Goal, Located, Selector
from robosr.world.model import apply_command
from tests.scenes import random_scene


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(list(Mode)))
def test_records_replay_to_the_final_graph(seed: int, mode: Mode) -> None:
    graph = random_scene(random.Random(seed), cabinet=seed % 2 == 0)
    goal = Goal((Located(Selector(categories=("cube",)), "at", "table"),))
    task = Task(f"rand-{seed}", "tidy up", graph, goal, source="test")
    agent = build_agent("random", seed=seed % 97, end_probability=0.02)
    rec = run_episode(task, agent, mode=mode, seed=seed, max_steps=12, perturb_probability=0.5)
    # budget and end reasons follow the mode
    if mode is Mode.REFERENCE:  # GSR-bench's protocol: 12 agent turns; only a refusal or no command ends it early
        assert len(rec.steps) <= 12 and rec.profile == "gsr"
        assert all(s.status.accepted or s.status is StepStatus.REPEATED for s in rec.steps[:-1])
    else:
        assert len(rec.steps) <= 12 and rec.end_reason in (EndReason.AGENT_END, EndReason.STEP_LIMIT)
        assert not rec.perturbations or mode is Mode.PERTURB
    # replaying perturbations and executed commands on graphs reproduces every observation and the end
    g = graph
    for s in rec.steps:
        if s.perturbation is not None:
            out = apply_command(g, s.perturbation.command, profile="robosr")  # displacements follow robosr rules
            assert out.ok
            g = out.graph
        nodes, edges = to_wire(g)
        assert (tuple(nodes), tuple(edges)) == (s.nodes, s.edges)
        if s.status.accepted:
            assert s.command is not None
            out = apply_command(g, s.command, profile=rec.profile)
            assert out.ok, (s.command, out.message)
            g = out.graph
        elif s.status is StepStatus.REFUSED:
            assert s.command is not None and s.reason is not None
            assert not apply_command(g, s.command, profile=rec.profile).ok
    assert (tuple(to_wire(g)[0]), tuple(to_wire(g)[1])) == (rec.final_nodes, rec.final_edges)
    assert episode_from_json(json.loads(json.dumps(episode_to_json(rec)))) == rec
