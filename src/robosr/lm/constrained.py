"""Grammar-constrained greedy decoding: the model can only write goal text that parses and names the scene.

Library choice (tried in the order transformers-cfg, llguidance, xgrammar, outlines, on CPU with
transformers 5): ``transformers-cfg`` 0.2.7 raises ``NotImplementedError: Tokenizer not supported:
TokenizersBackend`` for transformers-5 tokenizers; ``llguidance`` works, is a small wheel without a
torch pin, builds the token mask on the CPU in microseconds and -- decisively -- reads grammars in
*Lark syntax*, so the decoding grammar is derived from the one ``goal.lark`` the parser uses: its rules
verbatim, with the open terminals (``NAME``, ``KIND``, ``COLOUR``) narrowed to the names, categories
and colours of the observed scene, the keywords written as plain strings and the spaces spelled out
(llguidance's lexer has no look-arounds: see :func:`spaced_rules`).  xgrammar and outlines were
therefore not needed.
"""

from __future__ import annotations

import copy
import json
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from robosr.errors import ConfigError
from robosr.lm.stepper import Stepper, mask_disallowed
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


_SELECTOR = "selector: _EVERY [COLOUR] KIND modifier*"


def _no_vacuous_exclusion(rules: str) -> str:
    """A selector with a colour takes no colour exclusion (``every blue mug except red`` excludes
    nothing): the decoder may write a colour or exclude colours, not both."""
    if _SELECTOR not in rules or "-> except_colour" not in rules:
        raise ConfigError("goal.lark changed: the decoding grammar cannot find the selector's modifiers")
    block = rules[rules.index("?modifier:"):]
    block = block[:block.index("\n\n")]
    kept = [ln for ln in block.splitlines() if "-> except_colour" not in ln]
    coloured = "\n".join(kept).replace("?modifier:", "?cmodifier:", 1)
    if not coloured.lstrip().startswith("?cmodifier:"):  # pragma: no cover - the first line is kept
        raise ConfigError("goal.lark changed: the colour exclusion is the selector's first modifier")
    return rules.replace(_SELECTOR, "selector: _EVERY COLOUR KIND cmodifier* | _EVERY KIND modifier*") \
        + "\n" + coloured + "\n"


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
    rules = _no_vacuous_exclusion(text[:text.index(_RULES_END)])
    for old, new in _ROLE_EDITS:
        if old not in rules:
            raise ConfigError(f"goal.lark changed: the decoding grammar cannot find {old!r}")
        rules = rules.replace(old, new)
    if openable is not None and not openable:  # nothing opens here: no state conditions at all
        rules = "\n".join(ln for ln in rules.splitlines() if "SNAME STATE" not in ln) + "\n"
    # a set is never empty: "x in one of {}" names nowhere to go, "each of {} in ..." nothing to move
    rules += 'mnameset: "{" MNAME ("," MNAME)* "}"\ntnameset: "{" TNAME ("," TNAME)* "}"\n'

    lines = []
    for ln in rules.splitlines():
        ln = re.sub(r"//.*$", "", ln)
        ln = re.sub(r"->\s*\w+", "", ln).rstrip()
        ln = re.sub(r"^\?", "", ln)
        ln = re.sub(r"^(\s*)\|", r"\1|", ln)
        if ln.strip():
            lines.append(ln)
    body = spaced_rules("\n".join(lines))
    kind_words = sorted(set(kinds) | {"object"})
    terms = [f"{k}: {json.dumps(v)}" for k, v in _KEYWORDS.items()]
    terms += ['REL: "in" | "on" | "at"', 'STATE: "open" | "closed"',
              f"COLOUR: {_alts(colours) if colours else json.dumps('red')}",
              'KIND: KWORD ("/" KWORD)*', f"KWORD: {_alts(kind_words)}", f"NAME: {_alts(names)}",
              f"MNAME: {_alts(movable or names)}", f"TNAME: {_alts(targets or names)}",
              f"SNAME: {_alts(openable if openable is not None else names) or json.dumps(names[0])}",
              '_sep: ";" | _NL', '_NL: "\\n"', '_S: " "']
    return body + "\n" + "\n".join(terms) + "\n"


# -- canonical spacing -------------------------------------------------------------------------------------------
# goal.lark ignores spaces and ends its keywords at word boundaries with look-aheads, which llguidance's
# lexer does not have: with ``%ignore " "`` the decoder could write "everyredcube".  Instead the decoding
# grammar spells out the one space render_goal writes between two items, none after "(" "{" or before
# "," ")" "}", and none around line separators; so every decoded text is one goal.lark parses.
_ITEM = re.compile(r'\s*("(?:[^"\\]|\\.)*"|[A-Za-z_][A-Za-z_0-9]*|[()\[\]|*+?])')
_OPENS = frozenset({'"("', '"{"', "_sep"})
_CLOSES = frozenset({'")"', '"}"', '","', "_sep"})


def _items(tokens: list[str], i: int, stop: str) -> tuple[list[list[Any]], int]:
    """Alternatives (lists of items) up to the ``stop`` token; an item is an atom or (open, alts, close)."""
    alts: list[list[Any]] = [[]]
    while i < len(tokens) and tokens[i] != stop:
        t = tokens[i]
        if t == "|":
            alts.append([])
            i += 1
            continue
        if t in "([":
            inner, i = _items(tokens, i + 1, ")" if t == "(" else "]")
            item: Any = (t, inner, tokens[i])
        else:
            item = t
        i += 1
        if i < len(tokens) and tokens[i] in ("*", "+", "?"):
            item = ("(", [[item]], ")" + tokens[i]) if isinstance(item, str) else (item[0], item[1], item[2] + tokens[i])
            i += 1
        alts[-1].append(item)
    return alts, i


def _lasts(item: Any, before: frozenset[str | None]) -> frozenset[str | None]:
    """What the text may end with after ``item`` (``before``: what it may end with before it)."""
    if isinstance(item, str):
        return frozenset({item})
    ends = frozenset().union(*(_ends(alt, before) for alt in item[1]))
    return ends if item[2] in (")", ")+") else ends | before  # "*", "?" and [...] may be absent


def _ends(alt: list[Any], before: frozenset[str | None]) -> frozenset[str | None]:
    for item in alt:
        before = _lasts(item, before)
    return before


def _gap(before: frozenset[str | None], right: str) -> bool:
    gaps = {p is not None and p not in _OPENS and right not in _CLOSES for p in before}
    if len(gaps) > 1:
        raise ConfigError(f"goal.lark changed: the decoding grammar cannot tell whether a space goes before {right}")
    return gaps.pop()


def _render(alts: list[list[Any]], before: frozenset[str | None]) -> str:
    """The alternatives with ``_S`` between items; a group takes the space it needs inside, first."""
    out = []
    for alt in alts:
        parts, prev = [], before
        for item in alt:
            if isinstance(item, str):
                parts += ["_S", item] if _gap(prev, item) else [item]
            else:
                parts.append(f"{item[0]} {_render(item[1], prev)} {item[2]}")
            prev = _lasts(item, prev)
        out.append(" ".join(parts))
    return " | ".join(out)


def spaced_rules(rules: str) -> str:
    """Lark rules (``name: ...`` lines, continuation lines indented) with canonical spaces as ``_S``."""
    out = []
    for rule in re.split(r"\n(?=\S)", rules.strip()):
        name, body = rule.split(":", 1)
        tokens = _ITEM.findall(body)
        alts, _ = _items(tokens, 0, "")
        out.append(f"{name.strip().lstrip('?')}: {_render(alts, frozenset({None}))}")
    return "\n".join(out)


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

    @property
    def lltokenizer(self) -> Any:
        """The tokenizer as llguidance sees it."""
        return self._lltok

    def matcher(self, grammar: str) -> Any:
        """A fresh llguidance matcher for the Lark ``grammar``, or :class:`ConfigError` naming the problem."""
        return self._matcher(self._llg.LLMatcher.grammar_from_lark(grammar))

    def _matcher(self, spec: Any) -> Any:
        m = self._llg.LLMatcher(self._lltok, spec)
        if m.is_error():
            raise ConfigError(f"decoding grammar rejected by llguidance: {m.get_error()}")
        return m

    def check(self, grammar: str) -> str:
        """The llguidance grammar spec, or :class:`ConfigError` naming the problem."""
        spec = self._llg.LLMatcher.grammar_from_lark(grammar)
        self._matcher(spec)
        return str(spec)

    def generate(self, model: Any, prompt_ids: Sequence[int], grammar: str | None, *, max_new_tokens: int = 96,
                 eos_ids: Sequence[int] = (), full_head: bool = False, prefix: PromptPrefix | None = None,
                 keep: list[PromptPrefix] | None = None) -> str:
        """Greedy continuation of ``prompt_ids``; with ``grammar``, every token is one the grammar allows.

        Under a grammar only the allowed tokens' logits are computed (a few rows of the output head
        instead of all 49k: the head is a sixth of SmolLM2's weights read per token); ``full_head``
        computes them all, as a check that the choice is the same.  ``prefix`` (from
        :meth:`prompt_prefix`): when ``prompt_ids`` starts with it, its keys and values are reused.
        ``keep``: the prompt's own keys and values (all but its last token) are appended to it, a
        ``prefix`` for :meth:`nbest` on the same prompt that reads none of it again.
        """
        import llguidance.torch as lt
        import torch

        matcher = None
        bitmask = None
        if grammar is not None:
            matcher = self.matcher(grammar)
            bitmask = lt.allocate_token_bitmask(1, self._lltok.vocab_size)
        step_fn = Stepper(model, split=matcher is not None and not full_head)
        eos = set(eos_ids) | {self._lltok.eos_token}
        out: list[int] = []
        ids = list(prompt_ids)
        with torch.inference_mode():
            hidden = step_fn(_resume(step_fn, model, ids, prefix))
            for _ in range(max_new_tokens):
                step: list[int] | None
                if matcher is not None and bitmask is not None:
                    step = self.grammar_step(matcher, step_fn, hidden, bitmask, eos, max_new_tokens - len(out))
                else:
                    tok = int(torch.argmax(step_fn.logits(hidden), dim=-1))
                    step = None if tok in eos else [tok]
                if step is None:
                    break
                out += step
                if len(out) >= max_new_tokens or (matcher is not None and matcher.is_stopped()):
                    break
                hidden = step_fn(step)
        keep_prompt(keep, step_fn, model, prompt_ids)
        return str(self.tokenizer.decode(out, skip_special_tokens=True))

    def grammar_step(self, matcher: Any, step_fn: Stepper, state: Any, bitmask: Any, eos: set[int],
                     budget: int) -> list[int] | None:
        """The next greedy step under ``matcher`` (which consumes it): the best allowed token for
        ``state``, then the tokens the grammar forces after it (the rest of a name only one scene name
        starts with, a keyword), which go through the model in one call instead of one each; at most
        ``budget`` tokens.  ``None`` at EOS."""
        import llguidance.torch as lt

        lt.fill_next_token_bitmask(matcher, bitmask, 0)
        tok = step_fn.best_allowed(state, bitmask[0], self._lltok.vocab_size)
        if tok in eos or not matcher.consume_token(tok):  # the mask forbids the latter
            return None
        step = [tok]
        if not matcher.is_stopped():
            forced = [t for t in matcher.compute_ff_tokens()[: budget - 1] if t not in eos]
            step += forced[: matcher.try_consume_tokens(forced)] if forced else []
        return step

    def prompt_prefix(self, model: Any, prompt_ids: Sequence[int]) -> PromptPrefix:
        """The keys and values of ``prompt_ids`` (a prompt's fixed opening: system message, field name),
        computed once so that each :meth:`generate` starting with it pays only for the rest."""
        import torch

        step_fn = Stepper(model, split=False)
        with torch.inference_mode():
            step_fn(list(prompt_ids))
        return PromptPrefix(model, tuple(prompt_ids), step_fn.cache)

    def nbest(self, model: Any, prompt_ids: Sequence[int], grammar: str, *, beams: int = 4,
              max_new_tokens: int = 96, eos_ids: Sequence[int] = (),
              prefix: PromptPrefix | None = None) -> list[tuple[str, float]]:
        """At most ``beams`` best distinct texts the grammar allows, by beam search, best first, each with its mean
        log-probability per token (the model's distribution renormalised over the allowed tokens):
        alternatives for when the greedy answer is found wanting.  The prompt is read once and its
        keys and values shared by the beams (``prefix`` as in :meth:`generate`)."""
        import llguidance.torch as lt
        import torch

        root = self.matcher(grammar)
        eos = set(eos_ids) | {self._lltok.eos_token}
        step_fn = Stepper(model, split=True)
        bitmask = lt.allocate_token_bitmask(beams, self._lltok.vocab_size)
        ids = list(prompt_ids)
        live: list[tuple[list[int], float, Any]] = [([], 0.0, root)]  # tokens, log-probability, matcher
        done: list[tuple[list[int], float]] = []
        with torch.inference_mode():
            states = step_fn(_resume(step_fn, model, ids, prefix))
            for _ in range(max_new_tokens):
                cands = []
                for i, (_, score, m) in enumerate(live):
                    lt.fill_next_token_bitmask(m, bitmask, i)
                    allowed, logp = step_fn.allowed_logprobs(states[i:i + 1], bitmask[i], self._lltok.vocab_size)
                    top = torch.topk(logp, min(beams, logp.shape[-1]))
                    cands += [(score + float(lp), i, int(allowed[j])) for lp, j in zip(top.values, top.indices)]
                cands.sort(reverse=True)
                nxt: list[tuple[list[int], float, Any]] = []
                rows: list[int] = []
                for score, i, tok in cands:
                    toks, _, m = live[i]
                    if tok in eos:
                        done.append((toks, score))
                        continue
                    m2 = m.deep_copy()
                    if not m2.consume_token(tok):  # pragma: no cover - the mask forbids this
                        continue
                    if m2.is_stopped():  # nothing may follow: complete without an EOS token
                        done.append((toks + [tok], score))
                        continue
                    nxt.append((toks + [tok], score, m2))
                    rows.append(i)
                    if len(nxt) == beams:
                        break
                if len(done) >= beams or not nxt:
                    break
                live = nxt
                step_fn.cache.reorder_cache(torch.tensor(rows, dtype=torch.long))
                states = step_fn.batch([toks[-1] for toks, _, _ in live])
        done += [(toks, score) for toks, score, _ in live] if len(done) < beams else []
        best: dict[str, float] = {}  # one text may be spelt by several token sequences: its best score
        for s, t in sorted(((s / max(1, len(t)), t) for t, s in done), key=lambda x: -x[0]):
            best.setdefault(str(self.tokenizer.decode(t, skip_special_tokens=True)), s)
        return list(best.items())[:beams]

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

        self._lt = lt
        self._vocab = int(decoder._lltok.vocab_size)
        self.eos_id = int(decoder._lltok.eos_token if eos_id is None else eos_id)
        self.matchers: list[Any] = [None if g is None else decoder.matcher(g) for g in grammars]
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
        idx = torch.tensor(live, dtype=torch.long, device=scores.device)
        sub = scores[idx]  # a copy: masked, then written back
        mask_disallowed(sub, self._bitmask[live].to(scores.device), self._vocab)
        scores[idx] = sub
        return scores


def keep_prompt(keep: list[PromptPrefix] | None, step_fn: Stepper, model: Any, prompt_ids: Sequence[int]) -> None:
    """Append to ``keep`` the prompt's keys and values (all but its last token) from ``step_fn``'s cache,
    the answer dropped: a ``prefix`` for a beam search on the same prompt."""
    if keep is not None and len(prompt_ids) > 1 and step_fn.cache is not None:
        step_fn.crop(len(prompt_ids) - 1)
        keep.append(PromptPrefix(model, tuple(prompt_ids[:-1]), step_fn.cache))


def _resume(step_fn: Stepper, model: Any, ids: list[int], prefix: PromptPrefix | None) -> list[int]:
    """The ids still to read: when ``ids`` starts with ``prefix`` (under ``model``), its keys and values are
    copied into ``step_fn`` (the forward passes extend them in place) and only the rest is returned."""
    if prefix is not None and prefix.model is model and len(ids) > len(prefix.ids) \
            and tuple(ids[:len(prefix.ids)]) == prefix.ids:
        step_fn.cache = copy.deepcopy(prefix.cache)
        return ids[len(prefix.ids):]
    return ids


@dataclass(frozen=True)
class PromptPrefix:
    """A prompt opening's token ids and its key/value cache under ``model``."""

    model: Any
    ids: tuple[int, ...]
    cache: Any
