"""GSR-bench world model: compiled scene, immutable states, precondition rules, effects.

A :class:`World` is compiled once from a scene graph (names, kinds, drawer
order, capacities); a :class:`State` is a pair of small tuples so it hashes
fast for search.  :meth:`World.apply` is pure: it returns an :class:`Outcome`
with the new state, or the first failing rule of FORMAT.md §3 with its reason
code and a readable message.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from enum import StrEnum

from robosr.errors import SceneGraphError
from robosr.schema.graph import CLOSED, OPEN, Edge, Node, SceneGraph
from robosr.schema.vocab import DEFAULT_RELATIONS, HAND, TABLE, RelationKind
from robosr.world import gsr
from robosr.world.commands import Command, Prep, Verb, format_command
from robosr.world.profiles import Profile, profile_of

ON, IN, OUT = 0, 1, 2
REL_NAMES = ("on", "in", "out")
_REL_CODE = {"on": ON, "in": IN, "out": OUT}
NOWHERE = -1
MAX_CUBES = 10

_DRAWER_LEVEL = {"low": 0, "bottom": 0, "lower": 0, "middle": 1, "mid": 1, "center": 1, "high": 2, "top": 2,
                 "upper": 2}


class Reason(StrEnum):
    """Why a command was refused; the value is a stable code, ``rule`` the FORMAT.md §3 number."""

    UNKNOWN_OBJECT = "unknown_object"
    UNKNOWN_TARGET = "unknown_target"
    NOT_MOVABLE = "not_movable"
    SELF_TARGET = "self_target"
    CUBE_IN_COVERED_CONTAINER = "cube_in_covered_container"
    OBJECT_COVERED = "object_covered"
    SOURCE_CLOSED = "source_closed"
    SOURCE_COVERED = "source_covered"
    SOURCE_DRAWER_BLOCKED = "source_drawer_blocked"
    CONTAINER_INTO_CONTAINER = "container_into_container"
    TARGET_IS_CUBE_OR_MUG = "target_is_cube_or_mug"
    TARGET_COVERED = "target_covered"
    TARGET_CLOSED = "target_closed"
    TARGET_DRAWER_BLOCKED = "target_drawer_blocked"
    TARGET_FULL = "target_full"
    ALREADY_THERE = "already_there"
    TARGET_INSIDE_OBJECT = "target_inside_object"
    NOT_OPENABLE = "not_openable"
    ALREADY_OPEN = "already_open"
    ALREADY_CLOSED = "already_closed"

    @property
    def rule(self) -> int | None:
        return _RULES.get(self)

    @property
    def hallucination(self) -> bool:
        """The command names something that is not in the scene."""
        return self in (Reason.UNKNOWN_OBJECT, Reason.UNKNOWN_TARGET)

    @property
    def common_sense(self) -> bool:
        """Physically implausible regardless of the current state (paper's CSR error)."""
        return self in (Reason.CONTAINER_INTO_CONTAINER, Reason.TARGET_IS_CUBE_OR_MUG, Reason.NOT_MOVABLE,
                        Reason.SELF_TARGET, Reason.NOT_OPENABLE, Reason.TARGET_INSIDE_OBJECT)


_RULES = {
    Reason.UNKNOWN_OBJECT: 1, Reason.UNKNOWN_TARGET: 1, Reason.CUBE_IN_COVERED_CONTAINER: 2,
    Reason.OBJECT_COVERED: 3, Reason.SOURCE_CLOSED: 4, Reason.SOURCE_COVERED: 4, Reason.SOURCE_DRAWER_BLOCKED: 4,
    Reason.CONTAINER_INTO_CONTAINER: 5, Reason.TARGET_IS_CUBE_OR_MUG: 6, Reason.TARGET_COVERED: 7,
    Reason.TARGET_CLOSED: 8, Reason.TARGET_DRAWER_BLOCKED: 9, Reason.TARGET_FULL: 10, Reason.ALREADY_THERE: 11,
}

_MESSAGES = {
    Reason.UNKNOWN_OBJECT: "{x!r} is not in the scene",
    Reason.UNKNOWN_TARGET: "target {y!r} is not in the scene",
    Reason.NOT_MOVABLE: "{x!r} cannot be moved (it is fixed furniture or a part)",
    Reason.SELF_TARGET: "{x!r} cannot be moved onto or into itself",
    Reason.CUBE_IN_COVERED_CONTAINER: "cube {x!r} is inside {p!r}, which has {b!r} on it",
    Reason.OBJECT_COVERED: "{b!r} is on {x!r}; move it first",
    Reason.SOURCE_CLOSED: "{x!r} is inside {p!r}, which is closed",
    Reason.SOURCE_COVERED: "{x!r} is inside {p!r}, which has {b!r} on it",
    Reason.SOURCE_DRAWER_BLOCKED: "{x!r} is in {p!r}, but {b!r} above it is open (drawer rule)",
    Reason.CONTAINER_INTO_CONTAINER: "{x!r} and {y!r} are both containers; boxes only go to the table",
    Reason.TARGET_IS_CUBE_OR_MUG: "nothing can be put on or in {y!r} (a cube or mug)",
    Reason.TARGET_COVERED: "{b!r} is on {y!r}; clear it first",
    Reason.TARGET_CLOSED: "{y!r} is closed; open it first",
    Reason.TARGET_DRAWER_BLOCKED: "{y!r} can only receive objects while {b!r} above it is closed (drawer rule)",
    Reason.TARGET_FULL: "{y!r} already holds 10 cubes",
    Reason.ALREADY_THERE: "{x!r} is already {rel} {y!r} (already completed)",
    Reason.TARGET_INSIDE_OBJECT: "{y!r} is inside {x!r}; an object cannot go into its own contents",
    Reason.NOT_OPENABLE: "{x!r} has no open/closed state",
    Reason.ALREADY_OPEN: "{x!r} is already open",
    Reason.ALREADY_CLOSED: "{x!r} is already closed",
}


class Note(StrEnum):
    """Something a valid command did that the command text did not say."""

    OVERFLOW_TO_TABLE = "overflow_to_table"  # container full: the simulator drops it on the table
    NO_EFFECT = "no_effect"  # gsr: accepted, nothing moved, no completion signal (a silent refusal)
    NO_COMPLETION = "no_completion"  # gsr: accepted, the state changed, but completion is never signalled


@dataclass(frozen=True, slots=True)
class State:
    """``loc[i] = parent * 4 + rel`` (or ``-1``) and a bitmask of open objects."""

    loc: tuple[int, ...]
    opened: int


@dataclass(frozen=True, slots=True)
class Action:
    """A command resolved to object indices; ``verb`` 0 move, 1 open, 2 close."""

    verb: int
    x: int
    y: int = -1
    rel: int = IN


MOVE, OPEN_V, CLOSE_V = 0, 1, 2


@dataclass(frozen=True, slots=True)
class Outcome:
    ok: bool
    state: State
    reason: Reason | None = None
    args: tuple[tuple[str, str], ...] = ()
    note: Note | None = None

    @property
    def message(self) -> str:
        if self.reason is None:
            return "ok" if self.note is None else f"ok ({self.note.value})"
        return f"rule {self.reason.rule}: " * (self.reason.rule is not None) + _MESSAGES[self.reason].format(
            **dict(self.args)
        )


def _drawer_level(node: Node) -> float:
    if node.geometry is not None and node.geometry.pose is not None:
        return node.geometry.pose.position[1]
    part = node.id.rsplit("/", 1)[-1]
    for token in reversed(re.split(r"[_\-]", part)):
        if token in _DRAWER_LEVEL:
            return _DRAWER_LEVEL[token]
        if token.isdigit():
            return int(token)
    return 0


class World:
    """Static facts of one scene, compiled for fast rule checks."""

    __slots__ = (
        "_base_loc_edges",
        "above",
        "base",
        "can_contain",
        "capacity",
        "category",
        "closable_target",
        "container_ids",
        "cube_or_mug_name",
        "hand",
        "index",
        "initial",
        "is_container",
        "is_cube",
        "is_drawer",
        "movable",
        "n",
        "names",
        "nodes",
        "openable",
        "profile",
        "table",
    )

    def __init__(self, graph: SceneGraph, profile: Profile | str = Profile.ROBOSR) -> None:
        self.profile = profile_of(profile)
        self.base = graph
        self.nodes = graph.nodes
        self.names = tuple(n.id for n in graph.nodes)
        if len(set(self.names)) != len(self.names):
            raise SceneGraphError("cannot compile a world from a graph with duplicate node ids")
        self.index = {name: i for i, name in enumerate(self.names)}
        self.n = n = len(self.names)
        self.table = self.index.get(TABLE, -1)
        self.hand = n
        self.movable = tuple(nd.affordances.movable for nd in graph.nodes)
        self.category = tuple(nd.category for nd in graph.nodes)
        self.is_cube = tuple(nd.category == "cube" for nd in graph.nodes)
        self.cube_or_mug_name = tuple("cube" in nd.id or "mug" in nd.id for nd in graph.nodes)
        self.is_container = tuple(nd.category in ("box", "lid_box", "drawer") for nd in graph.nodes)
        self.can_contain = tuple(nd.affordances.container for nd in graph.nodes)
        self.is_drawer = tuple(nd.category == "drawer" for nd in graph.nodes)
        self.openable = tuple(nd.affordances.openable for nd in graph.nodes)
        self.closable_target = tuple(nd.category in ("lid_box", "drawer") for nd in graph.nodes)
        self.capacity = tuple(nd.affordances.capacity for nd in graph.nodes)
        self.container_ids = tuple(i for i in range(n) if self.is_container[i])
        parent_of: dict[str, str] = {}
        for e in graph.edges:
            if e.relation == "part_of":
                parent_of.setdefault(e.subject, e.object)
        above: list[tuple[int, ...]] = [()] * n
        drawers = [i for i in range(n) if self.is_drawer[i]]
        for i in drawers:
            cab = parent_of.get(self.names[i], self.names[i].rsplit("/", 1)[0])
            lvl = _drawer_level(graph.nodes[i])
            above[i] = tuple(
                j for j in drawers
                if j != i and parent_of.get(self.names[j], self.names[j].rsplit("/", 1)[0]) == cab
                and _drawer_level(graph.nodes[j]) > lvl
            )
        self.above = tuple(above)
        loc = [NOWHERE] * n
        base_loc_edges: list[Edge | None] = [None] * n
        for e in graph.edges:
            spec = DEFAULT_RELATIONS.get(e.relation)
            if spec is None or spec.kind is not RelationKind.LOCATION or e.subject not in self.index:
                continue
            i = self.index[e.subject]
            if loc[i] != NOWHERE:
                continue  # first location edge wins, as in the official scorer
            if e.object == HAND:
                p = self.hand
            elif e.object in self.index:
                p = self.index[e.object]
            else:
                raise SceneGraphError(f"edge {e} names unknown node {e.object!r}")
            loc[i] = p * 4 + _REL_CODE[e.relation]
            base_loc_edges[i] = e
        self._base_loc_edges = tuple(base_loc_edges)
        opened = 0
        for i, nd in enumerate(graph.nodes):
            if nd.state == OPEN:
                opened |= 1 << i
        self.initial = State(tuple(loc), opened)

    # -- names -----------------------------------------------------------------
    def resolve_name(self, name: str, *, lenient: bool = False) -> int | None:
        """Index of ``name``; with ``lenient`` a unique part suffix (``drawer_low``) also resolves."""
        i = self.index.get(name)
        if i is not None or not lenient:
            return i
        hits = [j for j, full in enumerate(self.names) if full.endswith("/" + name)]
        return hits[0] if len(hits) == 1 else None

    def resolve(self, cmd: Command, *, lenient: bool = False, state: State | None = None) -> Action | Outcome:
        """An :class:`Action`, or a refusing :class:`Outcome` (rule 1) for unknown names.  Under ``gsr``,
        ``table`` is no movable source, and an unknown ``open``/``close`` name that occurs inside an
        edge of ``state``'s graph counts as found but stateless (the validator's substring look-up)."""
        x = self.resolve_name(cmd.obj, lenient=lenient)
        gsr_profile = self.profile is Profile.GSR
        if x is None and gsr_profile and cmd.verb is not Verb.MOVE and self._in_edge_text(cmd.obj, state):
            return Outcome(False, self.initial, Reason.NOT_OPENABLE, (("x", cmd.obj),))
        if x is None or (x == self.table and cmd.verb is Verb.MOVE and gsr_profile):
            return Outcome(False, self.initial, Reason.UNKNOWN_OBJECT, (("x", cmd.obj),))
        if cmd.verb is Verb.OPEN:
            return Action(OPEN_V, x)
        if cmd.verb is Verb.CLOSE:
            return Action(CLOSE_V, x)
        assert cmd.target is not None
        y = self.resolve_name(cmd.target, lenient=lenient)
        if y is None:
            return Outcome(False, self.initial, Reason.UNKNOWN_TARGET, (("x", cmd.obj), ("y", cmd.target)))
        return Action(MOVE, x, y, IN if cmd.prep is Prep.IN else ON)

    def _in_edge_text(self, name: str, state: State | None) -> bool:
        st = self.initial if state is None else state
        for i in range(self.n):
            e = self.location_edge(st, i)
            if e is not None and name in f"{e.subject}({e.relation}){e.object}":
                return True
        return any(name in f"{e.subject}({e.relation}){e.object}" for e in self.base.edges
                   if e.relation != "part_of" and e.relation not in REL_NAMES)

    def command(self, action: Action) -> Command:
        x = self.names[action.x]
        if action.verb == OPEN_V:
            return Command.open(x)
        if action.verb == CLOSE_V:
            return Command.close(x)
        return Command.move(x, self.names[action.y], Prep.IN if action.rel == IN else Prep.ON)

    def text(self, action: Action) -> str:
        return format_command(self.command(action))

    # -- queries -----------------------------------------------------------------
    def is_open(self, state: State, i: int) -> bool:
        return bool(state.opened >> i & 1)

    def on_top(self, state: State, i: int) -> int:
        """Index of some object ``(on)`` i, or -1."""
        code = i * 4 + ON
        loc = state.loc
        return loc.index(code) if code in loc else -1

    def drawer_blocker(self, state: State, i: int) -> int:
        """An open drawer above drawer ``i`` (drawer rule), or -1."""
        opened = state.opened
        for j in self.above[i]:
            if opened >> j & 1:
                return j
        return -1

    def contents(self, state: State, i: int) -> Iterator[int]:
        code = i * 4 + IN
        return (j for j, c in enumerate(state.loc) if c == code)

    def ancestors(self, state: State, i: int) -> Iterator[int]:
        seen = 0
        c = state.loc[i]
        while c >= 0 and seen <= self.n:
            p = c >> 2
            if p >= self.n:
                return
            yield p
            c = state.loc[p]
            seen += 1

    # -- the rules -----------------------------------------------------------------
    def apply(self, state: State, action: Action) -> Outcome:
        if action.verb == MOVE:
            if self.profile is Profile.GSR:
                return gsr.move(self, state, action.x, action.y, action.rel)
            return self.move(state, action.x, action.y, action.rel)
        return self.toggle(state, action.x, action.verb == OPEN_V)

    def toggle(self, state: State, z: int, to_open: bool) -> Outcome:
        if not self.openable[z]:
            return Outcome(False, state, Reason.NOT_OPENABLE, (("x", self.names[z]),))
        bit = 1 << z
        if bool(state.opened & bit) == to_open:
            return Outcome(False, state, Reason.ALREADY_OPEN if to_open else Reason.ALREADY_CLOSED,
                           (("x", self.names[z]),))
        return Outcome(True, State(state.loc, state.opened ^ bit))

    def move(self, state: State, x: int, y: int, rel: int) -> Outcome:
        names = self.names
        loc = state.loc
        if not self.movable[x]:
            return Outcome(False, state, Reason.NOT_MOVABLE, (("x", names[x]),))
        if x == y:
            return Outcome(False, state, Reason.SELF_TARGET, (("x", names[x]),))
        lx = loc[x]
        px = lx >> 2 if lx >= 0 else -1
        inside = lx >= 0 and lx & 3 == IN and px < self.n
        if inside:
            cover = self.on_top(state, px) if px != self.table else -1
            if cover >= 0 and self.is_cube[x]:
                return Outcome(False, state, Reason.CUBE_IN_COVERED_CONTAINER,
                               (("x", names[x]), ("p", names[px]), ("b", names[cover])))
        top = self.on_top(state, x)
        if top >= 0:
            return Outcome(False, state, Reason.OBJECT_COVERED, (("x", names[x]), ("b", names[top])))
        if inside:
            if self.openable[px] and not state.opened >> px & 1:
                return Outcome(False, state, Reason.SOURCE_CLOSED, (("x", names[x]), ("p", names[px])))
            if cover >= 0:
                return Outcome(False, state, Reason.SOURCE_COVERED,
                               (("x", names[x]), ("p", names[px]), ("b", names[cover])))
            if self.is_drawer[px]:
                b = self.drawer_blocker(state, px)
                if b >= 0:
                    return Outcome(False, state, Reason.SOURCE_DRAWER_BLOCKED,
                                   (("x", names[x]), ("p", names[px]), ("b", names[b])))
        if y == self.table:
            code = y * 4 + ON
        else:
            if self.is_container[x] and self.is_container[y]:
                return Outcome(False, state, Reason.CONTAINER_INTO_CONTAINER, (("x", names[x]), ("y", names[y])))
            if self.cube_or_mug_name[y]:
                return Outcome(False, state, Reason.TARGET_IS_CUBE_OR_MUG, (("y", names[y]),))
            b = self.on_top(state, y)
            if b >= 0:
                return Outcome(False, state, Reason.TARGET_COVERED, (("y", names[y]), ("b", names[b])))
            if self.closable_target[y] and not state.opened >> y & 1:
                return Outcome(False, state, Reason.TARGET_CLOSED, (("y", names[y]),))
            if self.is_drawer[y]:
                b = self.drawer_blocker(state, y)
                if b >= 0:
                    return Outcome(False, state, Reason.TARGET_DRAWER_BLOCKED, (("y", names[y]), ("b", names[b])))
            code = y * 4 + rel
            if self.is_cube[x] and rel == IN and loc.count(code) >= MAX_CUBES:
                is_cube = self.is_cube
                if sum(1 for j, c in enumerate(loc) if c == code and is_cube[j]) >= MAX_CUBES:
                    return Outcome(False, state, Reason.TARGET_FULL, (("y", names[y]),))
            if rel == IN and not self.can_contain[y]:
                code = y * 4 + ON  # "in" something that cannot contain (milk, a book): it lands on top
        if lx == code:
            return Outcome(False, state, Reason.ALREADY_THERE,
                           (("x", names[x]), ("y", names[y]), ("rel", REL_NAMES[code & 3])))
        if y != self.table:
            c = loc[y]
            depth = 0
            while c >= 0 and depth < self.n:
                p = c >> 2
                if p == x:
                    return Outcome(False, state, Reason.TARGET_INSIDE_OBJECT, (("x", names[x]), ("y", names[y])))
                if p >= self.n:
                    break
                c = loc[p]
                depth += 1
            cap = self.capacity[y]
            if rel == IN and cap is not None and loc.count(code) >= cap:
                if self.table < 0 or lx == self.table * 4 + ON:
                    return Outcome(True, state, note=Note.OVERFLOW_TO_TABLE)
                code = self.table * 4 + ON
                return Outcome(True, State(loc[:x] + (code,) + loc[x + 1:], state.opened),
                               note=Note.OVERFLOW_TO_TABLE)
        return Outcome(True, State(loc[:x] + (code,) + loc[x + 1:], state.opened))

    # -- back to a graph ---------------------------------------------------------
    def location_edge(self, state: State, i: int) -> Edge | None:
        c = state.loc[i]
        if c < 0:
            return None
        p = c >> 2
        return Edge(self.names[i], REL_NAMES[c & 3], HAND if p == self.n else self.names[p])

    def to_graph(self, state: State) -> SceneGraph:
        """The scene graph of ``state``: location edges updated in place, states in node names,
        spatial relations of objects that moved (or whose container moved) dropped as stale."""
        base_loc = self.initial.loc
        moved = {i for i in range(self.n) if state.loc[i] != base_loc[i]}
        if moved:
            changed = True
            while changed:
                changed = False
                for i in range(self.n):
                    if i not in moved and state.loc[i] >= 0 and (state.loc[i] >> 2) in moved:
                        moved.add(i)
                        changed = True
        moved_names = {self.names[i] for i in moved}
        edges: list[Edge] = []
        placed: set[int] = set()
        for e in self.base.edges:
            k = self.index.get(e.subject)
            spec = DEFAULT_RELATIONS.get(e.relation)
            if k is not None and spec is not None and spec.kind is RelationKind.LOCATION:
                if self._base_loc_edges[k] is e and k not in placed:
                    new = self.location_edge(state, k)
                    if new is not None:
                        edges.append(new)
                    placed.add(k)
                continue
            if spec is not None and spec.kind is RelationKind.SPATIAL and (
                e.subject in moved_names or e.object in moved_names
            ):
                continue
            edges.append(e)
        for i in range(self.n):
            if i not in placed:
                new = self.location_edge(state, i)
                if new is not None:
                    edges.append(new)
        nodes = tuple(
            nd if not self.openable[i] else nd.with_state(OPEN if state.opened >> i & 1 else CLOSED)
            for i, nd in enumerate(self.nodes)
        )
        return SceneGraph(nodes, tuple(edges))

    def state_of(self, graph: SceneGraph) -> State:
        """The state of ``graph`` over this world's objects (same node ids required)."""
        if tuple(n.id for n in graph.nodes) == self.names:
            return World(graph, self.profile).initial
        other = World(graph, self.profile)
        if set(other.names) != set(self.names):
            missing = sorted(set(self.names) ^ set(other.names))
            raise SceneGraphError(f"graph has different objects than this world: {missing}")
        loc = []
        for name in self.names:
            c = other.initial.loc[other.index[name]]
            if c < 0:
                loc.append(NOWHERE)
                continue
            p = c >> 2
            pi = self.hand if p == other.n else self.index[other.names[p]]
            loc.append(pi * 4 + (c & 3))
        opened = 0
        for i, name in enumerate(self.names):
            if other.initial.opened >> other.index[name] & 1:
                opened |= 1 << i
        return State(tuple(loc), opened)


@dataclass(frozen=True, slots=True)
class GraphOutcome:
    """Result of applying a text command to a scene graph."""

    ok: bool
    graph: SceneGraph
    reason: Reason | None
    message: str
    note: Note | None = None


def apply_command(graph: SceneGraph, command: Command | str, *, lenient: bool = False,
                  profile: Profile | str = Profile.ROBOSR) -> GraphOutcome:
    """Pure graph-level step: parse (if text), resolve, apply.  Parse errors raise
    :class:`~robosr.errors.CommandParseError`; refused commands come back as outcomes.
    Under ``profile="gsr"`` text is read by the benchmark's validator."""
    from robosr.world.commands import parse_command

    world = World(graph, profile)
    if isinstance(command, str):
        cmd = gsr.parse_validator_command(command) if world.profile is Profile.GSR else parse_command(command)
    else:
        cmd = command
    act = world.resolve(cmd, lenient=lenient)
    if isinstance(act, Outcome):
        return GraphOutcome(False, graph, act.reason, act.message)
    out = world.apply(world.initial, act)
    if not out.ok:
        return GraphOutcome(False, graph, out.reason, out.message)
    return GraphOutcome(True, world.to_graph(out.state), None, out.message, out.note)
