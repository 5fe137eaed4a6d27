"""Export a robosr task as PDDL (domain + problem text) and map PDDL plans back to commands.

The domain encodes GSR-bench's move/open/close semantics (FORMAT.md §3, as
implemented in :mod:`robosr.world.model`) in STRIPS with typing, negative,
disjunctive and existential preconditions and equality -- no conditional
effects, no numbers, no axioms, so Fast Downward's optimal configuration
(A* + LM-cut) accepts it.  Its parts:

* Locations are the fluents ``(in ?x ?p)``, ``(on ?x ?p)``, ``(on-table ?x)``
  and ``(loose ?x)`` (out of the scene's supports: ``out``/in the hand/unplaced;
  no rule or goal looks at such a location).  Contents are ``in`` their box,
  so they travel with it for free.
* ``(clear ?y)``: nothing is on ``?y`` (rules 2, 3, 4, 7).  It is exact while
  at most one object rests on any non-table node, which rule 7 keeps true
  once it holds; a scene that starts with two objects on one node is refused.
* The drawer rule (rules 4, 9) uses one configuration object per subset of
  open drawers of each cabinet: ``(current ?c)`` marks the cabinet's present
  configuration, static ``(frees ?c ?d)`` says every drawer above ``?d`` is
  closed in ``?c``, and ``(opens|closes ?c1 ?d ?c2)`` are the transitions.
* Rules 5 and 6 (containers only to the table, nothing onto cubes/mugs), 8
  (closed target) and 11 (already there) are preconditions; moves are
  restricted to robosr's planner action set by static ``may-*`` facts (the
  table or a location the goal names; see :mod:`robosr.planning.search`), so
  plan lengths are comparable with the A* planner.

Not modelled, and therefore checked at export time (:class:`PlanningError`
when the task could reach them): container capacities (box 7, drawer 8,
plate/bowl 1, with the simulator's overflow to the table), the 10-cube rule,
and moving an object into its own contents.  With the planner action set the
number of objects that can ever be in a container is known statically, so the
check is exact: export refuses only tasks whose plans could hit these rules.

Goals are PDDL goal formulas (``and``/``or``/``not``): disjunctions come from
alternatives (:class:`~robosr.world.goals.AnyOf`), assignments (one disjunct
per option), several targets or the ``at`` relation.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from types import MappingProxyType

from robosr.errors import PlanningError
from robosr.fsio import atomic_write_text, ensure_dir
from robosr.planning.search import candidate_actions
from robosr.schema.graph import SceneGraph
from robosr.world.commands import Command, Prep
from robosr.world.goals import Goal, GroundGoal, _Any, _Assign, _Loc, _St, ground
from robosr.world.model import IN, MAX_CUBES, MOVE, NOWHERE, ON, World

DOMAIN_NAME = "gsr-bench"
MAX_DRAWER_GROUP = 8  # 2**8 configuration objects per cabinet at most
MAX_GOAL_DISJUNCTS = 4096  # DNF size of the goal: planners expand disjunctive goals into clauses

_REQUIREMENTS = (":strips :typing :negative-preconditions :disjunctive-preconditions :equality "
                 ":existential-preconditions")
_PREDICATES = ("container", "cube-or-mug", "openable", "closable", "drawer", "frees", "opens", "closes", "may-table",
               "may-in", "may-on", "in", "on", "on-table", "loose", "clear", "open", "current")
_KEYWORDS = ("node", "movable", "config", "object", "either", "and", "or", "not", "exists", "forall", "table")


class Source(StrEnum):
    """Where the moved object is before the move (one action per source x destination)."""

    IN = "in"
    ON = "on"
    TABLE = "table"
    LOOSE = "loose"


class Dest(StrEnum):
    IN = "in"
    ON = "on"
    TABLE = "table"


_RESERVED = {*_PREDICATES, *_KEYWORDS, *(f"move-{d.value}-from-{s.value}" for d in Dest for s in Source),
             "open-object", "close-object", "open-drawer", "close-drawer"}
_DRAWER_FREE = "(exists (?c - config) (and (current ?c) (frees ?c {v})))"
_SRC_PARAMS = {Source.IN: " ?p - node", Source.ON: " ?p - node", Source.TABLE: "", Source.LOOSE: ""}
_SRC_PRE = {
    Source.IN: ("(in ?x ?p)", "(clear ?p)", "(or (not (openable ?p)) (open ?p))",
                "(or (not (drawer ?p)) " + _DRAWER_FREE.format(v="?p") + ")"),
    Source.ON: ("(on ?x ?p)",),
    Source.TABLE: ("(on-table ?x)",),
    Source.LOOSE: ("(loose ?x)",),
}
_SRC_EFF = {Source.IN: ("(not (in ?x ?p))",), Source.ON: ("(not (on ?x ?p))", "(clear ?p)"),
            Source.TABLE: ("(not (on-table ?x))",), Source.LOOSE: ("(not (loose ?x))",)}
_TARGET_RULES = ("(not (= ?x ?y))", "(or (not (container ?x)) (not (container ?y)))", "(not (cube-or-mug ?y))",
                 "(clear ?y)", "(or (not (closable ?y)) (open ?y))",
                 "(or (not (drawer ?y)) " + _DRAWER_FREE.format(v="?y") + ")")


def action_name(src: Source, dst: Dest) -> str:
    """PDDL name of the move from ``src`` to ``dst``, e.g. ``move-in-from-table``."""
    return f"move-{dst.value}-from-{src.value}"


def _move_actions() -> list[tuple[str, Source, Dest]]:
    return [(action_name(s, d), s, d) for d in Dest for s in Source if not (s is Source.TABLE and d is Dest.TABLE)]


_MOVES = {name: (s, d) for name, s, d in _move_actions()}
_TOGGLES = {"open-object": True, "close-object": False, "open-drawer": True, "close-drawer": False}


def _action_text(name: str, src: Source, dst: Dest) -> str:
    params = "?x - movable" + _SRC_PARAMS[src] + ("" if dst is Dest.TABLE else " ?y - node")
    pre = ["(clear ?x)", *_SRC_PRE[src]]
    eff = list(_SRC_EFF[src])
    if dst is Dest.TABLE:
        pre.insert(0, "(may-table ?x)")
        eff.append("(on-table ?x)")
    else:
        pre.insert(0, f"(may-{dst.value} ?x ?y)")
        pre.extend(_TARGET_RULES)
        if src.value == dst.value:
            pre.append("(not (= ?p ?y))")  # rule 11: already there
        eff.append(f"({dst.value} ?x ?y)")
        if dst is Dest.ON:
            eff.append("(not (clear ?y))")
    body = "\n      ".join(pre)
    effects = "\n      ".join(eff)
    return (f"  (:action {name}\n    :parameters ({params})\n    :precondition (and\n      {body})\n"
            f"    :effect (and\n      {effects}))")


def _domain_text() -> str:
    moves = "\n".join(_action_text(n, s, d) for n, s, d in _move_actions())
    return f"""; GSR-bench world model (robosr.world.model) -- see robosr.planning.pddl for what is modelled.
; semantics profile: robosr (robosr.world.profiles); the gsr profile is not encoded
(define (domain {DOMAIN_NAME})
  (:requirements {_REQUIREMENTS})
  (:types node config - object movable - node)
  (:predicates
    ; static facts
    (container ?n - node) (cube-or-mug ?n - node) (openable ?n - node) (closable ?n - node) (drawer ?n - node)
    (frees ?c - config ?d - node) (opens ?c1 - config ?d - node ?c2 - config)
    (closes ?c1 - config ?d - node ?c2 - config)
    (may-table ?x - movable) (may-in ?x - movable ?y - node) (may-on ?x - movable ?y - node)
    ; fluents
    (in ?x - node ?p - node) (on ?x - node ?p - node) (on-table ?x - node) (loose ?x - node)
    (clear ?n - node) (open ?n - node) (current ?c - config))
{moves}
  (:action open-object
    :parameters (?z - node)
    :precondition (and (openable ?z) (not (drawer ?z)) (not (open ?z)))
    :effect (open ?z))
  (:action close-object
    :parameters (?z - node)
    :precondition (and (openable ?z) (not (drawer ?z)) (open ?z))
    :effect (not (open ?z)))
  (:action open-drawer
    :parameters (?z - node ?c1 - config ?c2 - config)
    :precondition (and (openable ?z) (drawer ?z) (not (open ?z)) (current ?c1) (opens ?c1 ?z ?c2))
    :effect (and (open ?z) (not (current ?c1)) (current ?c2)))
  (:action close-drawer
    :parameters (?z - node ?c1 - config ?c2 - config)
    :precondition (and (openable ?z) (drawer ?z) (open ?z) (current ?c1) (closes ?c1 ?z ?c2))
    :effect (and (not (open ?z)) (not (current ?c1)) (current ?c2))))
"""


DOMAIN = _domain_text()
"""The domain is the same for every task; all task facts live in the problem."""


@dataclass(frozen=True, slots=True)
class PddlTask:
    """PDDL text of one task; ``object_names`` maps PDDL object names back to node ids."""

    domain: str
    problem: str
    object_names: Mapping[str, str]

    @property
    def pddl_names(self) -> Mapping[str, str]:
        """Node id -> PDDL object name."""
        return {v: k for k, v in self.object_names.items()}

    def write(self, directory: str | Path, stem: str = "problem") -> tuple[Path, Path]:
        """Write ``domain.pddl`` and ``<stem>.pddl`` into ``directory`` (atomically); returns both paths."""
        out = ensure_dir(directory)
        domain, problem = out / "domain.pddl", out / f"{stem}.pddl"
        atomic_write_text(domain, self.domain)
        atomic_write_text(problem, self.problem)
        return domain, problem


# -- names ----------------------------------------------------------------------------
def _pddl_names(world: World) -> dict[int, str]:
    out: dict[int, str] = {}
    used: set[str] = set()
    for i, name in enumerate(world.names):
        if i == world.table:
            continue
        base = re.sub(r"[^a-z0-9_-]+", "_", name.lower().replace("/", "__")).strip("_-") or "obj"
        if not base[0].isalpha():
            base = "o_" + base
        if base in _RESERVED or base.startswith("cfg"):
            base += "_obj"
        cand, k = base, 2
        while cand in used:
            cand, k = f"{base}_{k}", k + 1
        used.add(cand)
        out[i] = cand
    return out


# -- static analysis: what the PDDL model omits must be unreachable ---------------------------
def _statically_allowed(world: World, x: int, y: int) -> bool:
    return (world.movable[x] and x != y and not (world.is_container[x] and world.is_container[y])
            and not world.cube_or_mug_name[y])


def _check_omitted_rules(world: World, moves: Sequence[tuple[int, int, int]]) -> None:
    """Refuse tasks whose plans could meet capacities, the 10-cube rule, self-nesting or stacked covers."""
    names, loc = world.names, world.initial.loc
    for y in range(world.n):
        on_y = [names[j] for j, c in enumerate(loc) if c == y * 4 + ON]
        if y != world.table and len(on_y) > 1:
            raise PlanningError(f"{names[y]!r} starts with {len(on_y)} objects on it ({', '.join(on_y)}); the PDDL "
                                "model's (clear ?y) assumes at most one object on any node except the table")
    incoming: dict[int, set[int]] = {}
    parents: dict[int, set[int]] = {}
    for j, c in enumerate(loc):
        if c != NOWHERE and c >> 2 < world.n:
            parents.setdefault(j, set()).add(c >> 2)
    for x, y, rel in moves:
        if y == world.table or not _statically_allowed(world, x, y):
            continue
        parents.setdefault(x, set()).add(y)
        if rel == IN:
            incoming.setdefault(y, set()).add(x)
    for y, xs in incoming.items():
        can_hold = xs | {j for j, c in enumerate(loc) if c == y * 4 + IN}
        cap = world.capacity[y]
        if cap is not None and len(can_hold) > cap:
            raise PlanningError(
                f"{names[y]!r} holds at most {cap} objects but {len(can_hold)} could be in it "
                f"({', '.join(sorted(names[j] for j in can_hold))}); the PDDL model omits capacities")
        cubes = [j for j in can_hold if world.is_cube[j]]
        if len(cubes) > MAX_CUBES:
            raise PlanningError(f"{names[y]!r} could receive {len(cubes)} cubes; the PDDL model omits the "
                                f"{MAX_CUBES}-cube rule")
    for x, y, _rel in moves:
        if y == world.table or not _statically_allowed(world, x, y):
            continue
        seen, stack = {y}, [y]
        while stack:
            for p in parents.get(stack.pop(), ()):
                if p == x:
                    raise PlanningError(f"{names[y]!r} could end up inside {names[x]!r} before {names[x]!r} is "
                                        "moved onto it; the PDDL model omits the no-self-nesting rule")
                if p not in seen:
                    seen.add(p)
                    stack.append(p)


def _drawer_groups(world: World) -> list[list[int]]:
    """Drawers that constrain each other (one cabinet's stack), via the 'above' relation."""
    root = {d: d for d in range(world.n) if world.is_drawer[d]}

    def find(d: int) -> int:
        while root[d] != d:
            root[d] = root[root[d]]
            d = root[d]
        return d

    for d in root:
        for a in world.above[d]:
            if a in root:
                root[find(a)] = find(d)
    groups: dict[int, list[int]] = {}
    for d in sorted(root):
        groups.setdefault(find(d), []).append(d)
    return list(groups.values())


# -- goal formulas ----------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class _Formula:
    text: str
    clauses: int  # size of its disjunctive normal form
    parts: tuple[_Formula, ...] = ()  # conjuncts, when a conjunction


def _and(parts: Sequence[_Formula]) -> _Formula:
    parts = [p for p in parts if p.text != "(and)"]
    if len(parts) == 1:
        return parts[0]
    size = 1
    for p in parts:
        size *= p.clauses
    return _Formula("(and " + " ".join(p.text for p in parts) + ")" if parts else "(and)", size, tuple(parts))


def _or(parts: Sequence[_Formula]) -> _Formula:
    if not parts:
        raise PlanningError("a goal condition has no alternatives (no target or no assignment option)")
    if any(p.text == "(and)" for p in parts):
        return _Formula("(and)", 1)
    if len(parts) == 1:
        return parts[0]
    return _Formula("(or " + " ".join(p.text for p in parts) + ")", sum(p.clauses for p in parts))


def _atom(world: World, pn: Mapping[int, str], o: int, code: int) -> str:
    p, rel = code >> 2, code & 3
    if p == world.table:
        return f"(on-table {pn[o]})"
    return f"({'in' if rel == IN else 'on'} {pn[o]} {pn[p]})"


def _goal_formula(goal: GroundGoal, pn: Mapping[int, str]) -> _Formula:
    w = goal.world
    parts: list[_Formula] = []
    for p in goal.parts:
        if isinstance(p, _Loc):
            for o in p.objs:
                atoms = [_Formula(_atom(w, pn, o, c), 1) for c in sorted(p.codes)]
                if p.negated:
                    parts.extend(_Formula(f"(not {a.text})", 1) for a in atoms)
                else:
                    parts.append(_or(atoms))
        elif isinstance(p, _St):
            atom = f"(open {pn[p.obj]})"
            parts.append(_Formula(atom if p.want_open else f"(not {atom})", 1))
        elif isinstance(p, _Assign):
            options = []
            for option in p.options:
                options.append(_and([_or([_Formula(_atom(w, pn, o, c), 1) for c in sorted(p.codes[ti])])
                                     for gi, ti in enumerate(option) for o in p.groups[gi]]))
            parts.append(_or(options))
        elif isinstance(p, _Any):
            parts.append(_or([_goal_formula(a, pn) for a in p.alternatives]))
        else:  # pragma: no cover - type guard
            raise PlanningError(f"cannot export goal part {p!r}")
    return _and(parts)


# -- export --------------------------------------------------------------------------------------
def _static_facts(world: World, pn: Mapping[int, str]) -> list[str]:
    out = []
    for i, o in pn.items():
        for flag, pred in ((world.is_container, "container"), (world.cube_or_mug_name, "cube-or-mug"),
                           (world.openable, "openable"), (world.closable_target, "closable"),
                           (world.is_drawer, "drawer")):
            if flag[i]:
                out.append(f"({pred} {o})")
    return out


def _state_facts(world: World, pn: Mapping[int, str]) -> list[str]:
    loc = world.initial.loc
    covered = {c >> 2 for c in loc if c != NOWHERE and c & 3 == ON}
    out = []
    for i, o in pn.items():
        c = loc[i]
        p = c >> 2
        if c != NOWHERE and p == world.table and c & 3 == ON:
            out.append(f"(on-table {o})")
        elif c != NOWHERE and p < world.n and p != world.table and c & 3 in (IN, ON):
            out.append(f"({'in' if c & 3 == IN else 'on'} {o} {pn[p]})")
        elif world.movable[i]:
            out.append(f"(loose {o})")  # out / in the hand / in the table / unplaced
        if i not in covered:
            out.append(f"(clear {o})")
        if world.initial.opened >> i & 1:
            out.append(f"(open {o})")
    return out


def _drawer_facts(world: World, pn: Mapping[int, str]) -> tuple[list[str], list[str]]:
    """Configuration objects and their facts, one set per group of drawers that block each other."""
    configs: list[str] = []
    facts: list[str] = []
    for g, group in enumerate(_drawer_groups(world)):
        if len(group) > MAX_DRAWER_GROUP:
            raise PlanningError(f"cabinet with drawers {[world.names[d] for d in group]} has more than "
                                f"{MAX_DRAWER_GROUP} drawers; the PDDL drawer encoding is exponential in them")
        bit = {d: 1 << k for k, d in enumerate(group)}
        cfg = [f"cfg{g}_{m}" for m in range(1 << len(group))]
        configs.extend(cfg)
        facts.append(f"(current {cfg[sum(bit[d] for d in group if world.initial.opened >> d & 1)]})")
        for m in range(1 << len(group)):
            for d in group:
                if not any(m & bit[a] for a in world.above[d] if a in bit):
                    facts.append(f"(frees {cfg[m]} {pn[d]})")
                verb = "closes" if m & bit[d] else "opens"
                facts.append(f"({verb} {cfg[m]} {pn[d]} {cfg[m ^ bit[d]]})")
    return configs, facts


def export_pddl(world: World | SceneGraph, goal: GroundGoal | Goal, *, name: str = "task") -> PddlTask:
    """PDDL domain + problem for reaching ``goal`` from the world's initial state.

    Accepts a compiled ``World`` with a ``GroundGoal``, or a ``SceneGraph`` with a ``Goal``
    (grounded on that graph).  Raises :class:`PlanningError` when the task could meet a rule
    the PDDL model omits (see the module docstring) or its goal is too disjunctive.
    """
    if isinstance(world, SceneGraph):
        world = World(world)
    if isinstance(goal, Goal):
        goal = ground(goal, world)
    if goal.world is not world:
        raise PlanningError("the ground goal was compiled for a different World than the one exported")
    moves = [(a.x, a.y, a.rel) for a in candidate_actions(world, goal) if a.verb == MOVE]
    _check_omitted_rules(world, moves)
    pn = _pddl_names(world)
    formula = _goal_formula(goal, pn)
    if formula.clauses > MAX_GOAL_DISJUNCTS:
        raise PlanningError(f"the goal has {formula.clauses} disjuncts in normal form; at most "
                            f"{MAX_GOAL_DISJUNCTS} are exported")
    configs, drawer_facts = _drawer_facts(world, pn)
    objects = [f"{' '.join(names)} - {kind}" for names, kind in (
        ([pn[i] for i in pn if world.movable[i]], "movable"), ([pn[i] for i in pn if not world.movable[i]], "node"),
        (configs, "config")) if names]
    may = [f"(may-table {pn[x]})" if y == world.table else f"(may-{'in' if rel == IN else 'on'} {pn[x]} {pn[y]})"
           for x, y, rel in moves]
    init = [*_static_facts(world, pn), *_state_facts(world, pn), *drawer_facts, *may]
    safe = re.sub(r"[^a-z0-9_-]+", "-", name.lower()).strip("-") or "task"
    sep = "\n    "
    problem = (f"(define (problem {safe})\n  (:domain {DOMAIN_NAME})\n  (:objects{sep}{sep.join(objects)})\n"
               f"  (:init{sep}{sep.join(init)})\n  (:goal {_layout(formula)}))\n")
    return PddlTask(DOMAIN, problem, MappingProxyType({v: world.names[k] for k, v in pn.items()}))


def _layout(formula: _Formula) -> str:
    """A top-level conjunction one conjunct per line (goals get long)."""
    if not formula.parts:
        return formula.text
    return "(and\n    " + "\n    ".join(p.text for p in formula.parts) + ")"


# -- plans back to commands ------------------------------------------------------------------------
_STEP = re.compile(r"^\s*\(?\s*([A-Za-z][\w-]*)\s*[\s(]?(.*?)\)?\s*\)?\s*$")


def _split_step(step: str | tuple[str, Sequence[str]]) -> tuple[str, list[str]] | None:
    if isinstance(step, tuple):
        return step[0].lower(), [str(a).lower() for a in step[1]]
    text = step.split(";", 1)[0].strip()
    if not text:
        return None
    m = _STEP.match(text)
    if m is None:
        raise PlanningError(f"cannot read plan step {step!r}; expected '(action arg ...)' or 'action(arg, ...)'")
    args = [a for a in re.split(r"[\s,()]+", m[2]) if a]
    return m[1].lower(), [a.lower() for a in args]


def parse_pddl_plan(task: PddlTask,
                    steps: str | Iterable[str | tuple[str, Sequence[str]]]) -> tuple[Command, ...]:
    """robosr commands for a plan of ``task``'s domain.

    ``steps`` is a plan file's text or its lines (FD's ``sas_plan``: ``(move-in-from-table
    red_cube1 blue_box)``, ``;`` comments ignored), unified-planning's ``name(arg, ...)``
    strings, or ``(name, args)`` pairs.
    """
    if isinstance(steps, str):
        steps = steps.splitlines()
    out: list[Command] = []
    names = task.object_names
    for k, step in enumerate(steps):
        parsed = _split_step(step)
        if parsed is None:
            continue
        action, args = parsed

        def node(a: str, action: str = action, k: int = k) -> str:
            if a not in names:
                raise PlanningError(f"plan step {k} ({action}) names {a!r}, which is not an object of the task")
            return names[a]

        if action in _MOVES:
            src, dst = _MOVES[action]
            want = 1 + (src in (Source.IN, Source.ON)) + (dst is not Dest.TABLE)
            if len(args) != want:
                raise PlanningError(f"plan step {k} ({action}) has {len(args)} arguments; expected {want}")
            x = node(args[0])
            if dst is Dest.TABLE:
                out.append(Command.move(x, "table", Prep.ON))
            else:
                out.append(Command.move(x, node(args[-1]), Prep.IN if dst is Dest.IN else Prep.ON))
        elif action in _TOGGLES:
            want = 1 if action in ("open-object", "close-object") else 3
            if len(args) != want:
                raise PlanningError(f"plan step {k} ({action}) has {len(args)} arguments; expected {want}")
            z = node(args[0])
            out.append(Command.open(z) if _TOGGLES[action] else Command.close(z))
        else:
            known = sorted([*_MOVES, *_TOGGLES])
            raise PlanningError(f"plan step {k} uses unknown action {action!r}; the domain has {known}")
    return tuple(out)
