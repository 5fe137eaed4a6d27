"""EPIC-KITCHENS-100 narrations as weakly labelled symbolic episodes.

``csv`` is an annotation file (``EPIC_100_train.csv`` columns: narration_id, participant_id, video_id,
narration_timestamp, start_timestamp, stop_timestamp, start_frame, stop_frame, narration, verb,
verb_class, noun, noun_class, all_nouns, all_noun_classes).  Consecutive narrations of a video form
windows of ``window`` actions.  Verb-effect rules (explicit, weak labels): take/pick-up/get/grab ->
``move X in hand``; put/put-down/place/put-in/put-into/insert -> ``move X in|on Y`` (Y = the second
noun, else ``counter``; ``in`` for put-in/put-into/insert or an openable Y); open/close -> state;
every other verb is dropped.  The first scene places each object in/on the second noun of its first
take ("take plate from cupboard") or on the counter; openables start in the state opposite to their
first open/close.  No goals: forward, inverse and scene abstraction samples only.
"""

from __future__ import annotations

import ast
import csv
import random
import re
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from robosr.data.records import Dynamics, Episode, TaskType, scene_key
from robosr.data.sources.base import SOURCES, UnitEpisodes
from robosr.data.sources.symbolic import rollout
from robosr.errors import DataError
from robosr.schema.graph import CLOSED, OPEN, Edge, Node, SceneGraph, make_attributes
from robosr.schema.vocab import Affordances

TAKE = {"take", "pick-up", "get", "grab", "pick"}
PUT = {"put", "put-down", "place", "put-in", "put-into", "insert", "put-on"}
INTO = {"put-in", "put-into", "insert"}
TOGGLE = {"open": OPEN, "close": CLOSED}
COLUMNS = ("narration_id", "video_id", "start_frame", "narration", "verb", "noun", "all_nouns")


def _name(noun: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", noun.split(":")[0].lower()).strip("_") or "object"


@dataclass(frozen=True, slots=True)
class EpicConfig:
    name: ClassVar[str] = "epic_kitchens"
    csv: str = ""
    window: int = 6

    def build(self) -> EpicSource:
        return EpicSource(Path(self.csv), self.window)


SOURCES.add("epic_kitchens", EpicConfig)


def window_episode(video: str, start: int, rows: list[dict[str, str]]) -> Episode | None:
    cmds: list[str] = []
    first_loc: dict[str, Edge] = {}
    openables: dict[str, str] = {}
    objects: list[str] = ["counter"]
    for r in rows:
        verb = r["verb"].lower()
        nouns = [_name(n) for n in ast.literal_eval(r["all_nouns"])] or [_name(r["noun"])]
        x = nouns[0]
        for n in nouns:
            if n not in objects:
                objects.append(n)
        if verb in TAKE:
            if x not in first_loc and x not in {c.split()[1] for c in cmds}:
                first_loc[x] = Edge(x, "in", nouns[1]) if len(nouns) > 1 else Edge(x, "on", "counter")
            cmds.append(f"move {x} in hand")
        elif verb in PUT:
            y = nouns[1] if len(nouns) > 1 else "counter"
            into = verb in INTO or y in openables
            cmds.append(f"move {x} {'in' if into else 'on'} {y}")
        elif verb in TOGGLE:
            openables.setdefault(x, CLOSED if TOGGLE[verb] == OPEN else OPEN)
            cmds.append(f"{verb} {x}")
    if not cmds:
        return None
    nodes = []
    for o in objects:
        state = openables.get(o)
        aff = Affordances(container=True, openable=state is not None, movable=state is None and o != "counter")
        nodes.append(Node(o, "item", make_attributes({"family": o}), state, aff))
    edges = [first_loc.get(o, Edge(o, "on", "counter")) for o in objects if o != "counter" and o not in openables]
    g0 = SceneGraph(tuple(nodes), tuple(edges))
    try:
        seq = rollout(g0, cmds)
    except DataError:
        return None
    return Episode("epic_kitchens", "epic_" + _name(rows[0]["verb"]), f"epic-{video}-{start}", scene_key(g0),
                   tuple(seq), tuple(cmds), (), None, (False,) * len(cmds), Dynamics.SYMBOLIC,
                   {"task_types": [TaskType.FORWARD.value, TaskType.INVERSE.value, TaskType.SCENE_TO_TEXT.value,
                                   TaskType.TEXT_TO_SCENE.value],
                    "narrations": [r["narration_id"] for r in rows]})


class EpicSource:
    name = "epic_kitchens"

    def __init__(self, path: Path, window: int) -> None:
        if not path.exists():
            raise DataError(f"EPIC-KITCHENS annotation file {path} does not exist")
        with path.open(newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
            if missing:
                raise DataError(f"{path}: missing EPIC-KITCHENS columns {missing}")
            by_video: dict[str, list[dict[str, str]]] = {}
            for r in reader:
                by_video.setdefault(r["video_id"], []).append(r)
        self.episodes: list[Episode] = []
        for video, rows in sorted(by_video.items()):
            rows.sort(key=lambda r: int(r["start_frame"]))
            for s in range(0, len(rows), window):
                ep = window_episode(video, s, rows[s:s + window])
                if ep is not None:
                    self.episodes.append(ep)

    def unit(self, index: int, rng: random.Random) -> UnitEpisodes | None:
        return [(self.episodes[index % len(self.episodes)], None)] if self.episodes else None
