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
