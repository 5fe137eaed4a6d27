"""Shared by the grammar tests: the real Qwen3 tokenizer (from the wheel) and an accept check."""

from __future__ import annotations

import functools
from typing import Any


@functools.cache
def tokenizer() -> tuple[Any, Any]:
    import llguidance.hf
    from tokenizers import Tokenizer
    from transformers import PreTrainedTokenizerFast

    from robosr.lm.models import qwen3_tokenizer_dir

    tok = PreTrainedTokenizerFast(tokenizer_object=Tokenizer.from_file(f"{qwen3_tokenizer_dir()}/tokenizer.json"),
                                  eos_token="<|im_end|>")
    return tok, llguidance.hf.from_tokenizer(tok)


def accepts(grammar: str, text: str) -> bool:
    """``text``, tokenised, is a complete sentence of the Lark ``grammar`` (llguidance's dialect)."""
    import llguidance

    tok, ll = tokenizer()
    m = llguidance.LLMatcher(ll, llguidance.LLMatcher.grammar_from_lark(grammar))
    assert not m.is_error(), m.get_error()
    return all(m.consume_token(t) for t in tok.encode(text, add_special_tokens=False)) and m.is_accepting()


def tiny_llama(vocab: int) -> Any:
    """A 2-layer Llama with tied embeddings, the same weights on every call (seeded)."""
    import torch
    from transformers import LlamaConfig, LlamaForCausalLM

    torch.manual_seed(0)
    cfg = LlamaConfig(vocab_size=vocab, hidden_size=32, intermediate_size=64, num_hidden_layers=2,
                      num_attention_heads=4, num_key_value_heads=2, tie_word_embeddings=True,
                      initializer_range=0.3)  # large weights: varied choices, not the first allowed token
    return LlamaForCausalLM(cfg).eval()


def scene_cases(n: int, seed: int) -> list[tuple[str, list[int]]]:
    """``n`` generated scenes as (decoding grammar, prompt ids): the tokens of "Names: ", then those of
    the scene's names and "Goal:" (so that the prompts start with "Names: "'s tokens, a prefix)."""
    from robosr.data.goal_spec import samples
    from robosr.lm.constrained import decoding_grammar
    from robosr.prompts.goals import scene_colours, scene_kinds, scene_names, scene_roles

    tok, _ = tokenizer()
    out = []
    for s in samples(n, seed):
        g = decoding_grammar(scene_names(s.graph), scene_kinds(s.graph), scene_colours(s.graph), *scene_roles(s.graph))
        names = tok.encode(", ".join(scene_names(s.graph)) + "\nGoal:", add_special_tokens=False)
        out.append((g, tok.encode("Names: ", add_special_tokens=False) + names))  # the opening's own tokens
    return out
