"""The decoding grammar is goal.lark narrowed to a scene: it accepts the scene's goal text only."""

from __future__ import annotations

import pytest

pytest.importorskip("llguidance")
pytest.importorskip("transformers")

from robosr.data.goal_spec import samples
from robosr.lm.constrained import decoding_grammar
from robosr.prompts.goals import scene_colours, scene_kinds, scene_names, scene_roles
from tests.lm.grammar_helpers import accepts


def test_scene_grammar_accepts_the_answers_and_rejects_unknown_names() -> None:
    items = list(samples(12, 7))
    for s in items:
        g = decoding_grammar(list(dict.fromkeys([*scene_names(s.graph), *s.graph.ids])), scene_kinds(s.graph),
                             scene_colours(s.graph), *scene_roles(s.graph))
        assert accepts(g, s.text), s.text
    s = items[0]
    g = decoding_grammar(scene_names(s.graph), scene_kinds(s.graph), scene_colours(s.graph))
    assert not accepts(g, "purple_cube42 in table")
    assert not accepts(g, "every cube into table")
    roles = decoding_grammar(scene_names(s.graph), scene_kinds(s.graph), scene_colours(s.graph), *scene_roles(s.graph))
    cube = next(n for n in s.graph.ids if "cube" in n or "mug" in n)
    assert accepts(roles, f"{cube} on table")
    assert not accepts(roles, f"table in {cube}")  # a subject must move, a target must receive
    assert not accepts(roles, f"{cube} open")
