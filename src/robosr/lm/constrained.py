"""Grammar-constrained greedy decoding: the model can only write goal text that parses and names the scene.

Library choice (tried in the order transformers-cfg, llguidance, xgrammar, outlines, on CPU with
transformers 5): ``transformers-cfg`` 0.2.7 raises ``NotImplementedError: Tokenizer not supported:
TokenizersBackend`` for transformers-5 tokenizers; ``llguidance`` works, is a small wheel without a
torch pin, builds the token mask on the CPU in microseconds and -- decisively -- reads grammars in
*Lark syntax*, so the decoding grammar is derived from the one ``goal.lark`` the parser uses: its rules
verbatim, with the open terminals (``NAME``, ``KIND``, ``COLOUR``) narrowed to the names, categories
and colours of the observed scene and the keywords written as plain strings (llguidance's lexer has no
look-arounds).  xgrammar and outlines were therefore not needed.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from typing import Any

from robosr.errors import ConfigError
from robosr.world.goal_text import goal_grammar

_RULES_END = "// Keywords end at a word boundary"
_KEYWORDS = {"_NOT": "not", "_EACH": "each", "_OF": "of", "_ONE": "one", "_ANY": "any", "_OR": "or", "_AND": "and",
             "_EVERY": "every", "_FAMILY": "family", "_INITIALLY": "initially", "_EXCEPT": "except", "_KIND": "kind",
             "DISTINCT": "distinct", "ONLY": "only"}


def alternatives(words: Sequence[str]) -> str:
    """Lark alternatives of literal strings, longest first (a name never stops at a shorter one)."""
    return " | ".join(json.dumps(w) for w in sorted(set(words), key=lambda w: (-len(w), w)))


_alts = alternatives


# Roles of names, narrowed per scene: what can move (subjects), receive (targets) and open (states).
_ROLE_EDITS = (
    ("     | NAME STATE", "     | SNAME STATE"),
    ("REL DISTINCT nameset [ONLY]", "REL DISTINCT tnameset [ONLY]"),
    ("REL _ONE _OF nameset", "REL _ONE _OF tnameset"),
    ("?subject: NAME", "?subject: MNAME"),
    ("        | nameset", "        | mnameset"),
    ("_INITIALLY REL NAME", "_INITIALLY REL TNAME"),
    ("_EXCEPT nameset", "_EXCEPT mnameset"),
    ("?target: NAME", "?target: TNAME"),
    ("_ONE _OF nameset                                         -> target_set",
     "_ONE _OF tnameset                                         -> target_set"),
)


def decoding_grammar(names: Sequence[str], kinds: Sequence[str], colours: Sequence[str],
                     movable: Sequence[str] | None = None, targets: Sequence[str] | None = None,
                     openable: Sequence[str] | None = None) -> str:
    """``goal.lark`` specialised to one scene, in llguidance's Lark dialect.

    With ``movable``/``targets``/``openable`` the name slots are narrowed by role (a subject is something
    that moves, a target something that receives, a state something that opens), so the decoder cannot
    write ``x in red_cube1`` or ``red_box open``; otherwise every slot takes any of ``names``.
    """
    if not names:
        raise ConfigError("constrained decoding needs at least one scene name")
    text = goal_grammar()
    rules = text[:text.index(_RULES_END)]
    for old, new in _ROLE_EDITS:
        if old not in rules:
            raise ConfigError(f"goal.lark changed: the decoding grammar cannot find {old!r}")
        rules = rules.replace(old, new)
    if openable is not None and not openable:  # nothing opens here: no state conditions at all
        rules = "\n".join(ln for ln in rules.splitlines() if "SNAME STATE" not in ln) + "\n"
    rules += 'mnameset: "{" [MNAME ("," MNAME)*] "}"\ntnameset: "{" [TNAME ("," TNAME)*] "}"\n'

    lines = []
    for ln in rules.splitlines():
        ln = re.sub(r"//.*$", "", ln)
        ln = re.sub(r"->\s*\w+", "", ln).rstrip()
        ln = re.sub(r"^\?", "", ln)
        ln = re.sub(r"^(\s*)\|", r"\1|", ln)
        if ln.strip():
            lines.append(ln)
    body = "\n".join(lines)
    body = body.replace("?subject", "subject").replace("?modifier", "modifier").replace("?target", "target")
    kind_words = sorted(set(kinds) | {"object"})
    terms = [f"{k}: {json.dumps(v)}" for k, v in _KEYWORDS.items()]
    terms += ['REL: "in" | "on" | "at"', 'STATE: "open" | "closed"',
              f"COLOUR: {_alts(colours) if colours else json.dumps('red')}",
              'KIND: KWORD ("/" KWORD)*', f"KWORD: {_alts(kind_words)}", f"NAME: {_alts(names)}",
              f"MNAME: {_alts(movable or names)}", f"TNAME: {_alts(targets or names)}",
              f"SNAME: {_alts(openable if openable is not None else names) or json.dumps(names[0])}",
              '_sep: ";" | _NL', '_NL: "\\n"', '%ignore " "']
    return body + "\n" + "\n".join(terms) + "\n"


class GrammarDecoder:
    """Greedy decoding of a causal LM under a Lark grammar (llguidance token masks)."""

    def __init__(self, tokenizer: Any) -> None:
        try:
            import llguidance
            import llguidance.hf
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ConfigError("constrained decoding needs llguidance (pip install llguidance)") from exc
        self.tokenizer = tokenizer
        self._llg = llguidance
        self._lltok = llguidance.hf.from_tokenizer(tokenizer)

    def check(self, grammar: str) -> str:
        """The llguidance grammar spec, or :class:`ConfigError` naming the problem."""
        spec = self._llg.LLMatcher.grammar_from_lark(grammar)
        m = self._llg.LLMatcher(self._lltok, spec)
        if m.is_error():
            raise ConfigError(f"decoding grammar rejected by llguidance: {m.get_error()}")
        return str(spec)

    def generate(self, model: Any, prompt_ids: Sequence[int], grammar: str | None, *, max_new_tokens: int = 96,
                 eos_ids: Sequence[int] = ()) -> str:
        """Greedy continuation of ``prompt_ids``; with ``grammar``, every token is one the grammar allows."""
        import llguidance.torch as lt
        import torch

        matcher = None
        bitmask = None
        if grammar is not None:
            matcher = self._llg.LLMatcher(self._lltok, self._llg.LLMatcher.grammar_from_lark(grammar))
            if matcher.is_error():
                raise ConfigError(f"decoding grammar rejected by llguidance: {matcher.get_error()}")
            bitmask = lt.allocate_token_bitmask(1, self._lltok.vocab_size)
        eos = set(eos_ids) | {self._lltok.eos_token}
        out: list[int] = []
        with torch.inference_mode():
            ids = torch.tensor([list(prompt_ids)], dtype=torch.long)
            res = model(input_ids=ids, use_cache=True)
            past = res.past_key_values
            for _ in range(max_new_tokens):
                logits = res.logits[:, -1, :].float()
                if matcher is not None and bitmask is not None:
                    lt.fill_next_token_bitmask(matcher, bitmask, 0)
                    width = min(logits.shape[-1], self._lltok.vocab_size)
                    view = logits[:, :width]
                    lt.apply_token_bitmask_inplace(view, bitmask)
                    if logits.shape[-1] > width:
                        logits[:, width:] = float("-inf")
                tok = int(torch.argmax(logits, dim=-1))
                if tok in eos:
                    break
                step = [tok]
                if matcher is not None:
                    if not matcher.consume_token(tok):  # pragma: no cover - the mask forbids this
                        break
                    if not matcher.is_stopped():
                        # fast-forward: tokens the grammar forces (the rest of a name only one scene name
                        # starts with, a keyword) go through the model in one call instead of one each
                        forced = [t for t in matcher.compute_ff_tokens()[: max_new_tokens - len(out) - 1]
                                  if t not in eos]
                        step += forced[: matcher.try_consume_tokens(forced)] if forced else []
                out += step
                if len(out) >= max_new_tokens or (matcher is not None and matcher.is_stopped()):
                    break
                res = model(input_ids=torch.tensor([step], dtype=torch.long), past_key_values=past, use_cache=True)
                past = res.past_key_values
        return str(self.tokenizer.decode(out, skip_special_tokens=True))

    def logits_processor(self, grammars: Sequence[str | None], eos_id: int | None = None) -> GrammarLogitsProcessor:
        """A ``transformers`` logits processor constraining row ``i`` of a batched ``generate`` to ``grammars[i]``
        (``eos_id``: the token ``generate`` stops at; default the tokenizer's EOS)."""
        return GrammarLogitsProcessor(self, grammars, eos_id)


class GrammarLogitsProcessor:
    """llguidance token masks inside ``model.generate`` (batched, greedy or sampled), one matcher per row.

    ``generate`` appends user processors after its own warpers, so a sampled run must not use top-k/top-p
    (they could keep only tokens the grammar forbids): the ``model`` agent samples with temperature only.
    A row without a grammar (``None``) is left untouched; a row whose grammar is complete (llguidance
    stops as soon as nothing may follow) is given EOS only, so ``generate`` ends it there.
    """

    def __init__(self, decoder: GrammarDecoder, grammars: Sequence[str | None], eos_id: int | None = None) -> None:
        import llguidance.torch as lt

        llg = decoder._llg
        self._lt = lt
        self._vocab = int(decoder._lltok.vocab_size)
        self.eos_id = int(decoder._lltok.eos_token if eos_id is None else eos_id)
        self.matchers: list[Any] = []
        for g in grammars:
            if g is None:
                self.matchers.append(None)
                continue
            m = llg.LLMatcher(decoder._lltok, llg.LLMatcher.grammar_from_lark(g))
            if m.is_error():
                raise ConfigError(f"decoding grammar rejected by llguidance: {m.get_error()}")
            self.matchers.append(m)
        self._bitmask = lt.allocate_token_bitmask(len(self.matchers), self._vocab)
        self._prompt_len: int | None = None
        self.rejected = 0  # tokens a matcher refused (0 unless something bypassed the mask)

    def __call__(self, input_ids: Any, scores: Any) -> Any:
        import torch

        rows = range(len(self.matchers))
        if input_ids.shape[0] != len(self.matchers):
            raise ConfigError(f"constrained decoding: batch of {input_ids.shape[0]} rows, "
                              f"{len(self.matchers)} grammars")
        if self._prompt_len is None:
            self._prompt_len = int(input_ids.shape[1])
        else:
            for i in rows:
                m = self.matchers[i]
                if m is not None and not m.is_stopped() and not m.is_error() \
                        and not m.consume_token(int(input_ids[i, -1])):
                    self.rejected += 1
        live = [i for i in rows if self.matchers[i] is not None and not self.matchers[i].is_stopped()
                and not self.matchers[i].is_error()]
        done = [i for i in rows if self.matchers[i] is not None and i not in live]
        if done:
            keep = scores[done, self.eos_id].clone()
            scores[done, :] = float("-inf")
            scores[done, self.eos_id] = keep
        if not live:
            return scores
        for i in live:
            self._lt.fill_next_token_bitmask(self.matchers[i], self._bitmask, i)
        width = min(scores.shape[-1], self._vocab)
        idx = torch.tensor(live, dtype=torch.long, device=scores.device)
        sub = scores[idx, :width]  # a copy: masked, then written back
        self._lt.apply_token_bitmask_inplace(sub, self._bitmask[live].to(scores.device))
        scores[idx, :width] = sub
        if scores.shape[-1] > width:
            scores[idx, width:] = float("-inf")
        return scores
