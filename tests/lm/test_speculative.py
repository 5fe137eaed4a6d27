"""Drafted decoding is the target model's own greedy decoding, whatever the draft proposes."""

from __future__ import annotations

import pytest

pytest.importorskip("llguidance")
pytest.importorskip("transformers")

from robosr.lm.constrained import GrammarDecoder
from tests.lm.grammar_helpers import scene_cases, tiny_llama, tokenizer


def test_drafted_answers_are_the_targets_greedy_answers() -> None:
    import torch

    from robosr.lm.loading import quantize_int8
    from robosr.lm.speculative import drafted_generate

    tok, _ = tokenizer()
    model = tiny_llama(len(tok))
    torch.manual_seed(1)
    stranger = type(model)(model.config).eval()  # other weights: it disagrees often
    with torch.no_grad():
        for p in stranger.parameters():
            p.normal_(0, 0.3)
    close = quantize_int8(tiny_llama(len(tok)))  # the same weights in int8: it agrees mostly
    dec = GrammarDecoder(tok)
    opening = tok.encode("Names: ", add_special_tokens=False)
    prefix = dec.prompt_prefix(model, opening)
    for g, ids in scene_cases(8, 11):  # each prompt opens with "Names: "
        want = dec.generate(model, ids, g, max_new_tokens=40)
        for draft in (stranger, close):
            for pre in (prefix, None):
                got = drafted_generate(dec, model, draft, ids, g, max_new_tokens=40, prefix=pre)
                assert got == want, (got, want)
    # the prompt's keys and values are kept for a beam search, as generate keeps them
    kept: list = []
    drafted_generate(dec, model, close, ids, g, max_new_tokens=40, keep=kept)
    assert len(kept) == 1 and kept[0].ids == tuple(ids[:-1]) and int(kept[0].cache.get_seq_length()) == len(ids) - 1
