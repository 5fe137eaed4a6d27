"""The model parser's answer check: a greedy answer that leaves instruction words unexplained is replaced
by the best beam alternative that explains them, and kept when none does (no weights needed: the
decoder is a stand-in that answers as a model would)."""

from __future__ import annotations

from typing import Any

import pytest

from robosr.agents.goalparse.model import ModelGoalParser, ModelGoalParserConfig
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path


class _Decoder:
    def __init__(self, greedy: str, beams: list[str], narrowed: str = "", narrowed_beams: tuple[str, ...] = ()) -> None:
        self.greedy, self.beams, self.narrowed, self.nbest_calls = greedy, beams, narrowed, 0
        self.narrowed_beams = list(narrowed_beams)

    def generate(self, model: Any, ids: Any, grammar: str, *a: Any, keep: list | None = None, **k: Any) -> str:
        return self.narrowed if grammar == "narrowed" else self.greedy

    def nbest(self, model: Any, ids: Any, grammar: str, *a: Any, **k: Any) -> list[tuple[str, float]]:
        self.nbest_calls += 1
        return [(b, -0.1 * i) for i, b in enumerate(self.narrowed_beams if grammar == "narrowed" else self.beams)]


def _parser(decoder: _Decoder, beams: int = 4) -> ModelGoalParser:
    p = object.__new__(ModelGoalParser)  # no weights: only the decoding is stood in for
    p.cfg = ModelGoalParserConfig(beams=beams)
    p.decoder = decoder  # type: ignore[assignment]
    p.prefix = p.draft = None
    p.lm = type("LM", (), {"model": None, "eos_ids": ()})()  # type: ignore[assignment]
    p._prompt = lambda instruction, graph: [1, 2, 3]  # type: ignore[method-assign]
    p._grammar = lambda instruction, graph, narrow=False: "narrowed" if narrow else "grammar"  # type: ignore[method-assign]
    return p


@pytest.fixture(scope="module")
def graph():  # type: ignore[no-untyped-def]
    return load_gsr_tasks(sample_configs_path())[6].graph


def test_a_wrong_greedy_answer_is_replaced_by_the_first_alternative_that_explains_the_words(graph) -> None:  # type: ignore[no-untyped-def]
    dec = _Decoder("red_cube1 in red_box", ["red_cube1 in red_box", "blue_cube1 in blue_box", "blue_cube1 in red_box",
                                            "every cube in red_box"])
    out = _parser(dec).parse("put the blue cube into the red box", graph)
    assert out.text == "blue_cube1 in red_box" and dec.nbest_calls == 1
    assert "beam alternative" in out.detail and "colour word 'blue'" in out.detail


def test_a_right_greedy_answer_costs_no_beam_search_and_no_passing_alternative_keeps_it(graph) -> None:  # type: ignore[no-untyped-def]
    dec = _Decoder("blue_cube1 in red_box", [])
    assert _parser(dec).parse("put the blue cube into the red box", graph).text == "blue_cube1 in red_box"
    assert dec.nbest_calls == 0
    dec = _Decoder("red_cube1 in red_box", ["yellow_cube1 in red_box"])
    out = _parser(dec).parse("put the blue cube into the red box", graph)
    assert out.text == "red_cube1 in red_box" and out.detail == ""
    assert dec.nbest_calls == 2  # the beams, then the narrowed grammar's beams: none passed
    off = _Decoder("red_cube1 in red_box", ["blue_cube1 in red_box"])
    assert _parser(off, beams=1).parse("put the blue cube into the red box", graph).text == "red_cube1 in red_box"
    assert off.nbest_calls == 0


def test_an_answer_that_does_not_ground_also_gets_alternatives(graph) -> None:  # type: ignore[no-untyped-def]
    dec = _Decoder("drawer_low in red_box", ["blue_cube1 in red_box"])  # a drawer cannot move
    out = _parser(dec).parse("put the blue cube into the red box", graph)
    assert out.ok and out.text == "blue_cube1 in red_box" and "does not ground" in out.detail


def test_when_no_beam_passes_the_targets_are_narrowed_to_those_named(graph) -> None:  # type: ignore[no-untyped-def]
    dec = _Decoder("blue_cube1 in drawer_low", ["blue_cube1 in blue_box"], narrowed="blue_cube1 in red_box")
    out = _parser(dec).parse("put the blue cube into the red box", graph)
    assert out.text == "blue_cube1 in red_box" and "named targets and colours" in out.detail


def test_the_narrowed_grammar_gets_its_own_beams_when_its_greedy_answer_fails(graph) -> None:  # type: ignore[no-untyped-def]
    dec = _Decoder("blue_cube1 in drawer_low", ["blue_cube1 in blue_box"], narrowed="red_cube1 in red_box",
                   narrowed_beams=("red_cube1 in red_box", "blue_cube1 in red_box"))
    out = _parser(dec).parse("put the blue cube into the red box", graph)
    assert out.text == "blue_cube1 in red_box" and "named targets and colours" in out.detail
    assert dec.nbest_calls == 2


def test_the_narrowed_grammar_keeps_the_named_targets_colours_and_what_has_them(graph) -> None:  # type: ignore[no-untyped-def]
    pytest.importorskip("llguidance")
    from tests.lm.grammar_helpers import accepts

    p = object.__new__(ModelGoalParser)
    p.cfg = ModelGoalParserConfig()
    ins = "The blue crate is where the yellow cups belong; put them there."
    g = p._grammar(ins, graph, narrow=True)
    assert g is not None and accepts(g, "every yellow mug in blue_box") and accepts(g, "yellow_mug1 in blue_box")
    for wrong in ("every blue mug in blue_box", "blue_mug1 in blue_box", "yellow_mug1 in yellow_box"):
        assert not accepts(g, wrong), wrong
    assert accepts(p._grammar(ins, graph), "blue_mug1 in yellow_box")  # the full grammar takes them all
    assert p._grammar("put the mugs away", graph, narrow=True) is None  # nothing named: nothing to narrow


def test_when_nothing_passes_the_answer_leaving_fewest_words_unexplained_is_kept(graph) -> None:  # type: ignore[no-untyped-def]
    ins = "put the blue cube and the red mug into the red box"
    dec = _Decoder("yellow_cube1 in red_box", ["yellow_cube1 in blue_box", "blue_cube1 in red_box"])
    out = _parser(dec).parse(ins, graph)  # the second alternative leaves only the mug out
    assert out.text == "blue_cube1 in red_box" and "fewest unexplained" in out.detail


def test_when_nothing_decoded_passes_an_answer_that_forgot_an_object_is_completed(graph) -> None:  # type: ignore[no-untyped-def]
    ins = "every drawer should end up with the cubes and mugs of just one colour"
    short = ("each of {red_mug1, red_cube1}, {yellow_mug1, yellow_cube1}, {blue_mug1} in distinct "
             "{drawer_low, drawer_middle, drawer_high} only")
    dec = _Decoder("every red cube/mug in red_box", [short])
    out = _parser(dec).parse(ins, graph)
    assert out.ok and "{blue_mug1, blue_cube1} in distinct" in out.text and "completed" in out.detail


def test_when_nothing_decoded_passes_a_line_that_does_not_ground_is_dropped(graph) -> None:  # type: ignore[no-untyped-def]
    ins = "put the blue cube into the red box"
    dec = _Decoder("blue_cube1 in red_box\nred_box in red_box", ["red_box in red_box"])
    out = _parser(dec).parse(ins, graph)
    assert out.ok and out.text == "blue_cube1 in red_box" and "did not ground" in out.detail
