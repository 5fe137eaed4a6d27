"""The compact prompt rendering is deterministic and GSR-faithful."""

from __future__ import annotations

import random

from robosr.schema.text import render_compact, render_edges
from robosr.schema.wire import from_wire, to_wire
from tests.scenes import random_scene


def test_render_compact_exact() -> None:
    g = from_wire(["table", "short_cabinet", "short_cabinet/drawer_low(open)", "milk"],
                  ["short_cabinet(on)table", "milk(in)short_cabinet/drawer_low"])
    assert render_compact(g) == (
        "Objects: table, short_cabinet, short_cabinet/drawer_low(open), milk\n"
        "Relations: short_cabinet on table; milk in short_cabinet/drawer_low"
    )
    assert "short_cabinet/drawer_low part_of short_cabinet" in render_compact(g, include_parts=True)
    assert render_edges(g) == "short_cabinet(on)table\nmilk(in)short_cabinet/drawer_low"


def test_render_compact_deterministic() -> None:
    for seed in range(50):
        g = random_scene(random.Random(seed))
        text = render_compact(g)
        assert text == render_compact(g)
        assert text == render_compact(from_wire(*to_wire(g)))  # an equal graph built afresh
        assert text == render_compact(random_scene(random.Random(seed)))
