"""VirtualHome programs (eai-eval wheel layout) as symbolic episodes.

``root`` is ``virtualhome_eval/dataset/programs_processed_precond_nograb_morepreconds`` (or a copy
with the same layout): ``executable_programs/<scene>/<set>/file<ID>.txt`` and
``init_and_final_graphs/<scene>/<set>/file<ID>.json``.

Mapping (explicit): relations INSIDE -> ``in``, ON -> ``on``, HOLDS_RH/HOLDS_LH -> ``in hand``;
CLOSE, FACING, BETWEEN, SITTING dropped; rooms dropped; states OPEN/CLOSED kept (others dropped).
Steps: ``[GRAB] x`` then ``[PUTBACK] x y`` -> ``move x on y`` (the simulator's PUTBACK yields ON),
``[PUTIN] x y`` -> ``move x in y``, a GRAB never put down -> ``move x in hand``, ``[OPEN]``/``[CLOSE]`` ->
``open``/``close``; navigation and other verbs (WALK, FIND, TURNTO, SWITCHON, ...) are dropped.
Node names are ``<class_name>_<id>``.  The goal is the final location / state of every object the
program moved or toggled; the instruction is the program's description.
"""

from __future__ import annotations

import json
import random
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from robosr.data.records import Dynamics, Episode, scene_key
from robosr.data.sources.base import SOURCES, UnitEpisodes
from robosr.data.sources.symbolic import rollout
from robosr.errors import DataError
from robosr.schema.graph import CLOSED, OPEN, Edge, Node, SceneGraph, make_attributes
from robosr.schema.vocab import DEFAULT_CATEGORIES
from robosr.world.goals import Goal, HasState, Located

RELATIONS = {"INSIDE": "in", "ON": "on", "HOLDS_RH": "hand", "HOLDS_LH": "hand"}
STATES = {"OPEN": OPEN, "CLOSED": CLOSED}
_STEP = re.compile(r"^\[(?P<verb>\w+)\](?:\s*<(?P<a>[^>]+)>\s*\((?P<ai>[\d.]+)\))?"
                   r"(?:\s*<(?P<b>[^>]+)>\s*\((?P<bi>[\d.]+)\))?\s*$")


@dataclass(frozen=True, slots=True)
class VirtualHomeConfig:
    name: ClassVar[str] = "virtualhome"
    root: str = ""

    def build(self) -> VirtualHomeSource:
        return VirtualHomeSource(Path(self.root))


SOURCES.add("virtualhome", VirtualHomeConfig)


def _id(token: str) -> int:
    return int(token.split(".")[-1])


def parse_program(text: str) -> tuple[str, str, list[tuple[str, int, int | None]]]:
    """(title, description, [(VERB, object id, target id | None)]) of a program file."""
    lines = text.splitlines()
    if len(lines) < 3:
        raise DataError("VirtualHome program needs a title, a description, a blank line and steps")
    steps = []
    for i, ln in enumerate(lines[3:], start=4):
        if not ln.strip():
            continue
        m = _STEP.match(ln.strip())
        if not m:
            raise DataError(f"program line {i}: {ln!r} is not '[VERB] <obj> (id) [<obj> (id)]'")
        if m["ai"] is None:
            continue  # [SLEEP], [STANDUP]: no object, nothing changes in the scene graph
        steps.append((m["verb"].upper(), _id(m["ai"]), _id(m["bi"]) if m["bi"] else None))
    return lines[0].strip(), lines[1].strip(), steps


def to_commands(steps: list[tuple[str, int, int | None]], names: dict[int, str]) -> list[str]:
    out: list[str] = []
    held: list[int] = []
    for verb, a, b in steps:
        if verb == "GRAB":
            held.append(a)
        elif verb in ("PUTBACK", "PUTIN") and b is not None:
            if a in held:
                held.remove(a)
            out.append(f"move {names[a]} {'on' if verb == 'PUTBACK' else 'in'} {names[b]}")
        elif verb in ("OPEN", "CLOSE"):
            out.append(f"{verb.lower()} {names[a]}")
    out += [f"move {names[a]} in hand" for a in held]
    return out


def normalise(graph: dict[str, Any], keep: set[int]) -> tuple[SceneGraph, dict[int, str]]:
    """The compact robosr graph of ``keep`` (and their supports/containers), with the mapping above."""
    nodes = {n["id"]: n for n in graph["nodes"]}
    loc: dict[int, tuple[str, int]] = {}
    for e in graph["edges"]:
        rel = RELATIONS.get(e["relation_type"])
        if rel is None or e["from_id"] not in nodes:
            continue
        tgt = nodes.get(e["to_id"])
        if rel != "hand" and (tgt is None or tgt.get("category") == "Rooms"):
            continue
        prev = loc.get(e["from_id"])
        if prev is None or (prev[0] == "in" and rel == "on"):  # ON is the more specific support
            loc[e["from_id"]] = (rel, e["to_id"])
    wanted = set(keep)
    for i in list(keep):
        if i in loc and loc[i][0] != "hand":
            wanted.add(loc[i][1])
    names = {i: f"{nodes[i]['class_name']}_{i}" for i in wanted if i in nodes}
    out_nodes = []
    for i in sorted(names):
        n = nodes[i]
        state = next((STATES[s] for s in n.get("states", []) if s in STATES), None)
        category = "item"
        aff = DEFAULT_CATEGORIES.defaults(category)
        if state is not None:
            from dataclasses import replace

            aff = replace(aff, openable=True, container=True)
        out_nodes.append(Node(names[i], category, make_attributes({"family": n["class_name"], "source_category":
                                                                   str(n.get("category", ""))}), state, aff))
    edges = []
    for i in sorted(names):
        if i in loc:
            rel, j = loc[i]
            if rel == "hand":
                edges.append(Edge(names[i], "in", "hand"))
            elif j in names:
                edges.append(Edge(names[i], rel, names[j]))
    return SceneGraph(tuple(out_nodes), tuple(edges)), names


def load_episode(program: Path, graphs: Path) -> Episode:
    title, desc, steps = parse_program(program.read_text(encoding="utf-8"))
    doc = json.loads(graphs.read_text(encoding="utf-8"))
    if not isinstance(doc, dict) or "init_graph" not in doc:
        raise DataError(f"{graphs}: expected a JSON object with 'init_graph' and 'final_graph'")
    ids = {a for _, a, _ in steps} | {b for _, _, b in steps if b is not None}
    g0, names = normalise(doc["init_graph"], ids)
    missing = sorted(i for i in ids if i not in names)
    if missing:
        raise DataError(f"{program}: program names object ids {missing} that the init graph lacks")
    cmds = to_commands(steps, names)
    seq = rollout(g0, cmds)
    final = seq[-1]
    conds: list[Any] = []
    for c in cmds:
        subject = c.split()[1]
        loc = final.location(subject)
        if c.startswith("move") and loc is not None and loc.object != "hand":
            conds.append(Located(subject, loc.relation, loc.object))
        elif c.startswith(("open", "close")):
            conds.append(HasState(subject, final.node(subject).state or CLOSED))
    uniq = list(dict.fromkeys(conds))
    family = "vh_" + re.sub(r"[^a-z0-9]+", "_", title.lower()).strip("_")
    return Episode("virtualhome", family, f"vh-{program.stem}", scene_key(g0), tuple(seq), tuple(cmds),
                   (desc, title), Goal(tuple(uniq)) if uniq else None, (True,) * len(cmds), Dynamics.SYMBOLIC)


class VirtualHomeSource:
    name = "virtualhome"

    def __init__(self, root: Path) -> None:
        progs = sorted((root / "executable_programs").rglob("file*.txt"))
        if not progs:
            raise DataError(f"no VirtualHome programs under {root / 'executable_programs'}")
        self.episodes: list[Episode] = []
        self.skipped: list[tuple[str, str]] = []  # (program, why): malformed or inconsistent files
        for p in progs:
            rel = p.relative_to(root / "executable_programs").with_suffix(".json")
            g = root / "init_and_final_graphs" / rel
            if not g.exists():
                self.skipped.append((str(p), "no init_and_final_graphs file"))
                continue
            try:
                self.episodes.append(load_episode(p, g))
            except (DataError, ValueError, KeyError) as exc:
                self.skipped.append((str(p), str(exc)))
        if not self.episodes:
            raise DataError(f"no usable VirtualHome program under {root}; first problems: {self.skipped[:3]}")

    def unit(self, index: int, rng: random.Random) -> UnitEpisodes | None:
        if not self.episodes:
            return None
        return [(self.episodes[index % len(self.episodes)], None)]
