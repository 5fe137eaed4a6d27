"""Inference-time loading: base weights (local dir, ``pkg:`` wheel, GGUF) + an optional LoRA adapter,
merged, on the CPU, once per process."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robosr.errors import ConfigError


@dataclass(frozen=True)
class LoadedLM:
    model: Any
    tokenizer: Any
    eos_ids: tuple[int, ...]


QUANTIZE_MODES = ("", "int8")  # "": float32 weights; "int8": dynamic int8 ``Linear`` weights


def check_quantize(quantize: str, where: str) -> None:
    """:class:`ConfigError` naming ``where`` unless ``quantize`` is one of :data:`QUANTIZE_MODES`."""
    if quantize not in QUANTIZE_MODES:
        raise ConfigError(f"{where}: quantize must be one of {list(QUANTIZE_MODES)}, got {quantize!r}")


@functools.cache
def load_lm(base: str, gguf_file: str = "", adapter: str = "", threads: int = 0, quantize: str = "") -> LoadedLM:
    """``base`` may be ``pkg:NAME``; with ``gguf_file`` the weights are de-quantised by transformers.

    ``quantize="int8"``: after the adapter merge, every ``Linear`` of the decoder gets int8 weights,
    one scale per output channel, with dynamic activation scales (torch's ``quantize_dynamic``): a
    quarter of the bytes read per decoded token, which is what bounds CPU decoding.  ``""`` keeps float32.
    """
    check_quantize(quantize, "load_lm")
    import torch
    from transformers import AutoModelForCausalLM, AutoTokenizer

    from robosr.lm.memory import keep_freed_memory
    from robosr.lm.models import ensure_pad, resolve_local

    keep_freed_memory()
    if threads:
        torch.set_num_threads(threads)
    src = resolve_local(base)
    if not Path(src).exists():
        raise ConfigError(f"base weights {src!r} do not exist")
    kw: dict[str, Any] = {"gguf_file": gguf_file} if gguf_file else {}
    tok = AutoTokenizer.from_pretrained(src, **kw)
    ensure_pad(tok)
    model = AutoModelForCausalLM.from_pretrained(src, dtype=torch.float32, **kw)
    if adapter:
        if not (Path(adapter) / "adapter_config.json").is_file():
            raise ConfigError(f"adapter {adapter!r} has no adapter_config.json")
        from peft import PeftModel

        model = PeftModel.from_pretrained(model, adapter).merge_and_unload()
    if quantize == "int8":
        model = quantize_int8(model.eval())
    eos = [i for t in ("<|im_end|>", "<|endoftext|>") if isinstance(i := tok.convert_tokens_to_ids(t), int)
           and i >= 0 and i != tok.unk_token_id]
    if tok.eos_token_id is not None:
        eos.append(int(tok.eos_token_id))
    return LoadedLM(model.eval(), tok, tuple(dict.fromkeys(eos)))


def quantize_int8(model: Any) -> Any:
    """int8 ``Linear`` weights with per-channel scales in the decoder; the output head stays float32.

    Per-channel, because one scale per matrix (torch's default) loses the small rows of a 135M model's
    projections; the head, because under a grammar the decoders score only its allowed rows
    (:class:`robosr.lm.stepper.Stepper`), which a quantised head would not let them do.
    """
    import warnings

    import torch
    from torch.ao.quantization import per_channel_dynamic_qconfig, quantize_dynamic

    decoder = model.get_decoder() if hasattr(model, "get_decoder") else None
    with warnings.catch_warnings():  # torch.ao's eager quantisation warns that it moves to torchao
        warnings.simplefilter("ignore")
        if decoder is None:
            return quantize_dynamic(model, {torch.nn.Linear: per_channel_dynamic_qconfig}, dtype=torch.qint8)
        quantize_dynamic(decoder, {torch.nn.Linear: per_channel_dynamic_qconfig}, dtype=torch.qint8, inplace=True)
    return model


@functools.cache
def load_draft(base: str, gguf_file: str = "", adapter: str = "", threads: int = 0) -> Any:
    """An int8 copy of :func:`load_lm`'s float32 model (same arguments), to draft for it
    (:mod:`robosr.lm.speculative`): built from the loaded weights, so nothing is read twice."""
    import copy

    return quantize_int8(copy.deepcopy(load_lm(base, gguf_file, adapter, threads, "").model))  # load_lm's own cache key
