"""Moved to :mod:`robosr.lm.models` (model loading is shared by agents and training); re-exported here."""

from robosr.lm.models import (
    CHATML_TEMPLATE,
    SMOLLM2_GGUF,
    TINY_SPECIALS,
    build_tiny_qwen3,
    ensure_pad,
    export_base,
    load_model,
    load_tokenizer,
    qwen3_tokenizer_dir,
    resolve_local,
    train_tiny_tokenizer,
)

__all__ = ["CHATML_TEMPLATE", "SMOLLM2_GGUF", "TINY_SPECIALS", "build_tiny_qwen3", "ensure_pad", "export_base",
           "load_model", "load_tokenizer", "qwen3_tokenizer_dir", "resolve_local", "train_tiny_tokenizer"]
