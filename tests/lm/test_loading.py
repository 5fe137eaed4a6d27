"""int8 weights: per-channel in the decoder, the output head left float so the decoders can still
score only the rows a grammar allows."""

from __future__ import annotations

import pytest

pytest.importorskip("torch")
pytest.importorskip("transformers")
pytest.importorskip("llguidance")

from robosr.lm.loading import quantize_int8
from robosr.lm.stepper import Stepper
from tests.lm.grammar_helpers import tiny_llama


def test_int8_quantises_the_decoder_and_keeps_the_head_float() -> None:
    import torch

    vocab = 300
    ref = tiny_llama(vocab)
    q = quantize_int8(tiny_llama(vocab))  # the same seed: the same float weights
    layer = q.get_decoder().layers[0]
    assert type(layer.self_attn.q_proj).__module__.startswith("torch.ao.nn.quantized")
    assert type(q.get_output_embeddings()) is torch.nn.Linear
    assert Stepper(q, split=True).split  # allowed-rows-only scoring still applies
    ids = torch.tensor([[5, 17, 42, 99, 7, 250]])
    with torch.inference_mode():
        a, b = ref(input_ids=ids).logits[0, -1], q(input_ids=ids).logits[0, -1]
    # the logits stay close to float32's: within half their spread, and ordered alike
    assert float((a - b).abs().max()) < 0.5 * float(a.std())
    assert float(torch.corrcoef(torch.stack([a, b]))[0, 1]) > 0.99


def test_the_draft_is_built_from_the_model_the_parser_loaded(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """``load_draft`` asks ``load_lm`` with the parser's own arguments (its cache key): no second load."""
    import robosr.lm.loading as loading

    calls = []

    def fake(*args):  # type: ignore[no-untyped-def]
        calls.append(args)
        return loading.LoadedLM(tiny_llama(300), None, ())

    monkeypatch.setattr(loading, "load_lm", fake)
    loading.load_draft.cache_clear()
    try:
        draft = loading.load_draft("pkg:base", "w.gguf", "adapter", 0)
    finally:
        loading.load_draft.cache_clear()
    assert calls == [("pkg:base", "w.gguf", "adapter", 0, "")]  # as ModelGoalParser calls it for float32
    assert type(draft.get_decoder().layers[0].mlp.up_proj).__module__.startswith("torch.ao.nn.quantized")
