"""The shared corpus of tiny named tasks, each with one optimal plan and known-bad plans.

Every :class:`CorpusTask` is a GSR-bench wire scene (node and edge strings), a
:class:`~robosr.world.goals.Goal`, one valid *optimal* plan as command strings,
and invalid plans whose *last* command is the first one the world model refuses,
with the :class:`~robosr.world.model.Reason` it must give.  Each task isolates
one rule of FORMAT.md §3 or one goal form, so a failing test names the rule.

Stable API (the benchmark and data-engine tests import it; only add, never rename):

* ``CORPUS: dict[str, CorpusTask]`` — by name;
* :meth:`CorpusTask.graph` / :meth:`CorpusTask.world` / :meth:`CorpusTask.ground_goal`;
* :func:`replay` — run command strings through ``World.apply`` and get every step's outcome.

Invariants (checked by ``tests/test_corpus.py``): every graph validates cleanly, the valid
plan reaches the goal and has the planner's optimal length, ``notes`` lists every step whose
outcome carries a :class:`~robosr.world.model.Note`, and each invalid plan runs cleanly up to
its last command, which fails with ``reason``.

Rule 10 (a container already holds 10 cubes) cannot be reached from a valid GSR scene with
boxes or drawers: a box holds 7 objects and a drawer 8, and the 8th/9th is dropped on the
table first.  It is reachable only through ``move cube in <item>`` (items have no capacity),
whose ``(in)`` edges do not validate, so it is tested on hand-built states in
``tests/world/test_rules.py`` instead of here.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from robosr.schema.graph import SceneGraph
from robosr.schema.wire import from_wire
from robosr.world.commands import parse_command
from robosr.world.goals import AnyOf, Assignment, Goal, GroundGoal, HasState, Located, NotLocated, Selector, ground
from robosr.world.model import Note, Outcome, Reason, State, World

CAB = "short_cabinet"
LOW, MID, HIGH = f"{CAB}/drawer_low", f"{CAB}/drawer_middle", f"{CAB}/drawer_high"


@dataclass(frozen=True, slots=True)
class InvalidPlan:
    """Commands whose last one is the first refused, with the reason it must be refused for."""

    commands: tuple[str, ...]
    reason: Reason

    @property
    def failing_step(self) -> int:
        return len(self.commands) - 1


@dataclass(frozen=True, slots=True)
class CorpusTask:
    name: str
    description: str
    nodes: tuple[str, ...]
    edges: tuple[str, ...]
    goal: Goal
    plan: tuple[str, ...]  # one valid optimal plan
    invalid: tuple[InvalidPlan, ...] = ()
    notes: tuple[tuple[int, Note], ...] = ()  # (step index, note) of the valid plan
    instruction: str = ""

    def graph(self) -> SceneGraph:
        return from_wire(list(self.nodes), list(self.edges))

    def world(self) -> World:
        return World(self.graph())

    def ground_goal(self, world: World | None = None) -> GroundGoal:
        w = world if world is not None else self.world()
        return ground(self.goal, w)


@dataclass(frozen=True, slots=True)
class Replay:
    """Outcome of every command that ran (stops after the first refused one)."""

    outcomes: tuple[Outcome, ...]
    final: State

    @property
    def ok(self) -> bool:
        return all(o.ok for o in self.outcomes)

    @property
    def first_failure(self) -> int | None:
        return next((i for i, o in enumerate(self.outcomes) if not o.ok), None)


def replay(world: World, commands: Sequence[str], start: State | None = None) -> Replay:
    """Parse, resolve and apply ``commands`` in order from ``start`` (default: initial state)."""
    state = world.initial if start is None else start
    outcomes: list[Outcome] = []
    for text in commands:
        act = world.resolve(parse_command(text))
        # resolve() reports unknown names against the initial state; re-anchor on the current one
        out = Outcome(False, state, act.reason, act.args) if isinstance(act, Outcome) else world.apply(state, act)
        outcomes.append(out)
        if not out.ok:
            break
        state = out.state
    return Replay(tuple(outcomes), state)


def _names(*names: str) -> Selector:
    return Selector(names=names)


_CABINET_NODES = (CAB,)
_CABINET_EDGES = (f"{CAB}(on)table",)


def _cabinet(low: str, mid: str, high: str) -> tuple[str, ...]:
    return (*_CABINET_NODES, f"{LOW}({low})", f"{MID}({mid})", f"{HIGH}({high})")


_TASKS: tuple[CorpusTask, ...] = (
    CorpusTask(
        "colour_boxes",
        "colour-matched cubes and mugs into their boxes",
        ("table", "red_box", "blue_box", "red_cube1", "blue_cube1", "red_mug1"),
        ("red_box(on)table", "blue_box(on)table", "red_cube1(on)table", "blue_cube1(on)table", "red_mug1(on)table"),
        Goal((Located(_names("red_cube1", "red_mug1"), "in", "red_box"), Located("blue_cube1", "in", "blue_box"))),
        ("move red_cube1 in red_box", "move blue_cube1 in blue_box", "move red_mug1 in red_box"),
        (
            InvalidPlan(("move red_cube1 into green_box",), Reason.UNKNOWN_TARGET),
            InvalidPlan(("move green_cube1 into red_box",), Reason.UNKNOWN_OBJECT),
            InvalidPlan(("move red_cube1 into red_box", "put red_cube1 in red_box"), Reason.ALREADY_THERE),
            InvalidPlan(("move red_box into blue_box",), Reason.CONTAINER_INTO_CONTAINER),
            InvalidPlan(("move red_cube1 on blue_cube1",), Reason.TARGET_IS_CUBE_OR_MUG),
            InvalidPlan(("move blue_cube1 into red_mug1",), Reason.TARGET_IS_CUBE_OR_MUG),
            InvalidPlan(("move red_cube1 to table",), Reason.ALREADY_THERE),
            InvalidPlan(("move red_cube1 on red_cube1",), Reason.SELF_TARGET),
            InvalidPlan(("move table on red_box",), Reason.NOT_MOVABLE),
        ),
        instruction="put all the mugs and cubes into their corresponding colored boxes",
    ),
    CorpusTask(
        "lid_box_closed",
        "a closed lid box must be opened before anything goes in or on it",
        ("table", "blue_lid_box(closed)", "red_cube1", "red_cube2"),
        ("blue_lid_box(on)table", "red_cube1(on)table", "red_cube2(on)table"),
        Goal((Located(Selector(family="red_cube"), "in", "blue_lid_box"),)),
        ("open blue_lid_box", "move red_cube1 in blue_lid_box", "move red_cube2 in blue_lid_box"),
        (
            InvalidPlan(("move red_cube1 into blue_lid_box",), Reason.TARGET_CLOSED),
            InvalidPlan(("move red_cube1 upon blue_lid_box",), Reason.TARGET_CLOSED),
            InvalidPlan(("open blue_lid_box", "open blue_lid_box"), Reason.ALREADY_OPEN),
            InvalidPlan(("close blue_lid_box",), Reason.ALREADY_CLOSED),
            InvalidPlan(("open red_cube1",), Reason.NOT_OPENABLE),
            InvalidPlan(("open purple_lid_box",), Reason.UNKNOWN_OBJECT),
        ),
        instruction="move all red_cubes into blue_lid_box",
    ),
    CorpusTask(
        "lid_box_source",
        "an object inside a closed lid box cannot be taken out",
        ("table", "blue_lid_box(closed)", "red_cube1"),
        ("blue_lid_box(on)table", "red_cube1(in)blue_lid_box"),
        Goal((Located("red_cube1", "on", "table"),)),
        ("open blue_lid_box", "move red_cube1 to table"),
        (InvalidPlan(("move red_cube1 to table",), Reason.SOURCE_CLOSED),),
    ),
    CorpusTask(
        "stacked_boxes",
        "unstack from the top; boxes only ever go to the table",
        ("table", "red_box", "blue_box", "yellow_box", "red_cube1"),
        ("red_box(on)table", "blue_box(on)red_box", "yellow_box(on)blue_box", "red_cube1(on)table"),
        Goal((Located("red_cube1", "in", "red_box"),)),
        ("move yellow_box to table", "move blue_box to table", "move red_cube1 in red_box"),
        (
            InvalidPlan(("move red_cube1 in red_box",), Reason.TARGET_COVERED),
            InvalidPlan(("move blue_box to table",), Reason.OBJECT_COVERED),
            InvalidPlan(("move yellow_box on red_box",), Reason.CONTAINER_INTO_CONTAINER),
            InvalidPlan(("move yellow_box to table", "move blue_box in yellow_box"), Reason.CONTAINER_INTO_CONTAINER),
        ),
    ),
    CorpusTask(
        "covered_object",
        "rule 3: an object with something on it cannot move",
        ("table", "blue_box", "milk", "yellow_book"),
        ("blue_box(on)table", "milk(on)table", "yellow_book(on)milk"),
        Goal((Located("milk", "in", "blue_box"),)),
        ("move yellow_book to table", "move milk in blue_box"),
        (
            InvalidPlan(("move milk in blue_box",), Reason.OBJECT_COVERED),
            InvalidPlan(("move blue_box on milk",), Reason.TARGET_COVERED),
        ),
    ),
    CorpusTask(
        "cube_in_covered_container",
        "rule 2: a cube in a container with something on it is stuck; other objects hit rule 4",
        ("table", "red_box", "blue_box", "red_cube1", "red_mug1"),
        ("red_box(on)table", "blue_box(on)red_box", "red_cube1(in)red_box", "red_mug1(in)red_box"),
        Goal((Located("red_cube1", "in", "blue_box"),)),
        ("move blue_box to table", "move red_cube1 in blue_box"),
        (
            InvalidPlan(("move red_cube1 in blue_box",), Reason.CUBE_IN_COVERED_CONTAINER),
            InvalidPlan(("move red_mug1 to table",), Reason.SOURCE_COVERED),
            InvalidPlan(("move red_box to table",), Reason.OBJECT_COVERED),
        ),
    ),
    CorpusTask(
        "drawer_target",
        "drawer rule on the target: open the low drawer only after closing the one above",
        ("table", *_cabinet("closed", "closed", "open"), "milk"),
        (*_CABINET_EDGES, "milk(on)table"),
        Goal((Located("milk", "in", LOW),)),
        (f"close {HIGH}", f"open {LOW}", f"move milk in {LOW}"),
        (
            InvalidPlan((f"move milk in {LOW}",), Reason.TARGET_CLOSED),
            InvalidPlan((f"open {LOW}", f"move milk in {LOW}"), Reason.TARGET_DRAWER_BLOCKED),
            InvalidPlan((f"move milk on {LOW}",), Reason.TARGET_CLOSED),
            InvalidPlan((f"move {LOW} to table",), Reason.NOT_MOVABLE),
        ),
        instruction="put the milk into drawer_low",
    ),
    CorpusTask(
        "drawer_source",
        "drawer rule on the source: close the drawer above before taking something out",
        ("table", *_cabinet("open", "open", "closed"), "ketchup"),
        (*_CABINET_EDGES, f"ketchup(in){LOW}"),
        Goal((Located("ketchup", "on", "table"),)),
        (f"close {MID}", "move ketchup to table"),
        (
            InvalidPlan(("move ketchup to table",), Reason.SOURCE_DRAWER_BLOCKED),
            InvalidPlan((f"close {LOW}", "move ketchup to table"), Reason.SOURCE_CLOSED),
            InvalidPlan((f"open {HIGH}", f"close {MID}", "move ketchup to table"), Reason.SOURCE_DRAWER_BLOCKED),
        ),
    ),
    CorpusTask(
        "carry_box",
        "a box's contents stay in it when the box moves",
        ("table", "red_box", "blue_box", "red_cube1", "yellow_cube1"),
        ("blue_box(on)table", "red_box(on)blue_box", "red_cube1(in)red_box", "yellow_cube1(on)table"),
        Goal((Located("red_box", "on", "table"), Located("red_cube1", "in", "red_box"),
              Located("yellow_cube1", "in", "blue_box"))),
        ("move red_box to table", "move yellow_cube1 in blue_box"),
        (InvalidPlan(("move yellow_cube1 in blue_box",), Reason.TARGET_COVERED),),
    ),
    CorpusTask(
        "box_overflow",
        "a box holds 7 objects: the 8th is a valid command that lands on the table",
        ("table", "blue_box", "red_box", *(f"red_cube{k}" for k in range(1, 9))),
        ("blue_box(on)table", "red_box(on)table", *(f"red_cube{k}(on)table" for k in range(1, 8)),
         "red_cube8(in)red_box"),
        Goal((Located(_names(*(f"red_cube{k}" for k in range(1, 8))), "in", "blue_box"),
              Located("red_cube8", "on", "table"))),
        (*(f"move red_cube{k} in blue_box" for k in range(1, 9)),),
        (InvalidPlan(("move red_cube1 in blue_box", "move red_cube1 into blue_box"), Reason.ALREADY_THERE),
         InvalidPlan(("move red_box into blue_box",), Reason.CONTAINER_INTO_CONTAINER)),
        notes=((7, Note.OVERFLOW_TO_TABLE),),
    ),
    CorpusTask(
        "distinct_drawers",
        "named items into different drawers (GSR distinct-drawer task)",
        ("table", *_cabinet("closed", "closed", "closed"), "milk", "popcorn", "yellow_book"),
        (*_CABINET_EDGES, "milk(on)table", "popcorn(on)table", "yellow_book(on)table"),
        Goal((Assignment(("milk", "popcorn", "yellow_book"), "in", (LOW, MID, HIGH), distinct=True),
              *(NotLocated(Selector(exclude=("milk", "popcorn", "yellow_book"),
                                    exclude_categories=("drawer", "cabinet")), "at", d) for d in (LOW, MID, HIGH)))),
        (f"open {LOW}", f"move milk in {LOW}", f"open {MID}", f"move popcorn in {MID}", f"open {HIGH}",
         f"move yellow_book in {HIGH}"),
        (InvalidPlan((f"open {HIGH}", f"open {MID}", f"move milk in {MID}"), Reason.TARGET_DRAWER_BLOCKED),),
        instruction="place the milk, the popcorn, and the book into different drawer layers of the cabinet.",
    ),
    CorpusTask(
        "colour_per_drawer",
        "one colour per drawer level; nothing else in the drawers",
        ("table", *_cabinet("closed", "closed", "closed"), "red_cube1", "red_mug1", "blue_cube1", "blue_mug1",
         "milk"),
        (*_CABINET_EDGES, "red_cube1(on)table", "red_mug1(on)table", "blue_cube1(on)table", "blue_mug1(on)table",
         "milk(on)table"),
        Goal((Assignment((_names("red_cube1", "red_mug1"), _names("blue_cube1", "blue_mug1")), "in",
                         (LOW, MID, HIGH), distinct=True),
              *(NotLocated("milk", "at", d) for d in (LOW, MID, HIGH)))),
        (f"open {LOW}", f"move red_cube1 in {LOW}", f"move red_mug1 in {LOW}", f"open {MID}",
         f"move blue_cube1 in {MID}", f"move blue_mug1 in {MID}"),
        (InvalidPlan((f"open {LOW}", f"move red_cube1 in {LOW}", f"open {MID}", f"move red_mug1 in {LOW}"),
                     Reason.TARGET_DRAWER_BLOCKED),),
        instruction="Put all the cubes and mugs into the drawers by color, one color per drawer level",
    ),
    CorpusTask(
        "clear_drawer",
        "forbidden relation: no other object may stay in drawer_low",
        ("table", *_cabinet("open", "closed", "closed"), "milk", "red_cube1"),
        (*_CABINET_EDGES, f"milk(in){LOW}", "red_cube1(on)table"),
        Goal((Located("red_cube1", "in", LOW), NotLocated(Selector(exclude=("red_cube1",)), "at", LOW))),
        ("move milk to table", f"move red_cube1 in {LOW}"),
        (InvalidPlan((f"move milk in {LOW}",), Reason.ALREADY_THERE),
         InvalidPlan((f"move {CAB} to table",), Reason.NOT_MOVABLE)),
    ),
    CorpusTask(
        "any_box",
        "alternatives: either box will do, and the closed lid box is the cheaper one",
        ("table", "red_box", "blue_box", "yellow_box", "yellow_lid_box(closed)", "red_cube1"),
        ("red_box(on)table", "blue_box(on)red_box", "yellow_box(on)blue_box", "yellow_lid_box(on)table",
         "red_cube1(on)table"),
        Goal((AnyOf((Goal((Located("red_cube1", "in", "red_box"),)),
                     Goal((Located("red_cube1", "in", "yellow_lid_box"),)))),)),
        ("open yellow_lid_box", "move red_cube1 in yellow_lid_box"),
        (InvalidPlan(("move red_cube1 in red_box",), Reason.TARGET_COVERED),),
    ),
    CorpusTask(
        "all_on_table",
        "put all the cubes on the table, one of them from a closed lid box",
        ("table", "red_box", "blue_lid_box(closed)", "red_cube1", "blue_cube1", "yellow_cube1", "red_mug1"),
        ("red_box(on)table", "blue_lid_box(on)table", "red_cube1(in)red_box", "blue_cube1(in)blue_lid_box",
         "yellow_cube1(on)table", "red_mug1(in)red_box"),
        Goal((Located(Selector(categories=("cube",)), "on", "table"),)),
        ("move red_cube1 to table", "open blue_lid_box", "move blue_cube1 to table"),
        (InvalidPlan(("move blue_cube1 to table",), Reason.SOURCE_CLOSED),
         InvalidPlan(("move yellow_cube1 on table",), Reason.ALREADY_THERE)),
        instruction="put all the cubes on the table",
    ),
    CorpusTask(
        "close_after",
        "required state: put the cube in, then close the lid",
        ("table", "blue_lid_box(open)", "red_cube1"),
        ("blue_lid_box(on)table", "red_cube1(on)table"),
        Goal((Located("red_cube1", "in", "blue_lid_box"), HasState("blue_lid_box", "closed"))),
        ("move red_cube1 in blue_lid_box", "close blue_lid_box"),
        (InvalidPlan(("close blue_lid_box", "move red_cube1 in blue_lid_box"), Reason.TARGET_CLOSED),),
    ),
    CorpusTask(
        "already_done",
        "the goal holds initially: the optimal plan is empty",
        ("table", "red_box", "red_cube1"),
        ("red_box(on)table", "red_cube1(in)red_box"),
        Goal((Located("red_cube1", "in", "red_box"),)),
        (),
        (InvalidPlan(("move red_cube1 into red_box",), Reason.ALREADY_THERE),),
    ),
    CorpusTask(
        "into_own_contents",
        "a box cannot go onto something inside it",
        ("table", "red_box", "milk", "yellow_book"),
        ("red_box(on)table", "milk(in)red_box", "yellow_book(on)table"),
        Goal((Located("yellow_book", "on", "milk"),)),
        ("move yellow_book on milk",),
        (InvalidPlan(("move red_box on milk",), Reason.TARGET_INSIDE_OBJECT),),
    ),
)

CORPUS: dict[str, CorpusTask] = {t.name: t for t in _TASKS}
assert len(CORPUS) == len(_TASKS), "corpus task names must be unique"

__all__ = ["CORPUS", "CorpusTask", "InvalidPlan", "Replay", "replay"]
