"""The decoding grammar is goal.lark narrowed to a scene: it accepts the scene's goal text only."""

from __future__ import annotations

import pytest

pytest.importorskip("llguidance")
pytest.importorskip("transformers")

from robosr.data.goal_spec import samples
from robosr.lm.constrained import decoding_grammar
from robosr.prompts.goals import scene_colours, scene_kinds, scene_names, scene_roles
from tests.lm.grammar_helpers import accepts, scene_cases, tiny_llama, tokenizer


def test_scene_grammar_accepts_the_answers_and_rejects_unknown_names() -> None:
    items = list(samples(60, 7))
    for s in items:
        g = decoding_grammar(list(dict.fromkeys([*scene_names(s.graph), *s.graph.ids])), scene_kinds(s.graph),
                             scene_colours(s.graph), *scene_roles(s.graph))
        assert accepts(g, s.text), s.text
    s = items[0]
    g = decoding_grammar(scene_names(s.graph), scene_kinds(s.graph), scene_colours(s.graph))
    assert not accepts(g, "purple_cube42 in table")
    assert not accepts(g, "every cube into table")
    # goal.lark ends keywords at word boundaries; the decoder spells out the spaces, so no run-together words
    colour = scene_colours(s.graph)[0]
    cube = next(n for n in s.graph.ids if "cube" in n or "mug" in n)
    assert accepts(g, f"every cube except {colour} on table") and not accepts(g, "every cube except mauve on table")
    assert accepts(g, "every cube on table") and accepts(g, f"any of (every cube on table) or ({{{cube}}} on table)")
    assert not accepts(g, "{} on table") and not accepts(g, f"each of {{}}, {cube} in distinct {{table}}")  # nothing
    # a colour exclusion on a selector that has a colour excludes nothing: the decoder may not write one
    assert not accepts(g, f"every {colour} cube except {colour} on table")
    assert accepts(g, f"every {colour} cube except kind {scene_kinds(s.graph)[0]} on table")
    for glued in ("everycube on table", "every cube ontable", "every cubeon table", "any of(every cube on table)"):
        assert not accepts(g, glued), glued
    roles = decoding_grammar(scene_names(s.graph), scene_kinds(s.graph), scene_colours(s.graph), *scene_roles(s.graph))
    assert accepts(roles, f"{cube} on table")
    assert not accepts(roles, f"table in {cube}")  # a subject must move, a target must receive
    assert not accepts(roles, f"{cube} open")
    assert not accepts(roles, f"{cube} in one of {{}}")  # a set of places is never empty


def test_decoding_shortcuts_choose_the_same_tokens_as_the_full_model() -> None:
    """Scoring only the allowed rows of the output head, and reusing a prompt opening's keys and
    values, are exact: the same text as full logits over the whole prompt, and in the grammar."""
    from robosr.lm.constrained import GrammarDecoder

    tok, _ = tokenizer()
    model = tiny_llama(len(tok))
    dec = GrammarDecoder(tok)
    opening = tok.encode("Names: ", add_special_tokens=False)
    prefix = dec.prompt_prefix(model, opening)
    for g, ids in scene_cases(6, 3):  # each prompt opens with "Names: "
        full = dec.generate(model, ids, g, max_new_tokens=24, full_head=True)
        assert dec.generate(model, ids, g, max_new_tokens=24) == full
        assert dec.generate(model, ids, g, max_new_tokens=24, prefix=prefix) == full
        unconstrained = dec.generate(model, ids, None, max_new_tokens=5)
        assert dec.generate(model, ids, None, max_new_tokens=5, prefix=prefix) == unconstrained
    other = dec.prompt_prefix(model, tok.encode("Instruction:", add_special_tokens=False))
    ids = opening + tok.encode("table", add_special_tokens=False)
    g = decoding_grammar(["table", "red_cube1"], ["cube"], ["red"])
    assert dec.generate(model, ids, g, prefix=other) == dec.generate(model, ids, g)  # not its prefix: ignored


def test_beam_alternatives_are_grammatical_and_ranked() -> None:
    """``nbest``: as many distinct texts as beams, each one the scene grammar accepts, best first."""
    from robosr.lm.constrained import GrammarDecoder

    tok, _ = tokenizer()
    model = tiny_llama(len(tok))
    dec = GrammarDecoder(tok)
    s = next(iter(samples(1, 5)))
    g = decoding_grammar(scene_names(s.graph), scene_kinds(s.graph), scene_colours(s.graph), *scene_roles(s.graph))
    ids = tok.encode("Names: " + ", ".join(scene_names(s.graph)) + "\nGoal:", add_special_tokens=False)
    out = dec.nbest(model, ids, g, beams=4, max_new_tokens=16)
    assert 1 <= len(out) <= 4 and len({t for t, _ in out}) == len(out)  # distinct texts
    opening = ids[:3]
    cached = dec.nbest(model, ids, g, beams=4, max_new_tokens=16, prefix=dec.prompt_prefix(model, opening))
    assert [t for t, _ in cached] == [t for t, _ in out]  # the prompt opening's cache changes nothing
    assert [sc for _, sc in cached] == pytest.approx([sc for _, sc in out], abs=1e-5)
    scores = [sc for _, sc in out]
    assert scores == sorted(scores, reverse=True)
    import llguidance

    _, ll = tokenizer()
    for text, _ in out:  # each is in the grammar: a complete goal, or one the token limit cut short
        m = llguidance.LLMatcher(ll, llguidance.LLMatcher.grammar_from_lark(g))
        assert all(m.consume_token(t) for t in tok.encode(text, add_special_tokens=False)), text
