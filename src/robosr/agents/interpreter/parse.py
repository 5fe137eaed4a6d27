"""Shallow syntax of a placement instruction: cues, clauses, role groups and noun phrases.

The parse is deliberately shallow (imperatives about moving things are short):
grouping cues ("by colour", "corresponding", "different") are found and cut
out first, the rest is split into clauses, each clause into *groups* opened by
a verb (objects), a preposition (destination / filter / source) or an
"except" word, and each group into conjoined noun phrases.  Meaning is
assigned later by :mod:`robosr.agents.interpreter.interpret` against the scene.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from enum import StrEnum

from robosr.agents.interpreter.lexicon import (
    COLOUR_NOUNS,
    COLOURS,
    CONJUNCTIONS,
    DETERMINERS,
    DIRECTIONAL,
    DRAWER_POSITIONS,
    FILLERS,
    KINDS,
    LID_WORDS,
    MODIFIERS,
    NEGATIONS,
    NUMBERS,
    PREPOSITIONS,
    PRONOUNS,
    QUANTIFIERS,
    REL_WORDS,
    SORTING_VERBS,
    SPATIAL_RELATION,
    TOGGLES,
    VAGUE_QUANTITIES,
    VERBS,
    Tag,
    Token,
    scene_phrases,
    tokenize,
)
from robosr.schema.graph import SceneGraph


class Cue(StrEnum):
    """Sentence-level grouping cues."""

    COLOUR_MATCH = "colour_match"  # each object into the container of its own colour
    COLOUR_GROUPS = "colour_groups"  # one colour per container
    DISTINCT = "distinct"  # each object (group) into a different container
    SORTING_VERB = "sorting_verb"  # sort / organise / group: implies a criterion


_C = r"colou?rs?"
_CUES: tuple[tuple[Cue, str], ...] = (
    (Cue.COLOUR_GROUPS, rf"\b(?:one|a|single|each|every|1) (?:single )?{_C} (?:per|for each|for every|in each|in every) "
                        r"(?:[a-z_/]+ ){0,3}(?:drawer|layer|level|shelf|tier|compartment|box|bin|container)(?:e?s)?\b"),
    (Cue.COLOUR_GROUPS, r"\b(?:one|a|single|each|1) (?:single )?(?:drawer|layer|level|shelf|tier|compartment|box|bin|"
                        rf"container) (?:per|for each|for every) {_C}\b"),
    (Cue.COLOUR_GROUPS, rf"\b(?:(?:sorted|grouped|organi[sz]ed|separated|arranged|split) )?(?:by|per|according to|"
                        rf"based on|in terms of) (?:their |its |the |the object s |object )?{_C}\b"),
    (Cue.COLOUR_GROUPS, rf"\b{_C} by {_C}\b|\beach {_C}\b|\b{_C} (?:coded|wise|sorted|grouped|separated)\b"),
    (Cue.COLOUR_GROUPS, r"\bso (?:that )?each (?:drawer|layer|level|shelf|box|bin|container) (?:only )?(?:holds|has|contains|gets|"
                        rf"keeps) (?:a |one |only one |just one )?(?:single |different )?{_C}\b"),
    (Cue.COLOUR_GROUPS, rf"\b(?:a|one) (?:different|single|separate) {_C} (?:in|per|for) (?:each|every) "
                        r"(?:drawer|layer|level|shelf|box|bin|container)\b"),
    (Cue.COLOUR_MATCH, r"\bso that (?:each|every|all) (?:one|item|object|thing|of them )?\s?(?:ends? up|goes|go|lands?|"
                       r"is|are|sits?|winds? up)\b"),  # a purpose clause that only restates the destination
    (Cue.COLOUR_MATCH, rf"\b(?:corresponding|matching|respective|correspondingly)(?: {_C}(?:ed)?)?\b"),
    (Cue.COLOUR_MATCH, rf"\bof (?:the )?same {_C}\b|\b(?:same|like|identical) {_C}(?:ed)?\b"),
    (Cue.COLOUR_MATCH, rf"\b{_C} (?:matched|matching|coordinated)\b|\bthat match(?:es)? (?:their|its|the) {_C}\b"),
    (Cue.COLOUR_MATCH, rf"\bwhose {_C} match(?:es)?\b|\bmatch(?:ing)? (?:their|its) (?:own )?{_C}\b"),
    (Cue.COLOUR_MATCH, rf"\b(?:of|in) (?:their|its) (?:own )?{_C}\b|\b(?:their|its) (?:own )?{_C}(?:ed)?\b"),
    (Cue.DISTINCT, r"\b(?:different|distinct|individual|unique|own)\b|\bseparate(?! (?:the|them|all|each|every)\b)"),
    (Cue.DISTINCT, r"\bone (?:item |object |thing )?(?:per|in each|for each|in every) (?:drawer|layer|level|shelf|"
                   r"tier|compartment|box|bin|container)?s?\b"),
)

_MULTIWORD: tuple[tuple[tuple[str, ...], Token], ...] = (
    (("with", "the", "exception", "of"), Token("except", Tag.EXCEPT)),
    (("on", "top", "of"), Token("onto", Tag.PREP, "on")),
    (("out", "of"), Token("from", Tag.PREP, "from")),
    (("off", "of"), Token("from", Tag.PREP, "from")),
    (("away", "from"), Token("from", Tag.PREP, "from")),
    (("inside", "of"), Token("inside", Tag.PREP, "in")),
    (("in", "to"), Token("into", Tag.PREP, "in")),
    (("on", "to"), Token("onto", Tag.PREP, "on")),
    (("except", "for"), Token("except", Tag.EXCEPT)),
    (("but", "not"), Token("except", Tag.EXCEPT)),
    (("other", "than"), Token("except", Tag.EXCEPT)),
    (("apart", "from"), Token("except", Tag.EXCEPT)),
    (("aside", "from"), Token("except", Tag.EXCEPT)),
    (("save", "for"), Token("except", Tag.EXCEPT)),
    (("not", "including"), Token("except", Tag.EXCEPT)),
    (("leaving", "out"), Token("except", Tag.EXCEPT)),
    (("as", "well", "as"), Token("and", Tag.CONJ)),
    (("along", "with"), Token("and", Tag.CONJ)),
    (("together", "with"), Token("and", Tag.CONJ)),
    (("pick", "up"), Token("pick", Tag.VERB)),
    (("and", "then"), Token(".", Tag.PUNCT)),
    (("after", "that"), Token(".", Tag.PUNCT)),
    (("with", "a", "lid"), Token("lid", Tag.LID)),
    (("with", "the", "lid"), Token("lid", Tag.LID)),
    (("with", "its", "lid"), Token("lid", Tag.LID)),
    (("with", "lid"), Token("lid", Tag.LID)),
    (("with", "a", "cover"), Token("lid", Tag.LID)),
    (("a", "pair", "of"), Token("two", Tag.NUM, "2")),
    (("a", "couple", "of"), Token("two", Tag.NUM, "2")),
)


@dataclass(frozen=True, slots=True)
class NounPhrase:
    words: tuple[str, ...]
    names: tuple[str, ...] = ()
    kinds: tuple[str, ...] = ()
    colours: tuple[str, ...] = ()
    positions: tuple[str, ...] = ()
    lid: bool = False
    quant: str = ""  # all | any | def | ""
    count: int | None = None
    plural: bool = False
    pronoun: bool = False
    possessive: bool = False  # its / their: anaphoric to the distribution ("in its own drawer")
    unknown_head: str | None = None
    ignored: tuple[str, ...] = ()

    @property
    def has_head(self) -> bool:
        return bool(self.names or self.kinds or self.pronoun)

    @property
    def text(self) -> str:
        return " ".join(self.words)


@dataclass(frozen=True, slots=True)
class Group:
    """A run of noun phrases with one role: ``object``, ``except`` or a preposition's relation."""

    role: str  # object | except | in | on | to | at | from | of
    prep: str = ""
    directional: bool = False
    filter_mark: bool = False  # introduced by "that are" / "lying" ...: a location filter
    phrases: tuple[NounPhrase, ...] = ()
    disjunctive: bool = False  # phrases joined by "or" only ("the blue box or the red box")

    @property
    def text(self) -> str:
        return (" or " if self.disjunctive else " and ").join(p.text for p in self.phrases)


@dataclass(frozen=True, slots=True)
class Clause:
    groups: tuple[Group, ...]
    toggle: str | None = None  # "open" / "closed" for open/close clauses
    verbs: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class Parse:
    cues: frozenset[Cue]
    clauses: tuple[Clause, ...]
    negations: tuple[str, ...] = ()
    vague: tuple[str, ...] = ()  # indefinite quantities ("some", "most")
    spatial: tuple[str, ...] = ()  # spatial relations the world model does not have ("next to", "under")
    cue_text: tuple[str, ...] = ()
    tokens: tuple[Token, ...] = field(default=(), repr=False)

    @property
    def implicit_target(self) -> str | None:
        """A container kind named only inside a cue ("using one drawer per colour"), else None."""
        for text in self.cue_text:
            for w in text.split():
                if w in KINDS and KINDS[w][0] in ("drawer", "box"):
                    return KINDS[w][0]
        return None


def _expand_names(words: list[str], graph: SceneGraph) -> list[str | Token]:
    """Scene ids (``red_cube1``, ``drawer_low``) become NAME tokens; other ``a_b`` words split."""
    ids = set(graph.ids)
    suffix: dict[str, list[str]] = {}
    for nid in graph.ids:
        if "/" in nid:
            suffix.setdefault(nid.rsplit("/", 1)[1], []).append(nid)
    out: list[str | Token] = []
    for w in words:
        if "_" not in w and "/" not in w:
            out.append(w)
        elif w in ids:
            out.append(Token(w, Tag.NAME, w))
        elif len(suffix.get(w, ())) == 1:
            out.append(Token(w, Tag.NAME, suffix[w][0]))
        elif w.endswith("s") and w[:-1] in ids:
            out.append(Token(w, Tag.NAME, w[:-1], plural=True))
        else:
            out.extend(p for p in re.split(r"[_/]+", w) if p)
    return out


def _find_cues(items: list[str | Token]) -> tuple[list[str | Token], set[Cue], list[str]]:
    """Cut grouping-cue spans out of the word list (names are opaque)."""
    placeholder = [it.text if isinstance(it, Token) else it for it in items]
    keep = [True] * len(items)
    cues: set[Cue] = set()
    found: list[str] = []
    # character offset of each item in the joined text
    starts, pos = [], 0
    for w in placeholder:
        starts.append(pos)
        pos += len(w) + 1
    text = " ".join(placeholder)
    for cue, pattern in _CUES:
        for m in re.finditer(pattern, text):
            span = [i for i, s in enumerate(starts) if m.start() <= s < m.end() and keep[i]]
            if not span:
                continue
            cues.add(cue)
            found.append(m.group(0).strip())
            for i in span:
                keep[i] = False
    return [it for it, k in zip(items, keep, strict=True) if k], cues, found


def _match_phrases(items: list[str | Token], graph: SceneGraph) -> list[str | Token]:
    phrases = scene_phrases(graph)
    longest = max((len(p) for p in phrases), default=0)
    out: list[str | Token] = []
    i = 0
    while i < len(items):
        hit = None
        for n in range(min(longest, len(items) - i), 0, -1):
            window = items[i:i + n]
            if any(isinstance(w, Token) for w in window):
                continue
            key = tuple(w for w in window if isinstance(w, str))
            if key in phrases:
                hit = (n, phrases[key], key)
                break
        if hit is None:
            out.append(items[i])
            i += 1
        else:
            n, nid, key = hit
            out.append(Token(" ".join(key), Tag.NAME, nid))
            i += n
    return out


def _classify(items: list[str | Token]) -> list[Token]:
    toks: list[Token] = []
    i = 0
    while i < len(items):
        it = items[i]
        if isinstance(it, Token):
            toks.append(it)
            i += 1
            continue
        multi = None
        for words, tok in _MULTIWORD:
            window = items[i:i + len(words)]
            if len(window) == len(words) and all(isinstance(w, str) for w in window) and tuple(window) == words:
                multi = (len(words), tok)
                break
        if multi is not None:
            toks.append(multi[1])
            i += multi[0]
            continue
        toks.append(_word_token(it, items[i + 1] if i + 1 < len(items) else None, toks[-1] if toks else None))
        i += 1
    return toks


def _word_token(w: str, nxt: str | Token | None, prev: Token | None) -> Token:
    nxt_w = nxt.text if isinstance(nxt, Token) else nxt
    if w in ",":
        return Token(w, Tag.CONJ)
    if w in ".;!?:":
        return Token(w, Tag.PUNCT)
    if w in TOGGLES and (prev is None or prev.tag in (Tag.PUNCT, Tag.CONJ, Tag.FILLER)):
        return Token(w, Tag.TOGGLE, TOGGLES[w])
    if w in TOGGLES or w in ("opened", "closed", "shut"):
        return Token(w, Tag.MOD)
    if w in COLOURS:
        return Token(w, Tag.COLOUR, COLOURS[w])
    if w in DRAWER_POSITIONS and (w not in ("first", "second", "third")
                                  or (nxt_w is not None and (nxt_w in KINDS or nxt_w in DRAWER_POSITIONS))):
        return Token(w, Tag.POS, DRAWER_POSITIONS[w])
    if w in LID_WORDS:
        return Token(w, Tag.LID)
    if w == "one" and nxt_w is not None and (nxt_w in KINDS or nxt_w in COLOURS or nxt_w in DETERMINERS):
        return Token(w, Tag.NUM, "1")
    if w in KINDS:
        kind, plural = KINDS[w]
        return Token(w, Tag.KIND, kind, plural)
    if w in NUMBERS:
        return Token(w, Tag.NUM, str(NUMBERS[w]))
    if w.isdigit():
        return Token(w, Tag.NUM, w)
    if w in VAGUE_QUANTITIES:
        return Token(w, Tag.VAGUE)
    if w in QUANTIFIERS:
        return Token(w, Tag.QUANT, QUANTIFIERS[w])
    if w in DETERMINERS:
        return Token(w, Tag.DET, "any" if w in ("a", "an") else "def")
    if w in PREPOSITIONS:
        return Token(w, Tag.PREP, PREPOSITIONS[w])
    if w in VERBS or _verb_stem(w):
        return Token(w, Tag.VERB)
    if w in ("and", "or", "plus", "nor"):
        return Token(w, Tag.CONJ)
    if w in ("except", "excluding", "but"):
        return Token(w, Tag.EXCEPT)
    if w in NEGATIONS:
        return Token(w, Tag.NEG)
    if w in PRONOUNS:
        return Token(w, Tag.PRON)
    if w in REL_WORDS:
        return Token(w, Tag.REL)
    if w in MODIFIERS or w in COLOUR_NOUNS:
        return Token(w, Tag.MOD)
    if w in FILLERS or w in CONJUNCTIONS:
        return Token(w, Tag.FILLER)
    return Token(w, Tag.UNKNOWN)


def _verb_stem(w: str) -> bool:
    """Inflected placement verbs: stashed, placed, moving, dropped, carries."""
    for suffix in ("ed", "d", "ing", "s", "es"):
        if w.endswith(suffix) and len(w) > len(suffix) + 2:
            stem = w[: -len(suffix)]
            if stem in VERBS or stem + "e" in VERBS or (len(stem) > 3 and stem[-1] == stem[-2] and stem[:-1] in VERBS):
                return True
    return False


def _phrase(tokens: list[Token]) -> NounPhrase | None:
    words = tuple(t.text for t in tokens)
    names, kinds, colours, positions, ignored = [], [], [], [], []
    lid = pronoun = possessive = False
    quant = ""
    count: int | None = None
    plural = False
    unknown: list[str] = []
    for t in tokens:
        if t.tag is Tag.NAME:
            names.append(t.value)
            plural = plural or t.plural
        elif t.tag is Tag.KIND:
            kinds.append(t.value)
            plural = t.plural
        elif t.tag is Tag.COLOUR:
            colours.append(t.value)
        elif t.tag is Tag.POS:
            positions.append(t.value)
        elif t.tag is Tag.LID:
            lid = True
        elif t.tag is Tag.PRON:
            pronoun = True
            plural = plural or t.text != "it"
        elif t.tag is Tag.QUANT:
            quant = quant or t.value
        elif t.tag is Tag.NUM:
            count = int(t.value)
        elif t.tag is Tag.DET:
            quant = quant or t.value
            possessive = possessive or t.text in ("its", "their")
        elif t.tag is Tag.UNKNOWN:
            unknown.append(t.text)
        elif t.tag in (Tag.MOD, Tag.FILLER, Tag.REL):
            ignored.append(t.text)
    if positions and kinds and all(k == "item" for k in kinds) and words[-1] in ("one", "ones"):
        kinds = ["drawer"]  # "the bottom one": position words only describe drawers
    pronoun = pronoun and not (names or kinds)  # "the box with the same colour as it": 'it' is not the head
    if not (names or kinds or colours or positions or pronoun or unknown or lid or count is not None):
        return None
    # An unknown word anywhere in a noun phrase may restrict it ("the heavy cubes"): never ignore it.
    head = unknown[-1] if unknown else None
    if count is not None and count > 1:
        plural = True
    return NounPhrase(words, tuple(names), tuple(kinds), tuple(colours), tuple(positions), lid, quant, count, plural,
                      pronoun, possessive, head, tuple(ignored))


def _group(role: str, prep: str, directional: bool, filter_mark: bool, tokens: list[Token]) -> Group | None:
    chunks: list[list[Token]] = [[]]
    conj: set[str] = set()
    for t in tokens:
        if t.tag is Tag.CONJ:
            if chunks[-1]:
                conj.add(t.text)
            chunks.append([])
        else:
            chunks[-1].append(t)
    phrases = [p for c in chunks if (p := _phrase(c)) is not None]
    if not phrases:
        return None
    # "red and yellow cubes": a head-less phrase takes the head of the next one that has one.
    fixed: list[NounPhrase] = []
    for i, p in enumerate(phrases):
        if not p.has_head and p.unknown_head is None:
            nxt = next((q for q in phrases[i + 1:] if q.kinds), None)
            kinds = nxt.kinds if nxt is not None else (("drawer",) if p.positions else ("item",))
            p = NounPhrase(p.words, p.names, kinds, p.colours, p.positions, p.lid, p.quant, p.count,
                           p.plural or (nxt.plural if nxt else False), p.pronoun, p.possessive, None, p.ignored)
        fixed.append(p)
    # "all the mugs and cubes": later phrases without a quantifier share the first one's "all".
    first_q = fixed[0].quant
    if first_q == "all":
        fixed = [p if p.quant or p.names else NounPhrase(p.words, p.names, p.kinds, p.colours, p.positions, p.lid,
                                                         "all", p.count, True, p.pronoun, p.possessive,
                                                         p.unknown_head, p.ignored) for p in fixed]
    return Group(role, prep, directional, filter_mark, tuple(fixed), disjunctive=conj <= {"or", "nor", ","} and "or" in conj)


def _clause(tokens: list[Token]) -> Clause | None:
    groups: list[Group] = []
    toggle = None
    verbs: list[str] = []
    role, prep, directional, filter_mark = "object", "", False, False
    current: list[Token] = []
    pending_filter = False

    def close() -> None:
        nonlocal current
        g = _group(role, prep, directional, filter_mark, current)
        if g is not None:
            groups.append(g)
        current = []

    for i, t in enumerate(tokens):
        nxt = tokens[i + 1] if i + 1 < len(tokens) else None
        if t.tag is Tag.TOGGLE and toggle is None and not groups and not any(c.tag is not Tag.FILLER for c in current):
            toggle = t.value
            current = []
        elif t.tag is Tag.VERB:
            verbs.append(t.text)
            if not groups and all(c.tag in (Tag.FILLER, Tag.UNKNOWN, Tag.REL) for c in current):
                current = []  # a preamble before the verb ("would you mind ..."), not a noun phrase
            close()
            role, prep, directional, filter_mark = "object", "", False, False
        elif t.tag is Tag.PREP:
            if t.value == "of" and role in ("object", "except") and all(
                    c.tag in (Tag.QUANT, Tag.NUM, Tag.DET, Tag.FILLER, Tag.MOD) or c.text in ("one", "ones")
                    for c in current):
                # partitive: "all of the cubes", "two of the mugs", "one of the cups", "every last one of ..."
                has_all = any(c.tag is Tag.QUANT and c.value == "all" for c in current)
                current = [c for c in current if c.text not in ("one", "ones")] + (
                    [] if has_all or not any(c.text == "one" for c in current) else [Token("one", Tag.NUM, "1")])
                continue
            if t.value == "to" and nxt is not None and nxt.tag is Tag.VERB:
                continue  # infinitive "to": "use the drawers to sort ..."
            if t.value in ("by", "per"):
                current.append(Token(t.text, Tag.FILLER))
                continue
            close()
            role, prep, directional = t.value, t.text, t.text in DIRECTIONAL
            filter_mark, pending_filter = pending_filter, False
        elif t.tag is Tag.EXCEPT:
            close()
            role, prep, directional, filter_mark = "except", t.text, False, False
        elif (t.tag is Tag.REL and not current and groups) or (t.tag is Tag.REL and current and role == "object"):
            pending_filter = True
        else:
            current.append(t)
    close()
    if not groups and toggle is None:
        return None
    return Clause(tuple(groups), toggle, tuple(verbs))


def parse(text: str, graph: SceneGraph) -> Parse:
    """Parse ``text`` against the names of ``graph``."""
    words = tokenize(text)
    spatial = tuple(m.group(0) for m in re.finditer(SPATIAL_RELATION, " ".join(words)))
    items = _expand_names(words, graph)
    items, cues, found = _find_cues(items)
    items = _match_phrases(items, graph)
    tokens = _classify(items)
    negations = tuple(t.text for t in tokens if t.tag is Tag.NEG)
    clause_tokens: list[list[Token]] = [[]]
    for i, t in enumerate(tokens):
        nxt = tokens[i + 1] if i + 1 < len(tokens) else None
        if t.tag is Tag.PUNCT or (t.tag is Tag.FILLER and t.text == "then"):
            clause_tokens.append([])
        elif (t.tag is Tag.CONJ and nxt is not None and (nxt.tag in (Tag.VERB, Tag.TOGGLE) or nxt.text in TOGGLES)
              and any(c.tag in (Tag.VERB, Tag.TOGGLE) for c in clause_tokens[-1])):
            clause_tokens.append([])  # "pick up X and put it in Y": a second verb starts a second clause
        else:
            clause_tokens[-1].append(t)
    clauses = tuple(c for ts in clause_tokens if ts and (c := _clause(ts)) is not None)
    if any(v in SORTING_VERBS for c in clauses for v in c.verbs):
        cues.add(Cue.SORTING_VERB)
    vague = tuple(t.text for t in tokens if t.tag is Tag.VAGUE)
    return Parse(frozenset(cues), clauses, negations, vague, spatial, tuple(found), tuple(tokens))
