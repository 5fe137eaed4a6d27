"""The interpreter's word classes: a closed-class lexicon plus the scene's own names.

Open-class words (object names) come from the observed scene graph, so the
lexicon never lists benchmark objects; it lists what English uses to *talk
about* objects: determiners, quantifiers, numbers, verbs of placement,
prepositions, colour and kind words with their synonyms, drawer positions and
filler words.  Colour and kind words extend :mod:`robosr.tasks.lexicon`, so the
interpreter and the evaluator agree on the shared core.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from enum import StrEnum

from robosr.schema.graph import SceneGraph
from robosr.tasks.lexicon import COLOUR_WORDS as _BASE_COLOURS
from robosr.tasks.lexicon import KIND_WORDS as _BASE_KINDS


class Tag(StrEnum):
    """Word class of a token."""

    NAME = "name"  # a scene node, named by id or by an asset phrase
    DET = "det"  # the, a, their ...
    QUANT = "quant"  # all, every, each, any ...
    NUM = "num"  # two, 3 ...
    COLOUR = "colour"
    KIND = "kind"  # cube, mug, box, drawer, item ...
    POS = "pos"  # low / middle / high (drawers)
    LID = "lid"  # lid, lidded
    MOD = "mod"  # adjectives that do not restrict: coloured, little, empty ...
    PRON = "pron"  # it, them ...
    PREP = "prep"
    VAGUE = "vague"  # some, several, most: no definite quantity
    VERB = "verb"  # placement verbs (all mean "move")
    TOGGLE = "toggle"  # open / close at the start of a clause
    CONJ = "conj"  # and, or, comma
    EXCEPT = "except"
    REL = "rel"  # that, which, are, lying ... (introduce a location filter)
    NEG = "neg"
    PUNCT = "punct"  # clause boundary: . ; !
    FILLER = "filler"
    UNKNOWN = "unknown"


@dataclass(frozen=True, slots=True)
class Token:
    text: str
    tag: Tag
    value: str = ""  # canonical value: node id, kind, colour, relation ...
    plural: bool = False


COLOURS: dict[str, str] = dict(_BASE_COLOURS) | {
    "color": "", "colors": "", "colours": "",
    "grey": "white", "gray": "white", "scarlet": "red", "crimson": "red", "navy": "blue", "golden": "yellow",
}
COLOURS = {k: v for k, v in COLOURS.items() if v}
COLOUR_NOUNS = frozenset({"colour", "color", "colours", "colors"})

_KIND_SINGULAR: dict[str, str] = {
    "cube": "cube", "block": "cube", "brick": "cube",
    "mug": "mug", "cup": "mug",
    "box": "box", "bin": "box", "container": "box", "crate": "box", "basket": "box", "tray": "box",
    "drawer": "drawer", "layer": "drawer", "level": "drawer", "shelf": "drawer", "tier": "drawer",
    "compartment": "drawer",
    "cabinet": "cabinet", "cupboard": "cabinet", "dresser": "cabinet", "chest": "cabinet",
    "table": "table", "tabletop": "table", "desk": "table", "counter": "table",
    "book": "book", "bowl": "bowl", "plate": "plate", "dish": "plate",
    "item": "item", "object": "item", "thing": "item", "stuff": "item", "everything": "item", "anything": "item",
    "one": "item", "toy": "item", "piece": "item",
}
_IRREGULAR_PLURALS = {"boxes": "box", "shelves": "shelf", "dishes": "dish", "everything": "everything"}

KINDS: dict[str, tuple[str, bool]] = {}  # word -> (kind, plural)
for _w, _k in _KIND_SINGULAR.items():
    KINDS[_w] = (_k, _w == "everything")
    if _w not in ("everything", "anything", "stuff"):
        KINDS[_w + "s"] = (_k, True)
for _w, _s in _IRREGULAR_PLURALS.items():
    KINDS[_w] = (_KIND_SINGULAR[_s], True)
for _w, _k in _BASE_KINDS.items():  # the shared core must be covered
    KINDS.setdefault(_w, (_k, _w.endswith("s")))

CONTAINER_KINDS = frozenset({"box", "lid_box", "drawer", "cabinet", "table", "bowl", "plate"})

DRAWER_POSITIONS: dict[str, str] = {
    "low": "low", "lower": "low", "bottom": "low", "lowest": "low", "bottommost": "low", "first": "low",
    "middle": "middle", "mid": "middle", "center": "middle", "centre": "middle", "central": "middle",
    "second": "middle", "intermediate": "middle",
    "high": "high", "higher": "high", "top": "high", "upper": "high", "highest": "high", "topmost": "high",
    "uppermost": "high", "third": "high",
}

DETERMINERS = frozenset({"the", "a", "an", "this", "that", "these", "those", "its", "their", "my", "your", "our"})
QUANTIFIERS: dict[str, str] = {"all": "all", "every": "all", "each": "all", "both": "all", "entire": "all",
                               "whole": "all", "any": "any", "remaining": "all", "rest": "all"}
VAGUE_QUANTITIES = frozenset({"some", "several", "few", "most", "half", "many", "bunch", "majority", "part"})
SPATIAL_RELATION = (r"\b(?:next to|beside|besides|near|nearby|close to|behind|under|underneath|below|beneath|"
                    r"in front of|(?:to|on) the (?:left|right) of|left of|right of|above|alongside|against|around)\b")
NUMBERS: dict[str, int] = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7,
                           "eight": 8, "nine": 9, "ten": 10, "pair": 2, "couple": 2}

# Prepositions: value = relation ("in" / "on" / "to") for destinations, or a role.
PREPOSITIONS: dict[str, str] = {
    "into": "in", "in": "in", "inside": "in", "within": "in", "onto": "on", "on": "on", "upon": "on",
    "atop": "on", "across": "in", "among": "in", "amongst": "in", "between": "in", "throughout": "in", "to": "to", "toward": "to", "towards": "to", "at": "at", "from": "from", "off": "from",
    "out": "from", "of": "of", "with": "with", "by": "by", "per": "per",
}
DIRECTIONAL = frozenset({"into", "onto", "to", "toward", "towards", "inside", "upon", "atop"})

VERBS = frozenset({
    "put", "place", "move", "transfer", "bring", "drop", "stash", "store", "sort", "organise", "organize",
    "gather", "pack", "load", "carry", "relocate", "set", "deposit", "stow", "tidy", "take", "get", "shift",
    "insert", "collect", "group", "arrange", "distribute", "toss", "throw", "return", "lay", "leave", "keep",
    "stack", "pick", "grab", "fetch", "hide", "clean", "clear", "separate", "spread", "split", "file",
    "dump", "slide", "push", "lift", "make", "ensure", "deliver", "position", "rehome", "plop", "chuck", "fill",
    "stock",
})
SORTING_VERBS = frozenset({"sort", "organise", "organize", "group", "arrange", "separate", "file"})
TOGGLES: dict[str, str] = {"open": "open", "close": "closed", "shut": "closed"}
CONJUNCTIONS = frozenset({"and", "or", ",", "plus", "also", "along", "together", "as", "nor"})
EXCEPT_WORDS = frozenset({"except", "excluding", "besides", "but", "save", "apart", "other", "than", "not"})
REL_WORDS = frozenset({"that", "which", "who", "are", "is", "currently", "lying", "sitting", "resting", "standing",
                       "located", "placed", "found", "being", "presently", "now", "already", "still", "there",
                       "has", "have", "holds", "shares", "share", "contains", "carries", "bears"})
NEGATIONS = frozenset({"not", "don", "dont", "never", "no", "nothing", "none", "neither", "without", "avoid"})
PRONOUNS = frozenset({"it", "them", "they", "these", "those", "ones"})
MODIFIERS = frozenset({
    "coloured", "colored", "little", "small", "big", "large", "empty", "available", "various", "individual",
    "single", "colourful", "colorful", "loose", "scattered", "same", "own", "respective", "plastic", "wooden",
    "short", "storage", "specified", "listed", "following", "mentioned", "named", "last",
})
FILLERS = frozenset({
    "please", "kindly", "could", "would", "can", "will", "you", "me", "us", "for", "carefully", "gently",
    "quickly", "then", "up", "down", "away", "over", "here", "neatly", "properly", "just", "also", "too", "i",
    "want", "need", "like", "we", "let", "s", "go", "ahead", "robot", "should", "must", "so", "end", "finally",
    "first", "next", "afterwards", "after", "once", "done", "task", "be", "way", "right", "back", "together",
    "respectively", "accordingly", "goes", "belongs", "belong", "where", "thanks", "thank", "do", "safely", "sure",
    "lot", "how", "whatever", "simply", "again", "time", "well", "exactly", "only", "else", "other", "along",
    "somewhere", "using", "use", "am", "shall", "may", "might",
})
LID_WORDS = frozenset({"lid", "lids", "lidded", "covered", "cover"})

# Asset words: how people name the scene's non-GSR objects (the head must be in the node id,
# so these never invent objects; they only add alternative phrasings).
ASSET_SYNONYMS: dict[str, tuple[str, ...]] = {
    "ketchup": ("ketchup bottle", "bottle of ketchup", "tomato sauce", "tomato ketchup", "sauce"),
    "milk": ("milk carton", "carton of milk", "milk box", "milk bottle"),
    "popcorn": ("popcorn box", "box of popcorn", "popcorn bag", "bag of popcorn"),
    "orange_juice": ("juice", "juice box", "juice carton", "carton of orange juice", "oj"),
    "chocolate_pudding": ("pudding", "pudding cup", "chocolate pudding cup"),
    "yellow_book": ("book",),
    "black_book": ("book",),
    "porcelain_mug": ("porcelain cup", "china mug", "china cup"),
    "white_yellow_mug": ("white and yellow mug", "white and yellow cup", "white yellow cup"),
    "red_coffee_mug": ("coffee mug", "red coffee cup", "coffee cup"),
    "plate": ("dish",),
    "red_bowl": ("bowl",),
    "short_cabinet": ("cabinet", "cupboard", "drawer cabinet", "chest of drawers", "dresser"),
}


_CONTRACTIONS = {"d": "would", "ll": "will", "re": "are", "m": "am", "ve": "have"}


def tokenize(text: str) -> list[str]:
    """Lower-case word and punctuation tokens; dashes and apostrophes split words, ``_``/``/`` do not."""
    s = text.lower().replace("’", "'").replace("—", " , ").replace("–", " , ")
    s = re.sub(r"n't\b", " not", s)
    s = re.sub(r"'(d|ll|re|m|ve)\b", lambda m: " " + _CONTRACTIONS[m.group(1)], s)
    s = re.sub(r"'s\b", "", s)
    s = s.replace("'", " ")
    s = re.sub(r"(?<=\w)-(?=\w)", " ", s)
    return re.findall(r"[a-z0-9]+(?:[_/][a-z0-9]+)*|[,;.!?:]", s)


def scene_phrases(graph: SceneGraph) -> dict[tuple[str, ...], str]:
    """Word sequences that name one node of ``graph`` (ambiguous phrases are dropped).

    GSR-coded names (``red_cube3``, ``blue_box``, ``short_cabinet/drawer_low``) are matched as
    single tokens elsewhere; here asset ids (``orange_juice``) become phrases (``orange juice``)
    plus their synonyms, so "the juice" or "the bottle of ketchup" name the node.
    """
    cands: dict[tuple[str, ...], set[str]] = {}
    for node in graph.nodes:
        family = node.attr("family") or ""
        if node.category in ("table", "drawer") or re.fullmatch(r"[a-z]+_(cube|mug)\d+|[a-z]+_(lid_)?box", node.id):
            continue
        if family and family != node.id:
            continue
        phrases = [node.id.replace("_", " ")] + list(ASSET_SYNONYMS.get(node.id, ()))
        for p in phrases:
            words = tuple(p.split())
            if len(words) == 1 and words[0] in KINDS:
                continue  # a bare kind word ("plate", "book") stays a kind: it selects by category
            cands.setdefault(words, set()).add(node.id)
            if len(words) == 1 and not words[0].endswith("s"):
                cands.setdefault((words[0] + "s",), set()).add(node.id)
    return {w: next(iter(ids)) for w, ids in cands.items() if len(ids) == 1}
