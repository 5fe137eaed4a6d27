"""``goal_spec`` samples: (instruction, observed scene graph) -> goal text, split by construction.

Scenes come from :func:`robosr.tasks.generate.generate_tasks` (GSR-like tables, boxes, a cabinet),
optionally with renamed furniture (``dresser/drawer_low``, ``red_tray``) so names differ from the
benchmark's.  A *frame* (goal family) picks objects and targets on the scene and builds the goal;
:mod:`robosr.data.instructions` words it.  The answer is the compact goal text on that scene.

Split: a sample whose construction (or one of its recorded features) is in
:data:`~robosr.data.instructions.HELD_OUT_CONSTRUCTIONS` goes to ``test`` with
``heldout = "construction"``; one goal family (:data:`HELD_OUT_FAMILIES`) goes to ``test`` with
``heldout = "family"``; the rest is split by scene (``heldout = "none"``).
"""

from __future__ import annotations

import hashlib
import json
import random
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from robosr.data import instructions as I
from robosr.prompts.goals import goal_spec_messages, scene_names
from robosr.schema.graph import SceneGraph
from robosr.schema.jsonio import dumps as graph_dumps
from robosr.tasks.generate import generate_tasks
from robosr.world.goal_ground import compact_goal
from robosr.world.goal_io import goal_dumps
from robosr.world.goal_text import only_conditions, render_goal
from robosr.world.goals import Assignment, Condition, Goal, HasState, Located, Selector, Subject

TASK_TYPE = "goal_spec"
HELD_OUT_FAMILIES = ("move_and_close",)
FAMILIES = ("move_colour", "move_kind", "move_kinds", "move_but", "move_names", "colour_match", "distinct",
            "colour_groups", "state", "two_moves", "move_and_close")
SMALL = ("cube", "mug", "item", "book")
CABINET_NAMES = ("dresser", "tall_cabinet", "kitchen_cabinet", "cupboard", "chest")
BOX_RENAMES = ("tray", "basket", "tub", "case")


@dataclass(frozen=True, slots=True)
class GoalSpecSample:
    instruction: str
    graph: SceneGraph
    goal: Goal  # names resolved on ``graph``
    text: str  # compact goal text: the answer
    family: str
    construction: str
    features: tuple[str, ...]

    @property
    def heldout(self) -> str:
        if set(self.features) & set(I.HELD_OUT_CONSTRUCTIONS) or self.construction in I.HELD_OUT_CONSTRUCTIONS:
            return "construction"
        if self.family in HELD_OUT_FAMILIES:
            return "family"
        return "none"


def rename_scene(graph: SceneGraph, rng: random.Random) -> SceneGraph:
    """Furniture and boxes under other names (``short_cabinet`` -> ``dresser``, ``red_box`` -> ``red_tray``)."""
    mapping: dict[str, str] = {}
    cab = rng.choice(CABINET_NAMES)
    box = rng.choice(BOX_RENAMES)
    for n in graph.nodes:
        if n.category == "cabinet":
            mapping[n.id] = cab
        elif n.category == "drawer" and "/" in n.id:
            mapping[n.id] = cab + "/" + n.id.split("/", 1)[1]
        elif n.category == "box" and n.id.endswith("_box"):
            mapping[n.id] = n.id[:-len("box")] + box
    return graph.renamed(mapping)


def _small(g: SceneGraph) -> list[str]:
    return [n.id for n in g.nodes if n.affordances.movable and n.category in SMALL]


def _containers(g: SceneGraph) -> list[str]:
    return [n.id for n in g.nodes if n.category in ("box", "lid_box", "drawer")]


def _drawers(g: SceneGraph) -> list[str]:
    return [n.id for n in g.nodes if n.category == "drawer"]


def _single_colour(g: SceneGraph, nid: str) -> str | None:
    cs = g.node(nid).colours
    return cs[0] if len(cs) == 1 else None


def _fits(g: SceneGraph, target: str, objs: Sequence[str]) -> bool:
    """``objs`` fit in ``target`` beside what it holds already (a goal no plan can reach teaches nothing)."""
    cap = g.node(target).affordances.capacity
    if cap is None:
        return True
    held = {e.subject for e in g.edges_to(target, "in")} - set(objs)
    return len(held) + len(objs) <= cap


@dataclass(frozen=True, slots=True)
class _Frame:
    goal: Goal
    spec: tuple[str, ...]
    objects: tuple[str, ...]
    target: str


def _move(g: SceneGraph, rng: random.Random, family: str) -> _Frame | None:
    small = _small(g)
    by_kind: dict[str, list[str]] = {}
    for x in small:
        by_kind.setdefault(g.node(x).category, []).append(x)
    spec: tuple[str, ...]
    if family == "move_colour":
        pairs = sorted({(c, g.node(x).category) for x in small if (c := _single_colour(g, x))
                        and g.node(x).category in ("cube", "mug")})
        if not pairs:
            return None
        c, k = rng.choice(pairs)
        objs = [x for x in small if g.node(x).category == k and g.node(x).colours == (c,)]
        spec = ("colour", c, k)
    elif family == "move_kind":
        kinds = sorted(k for k in by_kind if k in ("cube", "mug"))
        if not kinds:
            return None
        k = rng.choice(kinds)
        objs, spec = by_kind[k], ("kind", k)
    elif family == "move_kinds":
        if not ("cube" in by_kind and "mug" in by_kind):
            return None
        objs, spec = by_kind["cube"] + by_kind["mug"], ("kinds", "cube", "mug")
    elif family == "move_but":
        kinds = [k for k in ("cube", "mug") if len({_single_colour(g, x) for x in by_kind.get(k, [])}) > 1]
        if not kinds:
            return None
        k = rng.choice(kinds)
        c = rng.choice(sorted({cc for x in by_kind[k] if (cc := _single_colour(g, x))}))
        objs, spec = [x for x in by_kind[k] if g.node(x).colours != (c,)], ("but", c, k)
    else:  # move_names: items named one by one
        items = [x for x in small if g.node(x).category not in ("cube", "mug")]
        if not items:
            return None
        objs = rng.sample(items, rng.randint(1, min(3, len(items))))
        spec = ("names", *objs)
    targets = [t for t in _containers(g) if t not in objs and _fits(g, t, objs)]
    if not objs or not targets:
        return None
    t = rng.choice(targets)
    if spec[0] == "but":  # the answer mirrors the instruction: "every cube except yellow", not the complement's names
        subject: Subject = Selector(categories=(spec[2],), exclude_colours=(spec[1],))
    else:
        subject = Selector(names=tuple(objs)) if len(objs) > 1 else objs[0]
    goal = Goal((Located(subject, "in", t),))
    return _Frame(goal, spec, tuple(objs), t)


def _sentence(fr: _Frame, g: SceneGraph, rng: random.Random, construction: str, feats: list[str]) -> str:
    ordinal = g.node(fr.target).category == "drawer" and rng.random() < 0.15
    relative = fr.spec[0] == "colour" and rng.random() < 0.15
    if ordinal:
        feats.append("ordinal_position")
    if relative:
        feats.append("relative_clause")
    dest, prep = I.dest_phrase(fr.target, g, rng, ordinal), I.preposition(fr.target, g, rng)
    if fr.spec[0] == "colour" and not relative and rng.random() < 0.12:  # "of the cubes, move the red ones to X"
        feats.append("ones_anaphora")
        plural = I.kind_word(fr.spec[2], rng, True)
        rest = I.construct(construction, I.Phrase(I.OBJECTS_SLOT, True), dest, prep, rng)
        return I.ones_anaphora(plural, fr.spec[1], rest, rng)
    objs = I.objects_phrase(fr.spec, g, len(fr.objects), rng, relative=relative)
    return I.construct(construction, objs, dest, prep, rng)


def make_sample(g: SceneGraph, family: str, rng: random.Random) -> GoalSpecSample | None:
    construction = rng.choice(I.MOVE_CONSTRUCTIONS)
    feats: list[str] = []
    if family in ("move_colour", "move_kind", "move_kinds", "move_but", "move_names"):
        fr = _move(g, rng, family)
        if fr is None:
            return None
        text, goal = _sentence(fr, g, rng, construction, feats), fr.goal
    elif family == "two_moves":
        fa, fb = _move(g, rng, rng.choice(("move_colour", "move_names"))), _move(g, rng, "move_colour")
        if fa is None or fb is None or set(fa.objects) & set(fb.objects):
            return None
        if fa.target == fb.target and not _fits(g, fa.target, fa.objects + fb.objects):
            return None
        construction = rng.choice(("imperative", "modal_request", "declarative_want"))
        s1 = _sentence(fa, g, rng, construction, feats)
        s2 = _sentence(fb, g, rng, "imperative", feats)
        text = s1.rstrip("?") + rng.choice((", and then ", " and ", "; then ", ". after that, ")) + s2
        goal = Goal(fa.goal.conditions + fb.goal.conditions)
    elif family == "move_and_close":
        fr = _move(g, rng, rng.choice(("move_colour", "move_kind", "move_names")))
        if fr is None or not g.node(fr.target).affordances.openable:
            return None
        text = _sentence(fr, g, rng, construction, feats).rstrip("?") + rng.choice(
            (" and close it afterwards", ", then shut it", " and close it when you are done"))
        goal = Goal((*fr.goal.conditions, HasState(fr.target, "closed")))
    elif family == "state":
        opens = [n.id for n in g.nodes if n.affordances.openable and n.category == "drawer"]
        if not opens:
            return None
        d = rng.choice(opens)
        want = rng.choice(("open", "closed"))
        verb = {"open": ("open", "pull open"), "closed": ("close", "shut", "push in")}[want]
        dp = I.dest_phrase(d, g, rng, ordinal=rng.random() < 0.15)
        if "from the" in dp:
            feats.append("ordinal_position")
        construction = rng.choice(("imperative", "modal_request", "declarative_should"))
        if construction == "imperative":
            text = f"{rng.choice(verb)} {dp}"
        elif construction == "modal_request":
            text = f"could you {rng.choice(verb)} {dp}?"
        else:
            text = f"{dp} {rng.choice(('should be', 'must be', 'needs to be'))} {want}"
        goal = Goal((HasState(d, want),))
    elif family == "colour_match":
        boxes = [n.id for n in g.nodes if n.category == "box" and n.colours]
        kinds = sorted({g.node(x).category for x in _small(g)} & {"cube", "mug"})
        if len(boxes) < 2 or not kinds:
            return None
        conds: list[Condition] = []
        for box in boxes:
            c = g.node(box).colours[0]
            xs = tuple(x for x in _small(g) if g.node(x).category in kinds and g.node(x).colours == (c,))
            if xs:
                conds.append(Located(Selector(names=xs) if len(xs) > 1 else xs[0], "in", box))
        if not conds:
            return None
        kp = I.objects_phrase(("kinds", *kinds) if len(kinds) > 1 else ("kind", kinds[0]), g, 0, rng)
        construction = rng.choice(("imperative", "modal_request", "declarative_want", "question", "declarative_should"))
        lead = {"imperative": "{v} {o} {p}", "modal_request": "could you {v} {o} {p}?",
                "declarative_want": "i want {o} sorted {p}", "question": "how about putting {o} {p}?",
                "declarative_should": "{o} should go {p}"}[construction]
        text = lead.format(v=rng.choice(I.PUT + ("sort",)), o=kp.text, p=I.colour_match_phrase(rng))
        goal = Goal(tuple(conds))
    else:  # distinct / colour_groups: drawers, nothing else in them
        drawers = _drawers(g)
        if len(drawers) < 2:
            return None
        if family == "distinct":
            items = [x for x in _small(g) if g.node(x).category not in ("cube", "mug")]
            if len(items) < 2:
                return None
            picked = rng.sample(items, min(len(drawers), rng.randint(2, 3), len(items)))
            assign = Assignment(tuple(picked), "in", tuple(drawers), True)
            op = I.objects_phrase(("names", *picked), g, 0, rng)
            how = I.distinct_phrase(rng, True)
        else:
            members = [x for x in _small(g) if g.node(x).category in ("cube", "mug") and _single_colour(g, x)]
            groups: dict[str, list[str]] = {}
            for x in members:
                groups.setdefault(_single_colour(g, x) or "", []).append(x)
            if not 2 <= len(groups) <= len(drawers):
                return None
            assign = Assignment(tuple(Selector(names=tuple(v)) for v in groups.values()), "in", tuple(drawers), True)
            kinds = sorted({g.node(x).category for x in members})
            op = I.objects_phrase(("kinds", *kinds) if len(kinds) > 1 else ("kind", kinds[0]), g, 0, rng)
            how = I.colour_groups_phrase(rng)
        construction = rng.choice(("imperative", "modal_request", "declarative_want", "declarative_should"))
        where = rng.choice(("into the drawers", "in the cabinet", "into the cabinet's drawers", "across the drawers"))
        core = f"{rng.choice(I.PUT)} {op.text} {where}, {how}"
        text = {"imperative": core, "modal_request": f"could you {core}?",
                "declarative_want": f"i want {op.text} {where}, {how}",
                "declarative_should": f"{op.text} {rng.choice(('should go', 'need to go', 'belong'))} {where}, {how}"
                }[construction]
        if family == "distinct" and rng.random() < 0.3:  # the distinctness as the verb: "separate X into drawers"
            construction = "distinct_verb"
            noun = rng.choice(I.DRAWER_NOUNS)
            text = rng.choice((f"separate {op.text} into different {noun}s", f"split {op.text} up across the {noun}s",
                               f"spread {op.text} over the {noun}s, no two together",
                               f"distribute {op.text} among the {noun}s, one in each"))
        goal = Goal((assign, *only_conditions(assign)))
    protect = set(scene_names(g)) | set(g.ids)
    return GoalSpecSample(I.noise(text, rng, tuple(protect)), g, goal, render_goal(compact_goal(goal, g)), family,
                          construction, tuple(feats))


def samples(n: int, seed: int, *, rename_rate: float = 0.3, per_cell: int = 4,
            bench_rate: float = 0.25) -> Iterator[GoalSpecSample]:
    """``n`` samples over scenes of ``generate_tasks(per_cell, seed + k)`` (k = 0, 1, ...).

    A ``bench_rate`` share of scenes also gives a sample worded as the task generator words its own task
    (family and construction ``benchmark``): the benchmark's style of instruction, on scenes from seeds
    10,000 and up, which no benchmark suite uses.
    """
    rng = random.Random(seed)
    made = k = 0
    while made < n:
        tasks = generate_tasks(per_cell, 10_000 + seed * 1000 + k)
        k += 1
        for t in tasks:
            g0 = t.graph
            if rng.random() < bench_rate:  # the generator's own wording of its task (seeds no benchmark uses)
                yield GoalSpecSample(I.noise(rng.choice((t.instruction, *t.phrasings)), rng, tuple(g0.ids)), g0,
                                     t.goal, render_goal(compact_goal(t.goal, g0)), "benchmark", "benchmark", ())
                made += 1
                if made >= n:
                    return
            g = rename_scene(g0, rng) if rng.random() < rename_rate else g0
            for _ in range(6):
                s = make_sample(g, rng.choice(FAMILIES), rng)
                if s is not None:
                    yield s
                    made += 1
                    if made >= n:
                        return


def _split(s: GoalSpecSample) -> str:
    if s.heldout != "none":
        return "test"
    h = int(hashlib.blake2b(graph_dumps(s.graph).encode(), digest_size=4).hexdigest(), 16) % 100
    return "train" if h < 90 else "validation" if h < 95 else "test"


def rows(items: Sequence[GoalSpecSample], tag: str = "gs") -> list[dict[str, Any]]:
    """Dataset rows (the data engine's columns plus ``heldout``)."""
    out = []
    for i, s in enumerate(items):
        messages = [*goal_spec_messages(s.graph, s.instruction), {"role": "assistant", "content": s.text}]
        out.append({"sample_id": f"{tag}-{TASK_TYPE}-{i}", "task_type": TASK_TYPE, "source": "goal_grammar",
                    "family": s.family, "split": _split(s), "trajectory_id": f"{tag}-{i}", "messages": messages,
                    "scene_graph": graph_dumps(s.graph), "goal": goal_dumps(s.goal), "instruction": s.instruction,
                    "valid_objects": list(s.graph.ids), "reference": s.text,
                    "meta": json.dumps({"construction": s.construction, "features": list(s.features)}),
                    "heldout": s.heldout})
    return out


def write_parquet(items: Sequence[dict[str, Any]], path: str) -> str:
    """Rows (with ``heldout``) to one Parquet file, atomically."""
    import os

    import pyarrow as pa
    import pyarrow.parquet as pq

    tmp = path + ".tmp"
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    pq.write_table(pa.Table.from_pylist(list(items)), tmp)
    os.replace(tmp, path)
    return path


def build(n: int, seed: int, out_dir: str) -> dict[str, int]:
    """``out_dir/goal_spec.parquet`` with ``n`` samples; returns the count per split/heldout."""
    rs = rows(list(samples(n, seed)), tag=f"gs{seed}")
    write_parquet(rs, f"{out_dir}/goal_spec.parquet")
    counts: dict[str, int] = {}
    for r in rs:
        key = f"{r['split']}/{r['heldout']}"
        counts[key] = counts.get(key, 0) + 1
    return counts
