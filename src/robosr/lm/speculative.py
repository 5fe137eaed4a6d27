"""Grammar-constrained greedy decoding drafted by a cheaper copy of the model (speculative decoding).

CPU decoding is bound by the bytes of weights read per token.  An int8 copy of the model reads fewer
and agrees with float32 on almost every token, so it writes the answer first and the float32 model
checks the whole draft in one forward pass: it keeps the longest prefix on which its own choice
(under the same grammar mask) is the drafted token, puts its own token at the first disagreement,
and the draft resumes from there.  The prompt is read once, by float32; the draft starts from those
keys and values.  The answer is float32's greedy answer, token for token (tokens the grammar forces
are taken as :meth:`~robosr.lm.constrained.GrammarDecoder.generate` takes them); the cost is the
draft plus one float32 pass per disagreement.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

from robosr.lm.constrained import GrammarDecoder, PromptPrefix, _resume, keep_prompt
from robosr.lm.stepper import Stepper


def drafted_generate(decoder: GrammarDecoder, model: Any, draft: Any, prompt_ids: Sequence[int], grammar: str, *,
                     max_new_tokens: int = 96, eos_ids: Sequence[int] = (), prefix: PromptPrefix | None = None,
                     keep: list[PromptPrefix] | None = None) -> str:
    """:meth:`GrammarDecoder.generate` of ``model`` under ``grammar``, the tokens proposed by ``draft``
    (a copy of ``model`` with other weights: the same tokenizer, layers and cache layout).  ``prefix``
    and ``keep`` as in :meth:`~GrammarDecoder.generate`."""
    import llguidance.torch as lt
    import torch

    lltok = decoder.lltokenizer
    matcher = decoder.matcher(grammar)
    target, drafter = Stepper(model, split=True), Stepper(draft, split=True)
    if not (target.split and drafter.split):  # only plain-head models score allowed rows: decode plainly
        return decoder.generate(model, prompt_ids, grammar, max_new_tokens=max_new_tokens, eos_ids=eos_ids,
                                prefix=prefix, keep=keep)
    eos = set(eos_ids) | {lltok.eos_token}
    vocab = lltok.vocab_size
    bitmask = lt.allocate_token_bitmask(1, vocab)
    ids = list(prompt_ids)
    out: list[int] = []
    with torch.inference_mode():
        # the target reads the prompt; the draft starts from the target's keys and values of it (close
        # to its own, and a draft needs only be close) and from its state, so the prompt is read once
        first = target(_resume(target, model, ids, prefix))
        drafter.cache = copy.deepcopy(target.cache)
        draft_state = first
        pending: list[int] = []  # accepted tokens the target has not read yet
        done = False
        while not done and len(out) < max_new_tokens:
            # the draft: greedy under a copy of the grammar state, forced tokens in one pass (as generate)
            m = matcher.deep_copy()
            proposal: list[int] = []
            forced_at: set[int] = set()  # positions the grammar forced: taken as they are, as generate does
            while len(out) + len(proposal) < max_new_tokens:
                step = decoder.grammar_step(m, drafter, draft_state, bitmask, eos, max_new_tokens - len(out) - len(proposal))
                if step is None:
                    break
                forced_at.update(range(len(proposal) + 1, len(proposal) + len(step)))
                proposal += step
                if m.is_stopped():
                    break
                draft_state = drafter(step)
            # the check: the target's state before each drafted token and after the last, in one pass
            if pending:
                states = target.every(pending + proposal)[len(pending) - 1:]
            else:  # the first draft: the state before its first token is the prompt's
                states = torch.cat([first, target.every(proposal)]) if proposal else first
            for i in range(len(proposal) + 1):
                if matcher.is_stopped() or len(out) >= max_new_tokens:
                    done = True
                    break
                if i in forced_at:
                    tok = proposal[i]
                else:
                    lt.fill_next_token_bitmask(matcher, bitmask, 0)
                    tok = target.best_allowed(states[i:i + 1], bitmask[0], vocab)
                if tok in eos or not matcher.consume_token(tok):
                    done = True
                    break
                out.append(tok)
                if i >= len(proposal) or tok != proposal[i]:
                    break  # the target's own token: the draft resumes after it
            if done or matcher.is_stopped():
                break
            # both caches keep the prompt and the accepted tokens but the last, which is read next
            seen = ids + out
            target.crop(len(seen) - 1)
            pending = [out[-1]]
            have = min(int(drafter.cache.get_seq_length()), len(seen) - 1)
            drafter.crop(have)
            draft_state = drafter(seen[have:])
    keep_prompt(keep, target, model, prompt_ids)
    return str(decoder.tokenizer.decode(out, skip_special_tokens=True))
