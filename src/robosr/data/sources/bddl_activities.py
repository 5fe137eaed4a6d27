"""BEHAVIOR-1K activity definitions (``bddl`` package layout) for scene abstraction and goals.

``root`` is ``bddl/activity_definitions`` (or a copy): ``<activity>/problem0.bddl``.  The file is
read with robosr's own s-expression reader, so the ``bddl`` package is not needed.  Mapping:
``ontop`` -> ``on``, ``inside`` -> ``in``, ``open`` -> state open (``not open`` -> closed for objects
that are openable elsewhere), other predicates (nextto, under, cooked, ...) dropped; object
instances ``bowl.n.01_1`` become ``bowl_1``; floors/agents stay as nodes.  The goal is the ground
literals of the goal conjunction, ``forall`` grounded over the typed objects (``exists`` and other
quantifiers skipped), ``not ontop/inside`` as forbidden relations; the episode's final scene applies
them to the initial one (the goal state), so goal targets are checkable.  Literals a one-location
scene graph cannot hold together (a substance on two objects) keep the last one.  Only scene abstraction
and goal-interpretation samples are produced (no trajectories).
"""

from __future__ import annotations

import random
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from robosr.data.records import Dynamics, Episode, TaskType, scene_key
from robosr.data.sources.base import SOURCES, UnitEpisodes
from robosr.data.sources.pddl_text import SExpr, atoms, expand_forall, parse_sexpr, section, typed_objects
from robosr.data.sources.symbolic import step
from robosr.errors import DataError
from robosr.schema.graph import CLOSED, OPEN, Edge, Node, SceneGraph, make_attributes
from robosr.schema.vocab import Affordances
from robosr.world.goals import Goal, HasState, Located, NotLocated, evaluate

PREDICATES = {"ontop": "on", "inside": "in"}


def instance_name(token: str) -> str:
    """``bowl.n.01_1`` -> ``bowl_1``; other senses keep their number (``bowl.n.02_1`` -> ``bowl_n02_1``)."""
    token = token.lstrip("?")
    m = re.match(r"^([a-z_]+)\.n\.(\d+)_(\d+)$", token)
    if m:
        return f"{m.group(1)}_{m.group(3)}" if m.group(2) == "01" else f"{m.group(1)}_n{m.group(2)}_{m.group(3)}"
    return re.sub(r"[^a-z0-9_]+", "_", token)


def _objects(doc: SExpr) -> list[str]:
    sec = section(doc, ":objects") or []
    out = []
    pending: list[str] = []
    it = iter(sec[1:])
    for tok in it:
        if tok == "-":
            next(it, None)
            out += pending
            pending = []
        elif isinstance(tok, str):
            pending.append(tok)
    return out + pending


def problem_episode(path: Path, source: str = "behavior1k", family_prefix: str = "b1k_") -> Episode:
    doc = parse_sexpr(path.read_text(encoding="utf-8"))
    objs = list(dict.fromkeys(_objects(doc)))
    if not objs:
        raise DataError(f"{path}: no (:objects ...) section")
    init = [a for sub in (section(doc, ":init") or [])[1:] for a in atoms(sub)]
    goal_sec = section(doc, ":goal")
    goal_expr = expand_forall(goal_sec[1], typed_objects(doc)) if goal_sec and len(goal_sec) > 1 else []
    goal_lits = atoms(goal_expr)
    openable = {a[1].lstrip("?") for a in init + goal_lits if a[0] == "open"}
    negated_open = {a[0] for a in _negated(goal_expr, "open")}
    openable |= negated_open
    nodes = []
    for o in objs:
        name = instance_name(o)
        state = (OPEN if any(a == ["open", o] for a in init) else CLOSED) if o in openable else None
        fam = name.rsplit("_", 1)[0]
        aff = Affordances(container=True, openable=state is not None, movable=fam not in ("floor", "agent"))
        nodes.append(Node(name, "item", make_attributes({"family": fam}), state, aff))
    edges = [Edge(instance_name(a[1]), PREDICATES[a[0]], instance_name(a[2])) for a in init
             if a[0] in PREDICATES and len(a) == 3]
    g0 = SceneGraph(tuple(nodes), tuple(edges))
    if len(set(g0.ids)) != len(g0.ids):
        raise DataError(f"{path}: object names collide after normalisation")
    conds: list[Any] = []
    final = g0
    for a in goal_lits:
        if a[0] in PREDICATES and len(a) == 3:
            x, y = instance_name(a[1]), instance_name(a[2])
            conds.append(Located(x, PREDICATES[a[0]], y))
            final = step(final, f"move {x} {PREDICATES[a[0]]} {y}")
        elif a[0] == "open":
            conds.append(HasState(instance_name(a[1]), OPEN))
            final = final.with_state(instance_name(a[1]), OPEN)
    for o in negated_open:
        conds.append(HasState(instance_name(o), CLOSED))
        final = final.with_state(instance_name(o), CLOSED)
    for pred, rel in PREDICATES.items():  # forbidden relations the goal state already avoids
        for x, y in _negated(goal_expr, pred):
            e = Edge(instance_name(x), rel, instance_name(y))
            if e not in final.edges:
                conds.append(NotLocated(e.subject, rel, e.object))
    # one location per object: a substance "on" two objects cannot hold at once; keep what the goal state holds
    conds = [c for c in conds if evaluate(Goal((c,)), final).satisfied]
    activity = path.parent.name
    text = activity.replace("_", " ")
    graphs = (g0,) if final == g0 else (g0, final)
    return Episode(source, family_prefix + activity, f"{source}-{activity}-{path.stem}", scene_key(g0), graphs,
                   ("(goal state)",) * (len(graphs) - 1), (text, f"Please do this: {text}.", f"Task: {text}"),
                   Goal(tuple(conds)) if conds else None, (False,) * (len(graphs) - 1), Dynamics.RECORDED,
                   {"task_types": [TaskType.SCENE_TO_TEXT.value, TaskType.TEXT_TO_SCENE.value,
                                   TaskType.GOAL_INTERP.value]})


def _negated(expr: SExpr, pred: str) -> set[tuple[str, ...]]:
    """Arguments of ``(not (pred ...))`` literals of a (grounded) conjunction."""
    if not isinstance(expr, list) or not expr:
        return set()
    if expr[0] == "and":
        return set().union(*(_negated(e, pred) for e in expr[1:])) if len(expr) > 1 else set()
    if expr[0] == "not" and len(expr) == 2 and isinstance(expr[1], list) and expr[1][:1] == [pred] \
            and all(isinstance(a, str) for a in expr[1][1:]):
        return {tuple(str(a).lstrip("?") for a in expr[1][1:])}
    return set()


@dataclass(frozen=True, slots=True)
class Behavior1kConfig:
    name: ClassVar[str] = "behavior1k"
    root: str = ""

    def build(self) -> Behavior1kSource:
        return Behavior1kSource(Path(self.root))


SOURCES.add("behavior1k", Behavior1kConfig)


class Behavior1kSource:
    name = "behavior1k"

    def __init__(self, root: Path) -> None:
        files = sorted(root.glob("*/problem*.bddl"))
        if not files:
            raise DataError(f"no <activity>/problem*.bddl files under {root}")
        self.episodes: list[Episode] = []
        self.skipped: list[tuple[str, str]] = []
        for f in files:
            try:
                self.episodes.append(problem_episode(f))
            except (DataError, ValueError, KeyError, IndexError) as exc:
                self.skipped.append((str(f), str(exc)))

    def unit(self, index: int, rng: random.Random) -> UnitEpisodes | None:
        return [(self.episodes[index % len(self.episodes)], None)] if self.episodes else None
