"""The shared scene-graph noise model (robosr.schema.noise)."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from robosr.schema.noise import corrupt, corrupt_objects
from robosr.schema.vocab import TABLE
from robosr.schema.wire import from_wire
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path

GRAPHS = [t.graph for t in load_gsr_tasks(sample_configs_path())]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(GRAPHS), st.integers(0, 2**32 - 1), st.floats(0.0, 1.0))
def test_objects_noise_keeps_a_consistent_graph_and_never_touches_the_input(g, seed, rate) -> None:  # type: ignore[no-untyped-def]
    before = (g.nodes, g.edges)
    out, ops = corrupt_objects(g, random.Random(seed), rate)
    assert (g.nodes, g.edges) == before
    ids = [n.id for n in out.nodes]
    assert len(ids) == len(set(ids)) and TABLE in ids
    assert all(e.subject in out and e.object in out for e in out.edges)
    missing = {o.split(":", 1)[1] for o in ops if o.startswith("missing:")}
    renamed = {o.split(":", 1)[1].split("->")[0] for o in ops if o.startswith("rename:")}
    assert len(out.nodes) == len(g.nodes) - len(missing)
    assert not (missing | renamed) & set(ids) or not ops
    if rate == 0.0:
        assert out is g and ops == ()


def test_object_noise_renames_within_the_family_and_drops_edges_of_missing_objects() -> None:
    g = from_wire(["table", "red_box", "red_cube1", "red_cube2"],
                  ["red_box(on)table", "red_cube1(in)red_box", "red_cube2(on)table"])
    seen_rename = seen_missing = False
    for seed in range(40):
        out, ops = corrupt_objects(g, random.Random(seed), 0.5)
        for op in ops:
            kind, what = op.split(":", 1)
            if kind == "rename":
                old, new = what.split("->")
                assert new.rstrip("0123456789") == old.rstrip("0123456789") and new not in g
                seen_rename = True
            else:
                assert what not in out and all(what not in (e.subject, e.object) for e in out.edges)
                seen_missing = True
    assert seen_rename and seen_missing


def test_edge_noise_is_the_data_engines() -> None:
    from robosr.data.augment import corrupt as data_corrupt

    assert data_corrupt is corrupt
