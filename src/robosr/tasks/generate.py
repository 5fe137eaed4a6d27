"""Seeded procedural GSR-bench suites: any number of tasks for each of the nine cells.

Scenes follow the paper's cell descriptions and GSR naming (colours in
``colorIndex`` order, ``<c>_cube<k>`` counted per colour, ``<c>_box``,
``<c>_lid_box``, ``short_cabinet/drawer_low|middle|high``), 10-17 nodes:

* SOD: colour-matched cubes / mugs into a box among distractors (other colours,
  the other kind in the same colour, LIBERO assets, objects already in the box).
* SAS: a closed lid box (simple), stacked boxes with objects inside (general),
  drawer blocking by open drawers above the target (complex).
* GCG: colour sorting into corresponding (stacked) boxes (simple), named items
  into different drawers (general), one colour per drawer level (complex).

Every task is checked when generated: the scene validates, the official judge
reads the first phrasing to exactly the intended objects and target, and the
optimal planner solves the evaluator goal within :data:`MAX_PLAN` commands;
otherwise the draw is repeated.  Everything is a function of ``seed`` and the
task's cell and index, so a task does not change when ``per_cell`` or ``cells``
do.
"""

from __future__ import annotations

import random
from collections.abc import Iterable
from dataclasses import dataclass, field, replace

from robosr.errors import ConfigError, GsrFormatError, InstructionError
from robosr.planning.search import plan
from robosr.schema.graph import Geometry, Pose, SceneGraph
from robosr.schema.validate import validate
from robosr.schema.vocab import COLOURS
from robosr.schema.wire import from_wire
from robosr.tasks.gsr.configs import number_range
from robosr.tasks.gsr.judge import JudgeKind, JudgeSpec, evaluator_goal, read_instruction
from robosr.tasks.task import LEVELS, SUITES, Task
from robosr.world.goals import ground
from robosr.world.model import World

MAX_PLAN = 12  # commands; leaves room within GSR's ~14-command budget
MAX_ATTEMPTS = 200
MIN_NODES, MAX_NODES = 10, 17  # the sizes of GSR-bench's own configs
BOX_COLOURS = ("red", "yellow", "blue")  # GSR boxes and mugs come in these three
ALL_CELLS = tuple((s, lv) for s in SUITES for lv in LEVELS)
LIBERO_DISTRACTORS = ("porcelain_mug", "white_yellow_mug", "red_coffee_mug", "milk", "ketchup", "plate",
                      "chocolate_pudding", "orange_juice", "popcorn")
NAMED_ITEMS = ("milk", "popcorn", "yellow_book", "ketchup", "orange_juice", "chocolate_pudding")
ITEM_WORDS = {"yellow_book": "book", "orange_juice": "orange juice", "chocolate_pudding": "chocolate pudding"}
DRAWERS = ("drawer_low", "drawer_middle", "drawer_high")
CABINET = "short_cabinet"


@dataclass
class _Obj:
    name: str
    kind: str  # box | lid_box | mug | cube | asset | cabinet | drawer
    parent: str = "table"
    rel: str = "on"
    state: str | None = None


@dataclass
class _Scene:
    """A scene under construction, in GSR node order."""

    rng: random.Random
    objs: list[_Obj] = field(default_factory=list)
    counters: dict[str, int] = field(default_factory=dict)

    def add(self, kind: str, colour: str | None = None, *, asset: str | None = None, parent: str = "table",
            rel: str | None = None, state: str | None = None) -> str:
        if kind in ("box", "lid_box"):
            name = f"{colour}_{kind}"
        elif kind in ("mug", "cube"):
            key = f"{colour}_{kind}"
            self.counters[key] = self.counters.get(key, 0) + 1
            name = f"{key}{self.counters[key]}"
        else:
            assert asset is not None
            name = asset
        self.objs.append(_Obj(name, kind, parent, rel or ("in" if parent != "table" and kind not in ("box", "lid_box")
                                                         else "on"), state))
        return name

    def cabinet(self, open_levels: Iterable[str] = ()) -> None:
        self.objs.append(_Obj(CABINET, "cabinet"))
        opened = set(open_levels)
        for d in DRAWERS:
            self.objs.append(_Obj(f"{CABINET}/{d}", "drawer", "", "", "open" if d in opened else "closed"))

    def graph(self) -> SceneGraph:
        nodes = ["table"] + [o.name + (f"({o.state})" if o.state else "") for o in self.objs]
        edges = [f"{o.name}({o.rel}){o.parent}" for o in self.objs if o.kind != "drawer"]
        geometry = self._layout()
        return from_wire(nodes, edges, geometry=geometry)

    def _layout(self) -> dict[str, Geometry]:
        """Poses like GSR-bench's: objects spread on the table, stacked boxes 8.5 higher, contents inside."""
        rng = self.rng
        pos: dict[str, tuple[float, float, float]] = {}
        spots: list[tuple[float, float]] = []
        height = {"box": 6.5, "lid_box": 6.5, "mug": 4.5, "cube": 3.5, "cabinet": 11.5, "asset": 4.0}
        drawer_y = {"drawer_low": 5.0, "drawer_middle": 11.0, "drawer_high": 17.0}

        def free_spot() -> tuple[float, float]:
            for _ in range(100):
                x, z = rng.uniform(-55, 55), rng.uniform(-25, 25)
                if all((x - a) ** 2 + (z - b) ** 2 > 81 for a, b in spots):
                    break
            spots.append((x, z))
            return x, z

        def place(o: _Obj) -> tuple[float, float, float]:
            if o.name in pos:
                return pos[o.name]
            if o.parent == "table":
                x, z = free_spot()
                p = (x, height[o.kind], z)
            else:
                parent = next(q for q in self.objs if q.name == o.parent)
                if parent.kind == "drawer":
                    cx, _, cz = place(next(q for q in self.objs if q.kind == "cabinet"))
                    p = (cx + rng.uniform(-4, 4), drawer_y[parent.name.rsplit("/", 1)[1]], cz + rng.uniform(-4, 4))
                else:
                    px, py, pz = place(parent)
                    if o.kind in ("box", "lid_box"):
                        p = (px + rng.uniform(-2, 2), py + 8.5, pz + rng.uniform(-2, 2))
                    else:
                        p = (px + rng.uniform(-4, 4), py - 1.0, pz + rng.uniform(-4, 4))
            pos[o.name] = (round(p[0], 4), round(p[1], 4), round(p[2], 4))
            return pos[o.name]

        out: dict[str, Geometry] = {}
        for o in self.objs:
            if o.kind != "drawer":
                out[o.name] = Geometry(Pose(place(o), round(rng.uniform(-3.14159, 3.14159), 4)))
        return out


@dataclass(frozen=True, slots=True)
class _Draft:
    graph: SceneGraph
    phrasings: tuple[str, ...]
    family: str
    objects: frozenset[str]  # what the first phrasing must select
    target: str | None  # move-all destination


def _plural(kind: str) -> str:
    return {"cube": "cubes", "mug": "mugs"}[kind]


# -- the nine cells ---------------------------------------------------------------------
def _move_all(sc: _Scene, colour: str | None, kind: str, target: str, words: str) -> _Draft:
    g = sc.graph()
    if colour is None:
        objs = frozenset(n.id for n in g.nodes if n.category == kind)
        first = f"move all {_plural(kind)} into {target.rsplit('/', 1)[-1]}"
        sel, sel_any = f"all {_plural(kind)}", f"every {kind}"
    else:
        objs = frozenset(n.id for n in g.nodes if n.attr("family") == f"{colour}_{kind}")
        first = f"move all {colour}_{_plural(kind)} into {target}."
        sel, sel_any = f"all the {colour} {_plural(kind)}", f"every {colour} {kind}"
    alts = (f"Put {sel} into the {words}.", f"Place {sel_any} in the {words}, please.",
            f"Into the {words}, move {sel}.")
    return _Draft(g, (first, *alts), "move_all", objs, target)


def _sod(level: str, rng: random.Random) -> _Draft:
    sc = _Scene(rng)
    box = rng.choice(BOX_COLOURS)
    kind = "cube" if level == "simple" and rng.random() < 0.7 else "mug"
    palette = COLOURS if kind == "cube" else BOX_COLOURS
    colour = rng.choice([c for c in palette if c != box] if level == "simple" else palette)
    sc.add("box", box)
    n_target = rng.randint(4, 6) if level != "complex" else rng.randint(3, 5)
    pool: list[tuple[str, str]] = [(kind, colour)] * n_target
    others = [c for c in palette if c != colour]
    pool += [(kind, rng.choice(others)) for _ in range(rng.randint(4, 5) if level == "simple" else rng.randint(2, 4))]
    if level != "simple":
        other_kind = "cube" if kind == "mug" else "mug"
        pal2 = COLOURS if other_kind == "cube" else BOX_COLOURS
        pool += [(other_kind, colour)] + [(other_kind, rng.choice(pal2))
                                          for _ in range(rng.randint(0, 2) if level == "complex" else rng.randint(1, 4))]
    rng.shuffle(pool)
    inside = 0
    for k, c in pool:
        into_box = level == "complex" and inside < 2 and rng.random() < 0.3
        inside += into_box
        sc.add(k, c, parent=f"{box}_box" if into_box else "table")
    if level == "complex":
        assets = [a for a in LIBERO_DISTRACTORS if a != "popcorn"]
        for a in rng.sample(assets, rng.randint(2, 3)):
            sc.add("asset", asset=a)
    return _move_all(sc, colour, kind, f"{box}_box", f"{box} box")


def _sas(level: str, rng: random.Random) -> _Draft:
    sc = _Scene(rng)
    if level == "complex":
        target = rng.choice(DRAWERS[:2])  # a drawer with something above it to block it
        above = DRAWERS[DRAWERS.index(target) + 1:]
        sc.add("box", rng.choice(BOX_COLOURS))
        for c in rng.sample(BOX_COLOURS, 3):
            sc.add("mug", c)
        for c in rng.sample(COLOURS, 3):
            sc.add("cube", c)
        sc.cabinet(open_levels=[rng.choice(above)] + ([target] if rng.random() < 0.2 else []))
        for a in rng.sample(["white_yellow_mug", "red_coffee_mug", "porcelain_mug", "ketchup", "milk",
                             "orange_juice"], 3):
            sc.add("asset", asset=a)
        kind = rng.choice(("mug", "cube"))
        boxes = [o for o in sc.objs if o.kind == "box"]
        movable = [o for o in sc.objs if o.kind in ("mug", "cube", "asset") and o.parent == "table"]
        for o in rng.sample(movable, 2):
            o.parent, o.rel = boxes[0].name, "in"
        words = {"drawer_low": "bottom drawer", "drawer_middle": "middle drawer"}[target]
        return _move_all(sc, None, kind, f"{CABINET}/{target}", words)
    kind = rng.choice(("cube", "mug"))
    palette = COLOURS if kind == "cube" else BOX_COLOURS
    colour = rng.choice(palette)
    if level == "simple":
        lid, other = rng.sample(BOX_COLOURS, 2)
        sc.add("box", other)
        target, words = f"{lid}_lid_box", f"{lid} box with the lid"
        sc.add("lid_box", lid, state="closed")
    else:
        bottom, top = rng.sample(BOX_COLOURS, 2)
        sc.add("box", bottom)
        sc.add("box", top, parent=f"{bottom}_box")
        target, words = f"{bottom}_box", f"{bottom} box"
    pool = [(kind, colour)] * rng.randint(3, 5)
    pool += [(kind, rng.choice([c for c in palette if c != colour])) for _ in range(rng.randint(1, 3))]
    other_kind = "mug" if kind == "cube" else "cube"
    pool += [(other_kind, rng.choice(COLOURS if other_kind == "cube" else BOX_COLOURS))
             for _ in range(rng.randint(2, 4))]
    rng.shuffle(pool)
    for k, c in pool:
        sc.add(k, c)
    if level == "general":
        top_box = next(o.name for o in sc.objs if o.kind == "box" and o.parent != "table")
        for o in rng.sample([o for o in sc.objs if o.kind in ("mug", "cube")], 2):
            o.parent, o.rel = top_box, "in"
        for a in rng.sample(["milk", "ketchup", "popcorn"], rng.randint(0, 2)):
            sc.add("asset", asset=a)
    return _move_all(sc, colour, kind, target, words)


def _stack_boxes(sc: _Scene, rng: random.Random) -> list[str]:
    order = rng.sample(BOX_COLOURS, 3)
    height = rng.choice((1, 2, 3))  # boxes per stack: 3 separate, a pair, or one tower
    names = []
    for i, c in enumerate(order):
        parent = f"{order[i - 1]}_box" if 0 < i < height else "table"
        names.append(sc.add("box", c, parent=parent))
    return names


def _gcg(level: str, rng: random.Random) -> _Draft:
    sc = _Scene(rng)
    boxes = _stack_boxes(sc, rng)
    for c in BOX_COLOURS:
        sc.add("mug", c)
    for c in rng.sample(BOX_COLOURS, 3):
        sc.add("cube", c)
    open_levels = [d for d in DRAWERS if rng.random() < (0.0 if level == "simple" else 0.3)]
    sc.cabinet(open_levels)
    items = list(rng.sample(NAMED_ITEMS, 3)) if level == "general" else ["milk", "popcorn", "yellow_book"]
    for a in items:
        sc.add("asset", asset=a)
    movable = [o for o in sc.objs if o.kind in ("mug", "cube", "asset")]
    for o in rng.sample(movable, rng.randint(1, 4)):
        o.parent, o.rel = rng.choice(boxes), "in"
    g = sc.graph()
    cm = frozenset(n.id for n in g.nodes if n.category in ("mug", "cube"))
    if level == "simple":
        phr = ("Put all the mugs and cubes into their corresponding colored boxes",
               "Sort the cubes and mugs into the boxes by colour.",
               "Place every mug and cube in the box of the same colour.",
               "Each cube and mug goes into the matching colour box.")
        return _Draft(g, phr, "colour_box", cm, None)
    if level == "general":
        words = [ITEM_WORDS.get(a, a) for a in items]
        listing = f"the {words[0]}, the {words[1]}, and the {words[2]}"
        phr = (f"place {listing} into different drawer layers of the cabinet.",
               f"Put the {words[0]}, {words[1]} and {words[2]} in separate drawers.",
               f"Store {listing} in the cabinet, each in its own drawer.",
               f"Move the {words[2]}, the {words[0]} and the {words[1]} into different drawers of the cabinet.")
        return _Draft(g, phr, "distinct_drawer", frozenset(items), None)
    phr = ("Put all the cubes and mugs into the drawers by color—one color per drawer level",
           "Sort the cubes and mugs into the drawers, one colour per drawer.",
           "Organise all mugs and cubes by colour into the cabinet's drawers.",
           "Put the mugs and cubes in the drawers so that each drawer holds a single colour.")
    return _Draft(g, phr, "colour_per_drawer", cm, None)


_BUILDERS = {"SOD": _sod, "SAS": _sas, "GCG": _gcg}


# -- checking and numbering ---------------------------------------------------------------
def _judge_agrees(spec: JudgeSpec, draft: _Draft) -> bool:
    if spec.kind is JudgeKind.MOVE_ALL:
        return spec.target == draft.target and frozenset(spec.objects) == draft.objects and bool(draft.objects)
    return spec.kind.value == draft.family and frozenset(spec.objects) == draft.objects


def _checked(draft: _Draft) -> Task | None:
    """The draft as a task if it has GSR's size, validates, the judge reads it as intended and the
    planner solves it."""
    if not MIN_NODES <= len(draft.graph) <= MAX_NODES or not validate(draft.graph).ok:
        return None
    try:
        spec = read_instruction(draft.phrasings[0], draft.graph)
    except InstructionError:
        return None
    if not _judge_agrees(spec, draft):
        return None
    goal = evaluator_goal(spec, draft.graph, draft.phrasings[0])
    world = World(draft.graph)
    gg = ground(goal, world)
    if gg.satisfied(world.initial):
        return None
    result = plan(world, gg, max_expansions=100_000)
    if not result.solved or result.length > MAX_PLAN:
        return None
    return Task(id="", instruction=draft.phrasings[0], graph=draft.graph, goal=goal, judge=spec,
                family=spec.kind.value, phrasings=draft.phrasings, meta={"plan_length": result.length})


def generate_task(suite: str, level: str, index: int, seed: int, number: int) -> Task:
    """Task ``index`` of cell ``suite/level`` for ``seed`` (independent of the other tasks)."""
    build = _BUILDERS.get(suite)
    if build is None or level not in LEVELS:
        raise ConfigError(f"no cell {suite}/{level}; suites {list(SUITES)}, levels {list(LEVELS)}")
    for attempt in range(MAX_ATTEMPTS):
        rng = random.Random(f"robosr.generate:{seed}:{suite}:{level}:{index}:{attempt}")
        task = _checked(build(level, rng))
        if task is not None:
            return replace(task, id=f"gen-{seed}-{suite}-{level}-{index}", suite=suite, level=level, number=number,
                           source="generated", meta={**task.meta, "seed": seed, "index": index, "attempt": attempt})
    raise GsrFormatError(f"could not generate a valid, solvable {suite}/{level} task #{index} for seed {seed} "
                         f"in {MAX_ATTEMPTS} attempts")


def generate_tasks(per_cell: int, seed: int, cells: Iterable[tuple[str, str]] | None = None) -> list[Task]:
    """``per_cell`` tasks for each cell (default: all nine), deterministic for ``seed``.

    Task ``i`` of a cell is GSR config number ``lo + i`` of the cell's range when ``per_cell`` fits the
    range; otherwise the cell's tasks get sequential numbers from 181 on (suite/level stay on the task).
    """
    if per_cell < 0:
        raise ConfigError(f"per_cell must be >= 0, got {per_cell}")
    chosen = list(ALL_CELLS if cells is None else cells)
    for cell in chosen:
        if cell not in ALL_CELLS:
            raise ConfigError(f"unknown cell {cell!r}; cells are {[f'{s}/{lv}' for s, lv in ALL_CELLS]}")
    tasks: list[Task] = []
    extra = 181
    for suite, level in chosen:
        lo, hi = number_range(suite, level)
        fits = per_cell <= hi - lo + 1
        for i in range(per_cell):
            if fits:
                number = lo + i
            else:
                number, extra = extra, extra + 1
            tasks.append(generate_task(suite, level, i, seed, number))
    return tasks
