"""Incremental forward passes of a causal LM on the CPU, for the constrained decoders.

Kept apart from :mod:`robosr.lm.constrained` (the grammars and the decoding loops): the key/value cache
handling, and scoring only the output-head rows that a token mask allows.
"""

from __future__ import annotations

import functools
import inspect
from typing import Any


def mask_disallowed(logits: Any, bitmask: Any, vocab: int) -> None:
    """Set, in place, the logits of the tokens each bitmask row forbids to -inf; so too every logit
    past the tokenizer's ``vocab`` (a model's embedding may be padded beyond it)."""
    import llguidance.torch as lt

    width = min(logits.shape[-1], vocab)
    view = logits[:, :width]
    lt.apply_token_bitmask_inplace(view, bitmask)
    if logits.shape[-1] > width:
        logits[:, width:] = float("-inf")


# Causal LMs whose logits are exactly ``lm_head(last hidden state)`` (no soft-capping or scaling), so
# scoring a subset of the head's rows gives those tokens' logits.
_PLAIN_HEAD_MODELS = frozenset({"llama", "mistral", "qwen2", "qwen3"})


def cache_keyword(model: Any) -> str:
    """transformers renamed ``past_key_values`` to ``cache`` within 5.x: the one this model's forward takes."""
    params = inspect.signature(model.forward).parameters
    return "cache" if "cache" in params else "past_key_values"


class Stepper:
    """Incremental forward passes of one sequence: the last position's hidden state (``split``: the
    decoder alone; the output head is applied to the rows the grammar allows) or its logits."""

    def __init__(self, model: Any, split: bool) -> None:
        import torch

        head = model.get_output_embeddings() if hasattr(model, "get_output_embeddings") else None
        self.split = (split and getattr(getattr(model, "config", None), "model_type", "") in _PLAIN_HEAD_MODELS
                      and type(head) is torch.nn.Linear and head.bias is None and hasattr(model, "get_decoder"))
        self.net = model.get_decoder() if self.split else model
        self.head: Any = head
        self.kw = cache_keyword(self.net)
        self.cache: Any = None

    def __call__(self, ids: list[int]) -> Any:
        """``ids`` appended to the one sequence: the last position's state."""
        import torch

        return self._forward(torch.tensor([ids], dtype=torch.long))

    def batch(self, tokens: list[int]) -> Any:
        """One token for each of a batch of sequences sharing the cache's length: their last states."""
        import torch

        return self._forward(torch.tensor([[t] for t in tokens], dtype=torch.long))

    def every(self, ids: list[int]) -> Any:
        """``ids`` appended to the one sequence: the state after each of them, one row per token (to
        check a drafted continuation in one pass)."""
        import torch

        return self._forward(torch.tensor([ids], dtype=torch.long), keep=len(ids))[0]

    def _forward(self, input_ids: Any, keep: int = 0) -> Any:
        """The last position's state per sequence, or (``keep``) the last ``keep`` positions' states."""
        kw: dict[str, Any] = {"use_cache": True}
        if self.cache is not None:
            kw[self.kw] = self.cache
        if not self.split:
            kw["logits_to_keep"] = keep or 1
        res = self.net(input_ids=input_ids, **kw)
        self.cache = res.get("cache") if res.get("cache") is not None else res.get("past_key_values")
        out = res.last_hidden_state if self.split else res.logits
        return out[:, -keep:, :] if keep else out[:, -1, :]

    def crop(self, length: int) -> None:
        """Forget every position past the first ``length`` (a rejected draft)."""
        extra = int(self.cache.get_seq_length()) - length
        if extra > 0:
            self.cache.crop(-extra)

    def _allowed(self, state: Any, bits: Any, vocab: int) -> Any:
        """The token ids set in bitmask row ``bits`` that the head (or ``state``'s logits) and ``vocab`` cover."""
        import torch

        allowed = torch.nonzero(((bits.unsqueeze(-1) >> bit_shifts()) & 1).flatten()).flatten()
        return allowed[allowed < min(int(self.head.weight.shape[0]) if self.split else state.shape[-1], vocab)]

    def allowed_logprobs(self, state: Any, bits: Any, vocab: int) -> tuple[Any, Any]:
        """The tokens set in bitmask row ``bits`` and their log-probabilities renormalised over them."""
        import torch

        allowed = self._allowed(state, bits, vocab)
        logits = state[0] @ self.head.weight[allowed].T if self.split else state[0, allowed]
        return allowed, torch.log_softmax(logits.float(), dim=-1)

    def logits(self, state: Any) -> Any:
        return (state @ self.head.weight.T if self.split else state).float()

    def best_allowed(self, state: Any, bits: Any, vocab: int) -> int:
        """The highest-scoring token among those set in the llguidance bitmask row ``bits``."""
        import torch

        if not self.split:  # every logit, the forbidden ones masked to -inf
            logits = state.float()
            mask_disallowed(logits, bits.unsqueeze(0), vocab)
            return int(torch.argmax(logits, dim=-1))
        allowed = self._allowed(state, bits, vocab)
        if allowed.numel() == 0:  # pragma: no cover - llguidance always allows EOS or a token
            return int(torch.argmax(self.logits(state), dim=-1))
        return int(allowed[int(torch.argmax(state[0] @ self.head.weight[allowed].T))])


@functools.cache
def bit_shifts() -> Any:
    import torch

    return torch.arange(32, dtype=torch.int32)
