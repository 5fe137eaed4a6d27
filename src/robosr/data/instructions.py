"""A compositional grammar of instructions: noun phrases x destinations x constructions x noise.

An instruction is generated from a *frame* (what to move where, as scene names) by choosing, each at
random and independently: how the objects are referred to (kind, colour + kind, names, numbers, set
phrases, exclusions, synonyms), how the destination is referred to (name, colour + noun, drawer
position), a sentence *construction* (imperative, modal request, declarative, question, passive,
pronoun reference back to an earlier phrase, relative clause, fronted destination...) and surface
noise (casing, punctuation, filler words, small typos).  Every choice is recorded, so a sample knows
its construction and a split can hold constructions out.

``HELD_OUT_CONSTRUCTIONS`` never appear in training data (their samples go to ``test`` with
``heldout = "construction"``) and nothing in the rule parser is written for them.  They are chosen
to test structure the training data never shows, not vocabulary: the container as the subject
("the blue box should contain the red cubes", "let the tray hold ..."; not "fill the tray with
...", which the rule parser has always read), clefts ("it's the red cubes that go in ..."), and a
subordinate clause that names the objects before a pronoun ("once you have the red cubes, drop them
in ...").  Passive voice, relative clauses and ordinal drawer references are trained on (the issue
asks training to cover them).
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from dataclasses import dataclass

from robosr.schema.graph import SceneGraph

# held out for evaluation only (see the module docstring)
HELD_OUT_CONSTRUCTIONS = ("container_subject", "cleft", "subordinate_clause")

KIND_WORDS = {"cube": ("cube", "block"), "mug": ("mug", "cup"), "book": ("book",), "item": ("item", "thing")}
PLURAL = {"cube": "cubes", "block": "blocks", "mug": "mugs", "cup": "cups", "book": "books", "item": "items",
          "thing": "things", "object": "objects"}
BOX_NOUNS = ("box", "basket", "tray", "tub", "bin", "crate", "container")
LID_BOX_NOUNS = ("lid box", "lidded box")
DRAWER_NOUNS = ("drawer", "layer", "compartment")
POSITION_WORDS = {"low": ("bottom", "lowest", "lower", "low"), "middle": ("middle", "centre", "center"),
                  "high": ("top", "highest", "upper", "high")}
ORDINAL = {"low": ("first drawer from the bottom", "third drawer from the top"),
           "middle": ("second drawer from the bottom", "second drawer from the top"),
           "high": ("first drawer from the top", "third drawer from the bottom")}
ITEM_WORDS = {"yellow_book": ("book", "yellow book"), "orange_juice": ("orange juice", "juice"),
              "chocolate_pudding": ("chocolate pudding", "pudding"), "milk": ("milk", "milk carton"),
              "popcorn": ("popcorn",), "ketchup": ("ketchup", "ketchup bottle")}
NUMBERS = ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten")
PUT = ("put", "place", "move", "set", "drop", "transfer", "stick", "stash", "stow", "pack", "load", "tuck",
       "shift", "relocate", "bring", "carry", "store", "deposit", "toss", "pop", "get")
PUT_PAST = {"put": "put", "place": "placed", "move": "moved", "set": "set", "drop": "dropped",
            "transfer": "transferred", "stick": "stuck", "stash": "stashed", "stow": "stowed", "pack": "packed",
            "load": "loaded", "tuck": "tucked", "shift": "shifted", "relocate": "relocated", "bring": "brought",
            "carry": "carried", "store": "stored", "deposit": "deposited", "toss": "tossed", "pop": "popped",
            "get": "gotten"}
PUT_ING = {"put": "putting", "set": "setting", "drop": "dropping", "stick": "sticking", "stash": "stashing",
           "shift": "shifting", "toss": "tossing", "pop": "popping", "get": "getting", "carry": "carrying"}


def gerund(verb: str) -> str:
    return PUT_ING.get(verb) or (verb[:-1] + "ing" if verb.endswith("e") else verb + "ing")
FILLERS = ("please", "kindly", "ok,", "okay so", "hey robot,", "now", "alright,", "um,", "so,", "right,",
           "next,", "robot,", "hi,", "quick one:", "for me,", "go ahead and")


@dataclass(frozen=True, slots=True)
class Phrase:
    text: str
    plural: bool


def _join(items: Sequence[str], rng: random.Random) -> str:
    if len(items) == 1:
        return items[0]
    conj = rng.choice((" and ", " and ", " as well as ", " plus "))
    sep = ", " if rng.random() < 0.8 else " "
    return sep.join(items[:-1]) + ("," if len(items) > 2 and rng.random() < 0.5 else "") + conj + items[-1]


def kind_word(kind: str, rng: random.Random, plural: bool) -> str:
    w = rng.choice(KIND_WORDS.get(kind, (kind.replace("_", " "),)))
    return PLURAL.get(w, w + "s") if plural else w


def objects_phrase(spec: tuple[str, ...], graph: SceneGraph, count: int, rng: random.Random,
                   relative: bool = False) -> Phrase:
    """``spec``: ("kind", k) | ("colour", c, k) | ("names", n1, ...) | ("kinds", k1, k2) | ("but", c, k)."""
    tag = spec[0]
    if tag == "names":
        words = []
        for n in spec[1:]:
            opts = ITEM_WORDS.get(n, (n.replace("_", " "), n))
            w = rng.choice((*opts, n)) if rng.random() < 0.3 else rng.choice(opts)
            words.append(("the " if rng.random() < 0.7 else "") + w)
        return Phrase(_join(words, rng), len(words) > 1)
    det = rng.choice(("all the", "all", "every", "the", "all of the", "each", "each of the"))
    if count > 1 and rng.random() < 0.25:
        det = rng.choice(("the", "all", "all the", "the")) + " " + (NUMBERS[count] if count < len(NUMBERS) and
                                                                   rng.random() < 0.7 else str(count))
    plural = det not in ("every", "each")
    if tag == "kinds":
        kinds = [kind_word(k, rng, plural) for k in spec[1:]]
        if rng.random() < 0.5:
            kinds.reverse()
        return Phrase(f"{det} {' and '.join(kinds)}", True)
    if tag == "but":
        colour, kind = spec[1], spec[2]
        k = kind_word(kind, rng, True)
        det = rng.choice(("all the", "all", "the"))
        how = rng.choice((f"except the {colour} ones", f"apart from the {colour} ones", f"but not the {colour} ones",
                          f"other than the {colour} ones"))
        return Phrase(f"{det} {k} {how}", True)
    kind = spec[-1]
    k = kind_word(kind, rng, plural)
    if tag == "kind":
        return Phrase(f"{det} {k}", plural)
    colour = spec[1]
    if relative:
        rel = rng.choice(("that are", "which are", "that are coloured", "whose colour is"))
        if not plural:
            rel = rel.replace("are", "is")
        return Phrase(f"{det} {k} {rel} {colour}", plural)
    if rng.random() < 0.08 and plural:  # the benchmark's own style: red_cubes
        return Phrase(f"{det} {colour}_{PLURAL.get(kind, kind + 's')}", True)
    return Phrase(f"{det} {colour} {k}", plural)


def dest_phrase(target: str, graph: SceneGraph, rng: random.Random, ordinal: bool = False) -> str:
    node = graph.node(target)
    short = target.rsplit("/", 1)[-1]
    if node.category == "drawer":
        pos = short.rsplit("_", 1)[-1]
        if ordinal:
            return "the " + rng.choice(ORDINAL[pos])
        if rng.random() < 0.2:
            return short
        noun = rng.choice(DRAWER_NOUNS)
        tail = rng.choice(("", "", " of the cabinet", " in the cabinet"))
        return f"the {rng.choice(POSITION_WORDS[pos])} {noun}{tail}"
    if node.category in ("box", "lid_box") and node.colours:
        colour = node.colours[0]
        same_colour = [n for n in graph.nodes if n.category in ("box", "lid_box") and n.colours[:1] == (colour,)]
        if rng.random() < 0.2:
            return target
        if node.category == "lid_box":
            return f"the {colour} {rng.choice(LID_BOX_NOUNS)}"
        if len(same_colour) > 1:
            return rng.choice((target, f"the {colour} box without a lid", f"the open {colour} box"))
        return f"the {colour} {rng.choice(BOX_NOUNS)}"
    if target == "table":
        return "the table"
    return "the " + target.replace("_", " ") if rng.random() < 0.5 else target


def preposition(target: str, graph: SceneGraph, rng: random.Random) -> str:
    if graph.node(target).affordances.container:
        return rng.choice(("into", "in", "inside", "into", "in"))
    return rng.choice(("on", "onto", "on top of"))


# -- constructions ------------------------------------------------------------------------------------------------
def construct(construction: str, objs: Phrase, dest: str, prep: str, rng: random.Random) -> str:
    """One sentence moving ``objs`` ``prep`` ``dest`` in the given construction."""
    v = rng.choice(PUT)
    o, d = objs.text, dest
    be = "are" if objs.plural else "is"
    them = "them" if objs.plural else "it"
    if construction == "imperative":
        return f"{v} {o} {prep} {d}"
    if construction == "modal_request":
        return rng.choice(("could you", "can you", "would you", "could you please", "will you")) + f" {v} {o} {prep} {d}?"
    if construction == "declarative_want":
        return rng.choice(("i want", "i'd like", "i need", "i would like")) + f" {o} {prep} {d}"
    if construction == "declarative_should":
        how = rng.choice(("should end up", "need to be", "must be", "have to be", "belong")) \
            if objs.plural else rng.choice(("should end up", "needs to be", "must be", "has to be", "belongs"))
        return f"{o} {how} {prep} {d}"
    if construction == "question":
        return rng.choice((f"how about putting {o} {prep} {d}?", f"why don't you {v} {o} {prep} {d}?",
                           f"can {o} go {prep} {d}?"))
    if construction == "pronoun_reference":
        pick = rng.choice(("take", "grab", "pick up", "collect", "get"))
        return rng.choice((f"{pick} {o} and {v} {them} {prep} {d}", f"{pick} {o}, then {v} {them} {prep} {d}",
                           f"{o}: {v} {them} {prep} {d}"))
    if construction == "fronted_destination":
        return f"{prep} {d}, {v} {o}"
    if construction == "goal_statement":
        return rng.choice((f"the goal is to have {o} {prep} {d}", f"your task is to {v} {o} {prep} {d}",
                           f"task: {v} {o} {prep} {d}", f"make sure {o} {be} {prep} {d}",
                           f"ensure that {o} end up {prep} {d}" if objs.plural else f"ensure that {o} ends up {prep} {d}",
                           f"what i need is {o} {prep} {d}", f"target state: {o} {prep} {d}"))
    if construction == "polite_indirect":
        return rng.choice((f"i'd appreciate it if you could {v} {o} {prep} {d}", f"would you mind {gerund(v)} {o} {prep} {d}?",
                           f"it would be great if you {v} {o} {prep} {d}", f"do me a favour and {v} {o} {prep} {d}",
                           f"if you could {v} {o} {prep} {d}, that would help", f"let's {v} {o} {prep} {d}",
                           f"time to {v} {o} {prep} {d}", f"go and {v} {o} {prep} {d}"))
    if construction == "purpose_clause":
        end = rng.choice(("end up", "are", "sit", "wind up")) if objs.plural else rng.choice(("ends up", "is", "sits"))
        they = "they" if objs.plural else "it"
        return rng.choice((f"{v} {o} so that {they} {end} {prep} {d}", f"{v} {o} around until {they} {end} {prep} {d}",
                           f"tidy up: {o} {prep} {d}", f"{o} -> {d}", f"{o} go {prep} {d}" if objs.plural
                           else f"{o} goes {prep} {d}"))
    if construction == "passive":
        past = PUT_PAST[v]
        return rng.choice((f"{o} {be} to be {past} {prep} {d}", f"have {o} {past} {prep} {d}",
                           f"{o} should be {past} {prep} {d}", f"{o} {be} to get {past} {prep} {d}"))
    # -- held out (HELD_OUT_CONSTRUCTIONS): only ever in test rows --
    if construction == "container_subject":
        holds = rng.choice(("contain", "hold", "have", "end up holding", "end up with"))
        return rng.choice((f"{d} should {holds} {o}", f"i want {d} to {holds} {o}", f"let {d} {holds} {o}",
                           f"make {d} {holds} {o}", f"{d} is to {holds} {o}", f"{d} needs to {holds} {o}"))
    if construction == "cleft":
        go = rng.choice(("go", "belong", "should go")) if objs.plural else rng.choice(("goes", "belongs", "should go"))
        return rng.choice((f"it's {o} that {go} {prep} {d}", f"it is {o} that i want {prep} {d}",
                           f"what i want {prep} {d} is {o}", f"it's {o} that you should {v} {prep} {d}"))
    if construction == "subordinate_clause":
        return rng.choice((f"once you have {o}, {v} {them} {prep} {d}", f"after grabbing {o}, {v} {them} {prep} {d}",
                           f"when you've picked up {o}, {v} {them} {prep} {d}",
                           f"as soon as you are holding {o}, {v} {them} {prep} {d}"))
    raise ValueError(f"unknown construction {construction!r}")


MOVE_CONSTRUCTIONS = ("imperative", "modal_request", "declarative_want", "declarative_should", "question",
                      "pronoun_reference", "fronted_destination", "passive", "goal_statement", "polite_indirect",
                      "purpose_clause", "container_subject", "cleft", "subordinate_clause")


def distinct_phrase(rng: random.Random, drawers: bool) -> str:
    noun = rng.choice(DRAWER_NOUNS) if drawers else "box"
    return rng.choice((f"each in a different {noun}", f"one per {noun}", f"each in its own {noun}",
                       f"no two in the same {noun}", f"one item per {noun}", f"every one in a separate {noun}",
                       f"in separate {noun}s", f"in different {noun}s", f"so that no {noun} holds two of them",
                       f"keeping them apart, one to a {noun}", f"never two in one {noun}",
                       f"so that they are all in different {noun}s", f"spread out, a {noun} apiece"))


def colour_match_phrase(rng: random.Random) -> str:
    return rng.choice(("into the box of the same colour", "into the box matching its colour",
                       "into their matching coloured boxes", "into the boxes by colour",
                       "each into the box of its own colour", "so that each lands in the box with its colour",
                       "into whichever box has the same colour", "into the same-coloured boxes",
                       "so the colours match the boxes", "into the box that matches", "by matching colours to boxes",
                       "so that every box gets the ones of its colour"))


def colour_groups_phrase(rng: random.Random) -> str:
    return rng.choice(("by colour, one colour per drawer", "grouped by colour with each colour in its own drawer",
                       "so that every drawer holds a single colour", "sorted by colour, a different drawer for each colour",
                       "with one drawer for each colour", "separated by colour, a drawer per colour",
                       "so that no drawer mixes colours", "keeping each colour together in a drawer of its own"))


OBJECTS_SLOT = "\x00"  # stands for the objects in a sentence built before they are worded


def ones_anaphora(kind_plural: str, colour: str, rest: str, rng: random.Random) -> str:
    """A kind named first, then picked out by colour with "ones": "of the cubes, move the red ones to X".

    ``rest`` is the sentence with :data:`OBJECTS_SLOT` where the objects go."""
    lead, ones = rng.choice(((f"of the {kind_plural}, ", "the"), (f"see the {kind_plural}? ", "the"),
                             (f"there are some {kind_plural} here. ", "the"), (f"{kind_plural}: ", "only the"),
                             (f"looking at the {kind_plural}, ", "the")))
    return lead + rest.replace(OBJECTS_SLOT, f"{ones} {colour} ones")


def noise(text: str, rng: random.Random, protect: Sequence[str] = ()) -> str:
    """Casing, punctuation, filler words and (rarely) a typo in a word that is not a name."""
    words = text.split()
    if rng.random() < 0.25:
        words.insert(0, rng.choice(FILLERS))
    if rng.random() < 0.12:
        i = rng.randrange(len(words))
        w = words[i]
        if len(w) > 4 and w.isalpha() and w not in protect:
            j = rng.randrange(1, len(w) - 2)
            words[i] = w[:j] + w[j + 1] + w[j] + w[j + 2:]
    out = " ".join(words)
    r = rng.random()
    if r < 0.5:
        out = out[:1].upper() + out[1:]
    elif r < 0.55:
        out = out.upper()
    if not out.endswith("?"):
        out = out.rstrip(".!") + rng.choice(("", ".", ".", "!", " please.", ", thanks."))
    return out
