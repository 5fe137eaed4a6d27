"""Re-check rows of a built dataset: every label replayed by its transition model, splits leak-free.

Per task type: forward targets equal ``diff(SG_t, apply(SG_t, A_t))``; inverse sequences replay from
``SG_t`` to ``SG_{t+n}``; next actions are valid and start an optimal plan (plan length drops by one;
``END`` only when the goal holds); goal-interpretation targets hold in the trajectory's final state
and that state satisfies the goal; scene abstraction answers match the scene graph.  Every bad
sample is reported with its id and a reason code.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from robosr.data.records import COLUMNS, SPLITS, Dynamics, TaskType
from robosr.errors import RobosrError
from robosr.prompts import END
from robosr.prompts import data as P
from robosr.schema.diff import diff
from robosr.schema.graph import SceneGraph
from robosr.schema.jsonio import from_json_dict, loads
from robosr.schema.text import render_compact
from robosr.schema.wire import from_wire_doc as _from_wire_doc
from robosr.schema.wire import to_wire
from robosr.world.commands import extract_command, parse_command
from robosr.world.goal_io import goal_from_json
from robosr.world.goals import evaluate, ground
from robosr.world.model import Outcome, World


class Problem(StrEnum):
    SCHEMA = "schema"
    FORWARD_MISMATCH = "forward_mismatch"
    INVERSE_INVALID = "inverse_invalid_step"
    INVERSE_MISMATCH = "inverse_wrong_end_state"
    ACTION_UNPARSABLE = "action_unparsable"
    ACTION_INVALID = "action_invalid"
    ACTION_NOT_OPTIMAL = "action_not_optimal"
    END_TOO_EARLY = "end_before_goal"
    GOAL_TARGET_FALSE = "goal_target_not_in_final_state"
    GOAL_UNSATISFIED = "final_state_misses_goal"
    SCENE_TEXT = "scene_text_mismatch"
    PROMPT_MISMATCH = "prompt_scene_mismatch"
    DUPLICATE = "duplicate_sample"
    SPLIT_LEAK = "split_leak"
    SHARD_DAMAGED = "shard_damaged"


@dataclass(frozen=True, slots=True)
class BadSample:
    sample_id: str
    task_type: str
    problem: Problem
    detail: str


@dataclass(slots=True)
class VerifyReport:
    checked: int = 0
    skipped: int = 0
    by_type: dict[str, int] = field(default_factory=dict)
    bad: list[BadSample] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.bad


def from_wire_doc(doc: dict[str, Any]) -> SceneGraph:
    """A ``meta`` graph: robosr JSON (has ``format``) or GSR wire form."""
    return from_json_dict(doc) if "format" in doc else _from_wire_doc(doc)


def _sampled(sample_id: str, rate: float) -> bool:
    if rate >= 1.0:
        return True
    h = hashlib.blake2b(sample_id.encode(), digest_size=8).digest()
    return int.from_bytes(h, "little") / 2**64 < rate


_CACHE_LIMIT = 4096  # per cache; rows of a shard come unit by unit, so recent scenes are the ones reused


@dataclass(slots=True)
class _Scene:
    """A parsed ``scene_graph`` string and what its checks derive from it (shared by all rows showing it)."""

    graph: SceneGraph
    ids: list[str]
    compact: str
    world: World | None = None
    grounded: dict[str, Any] = field(default_factory=dict)
    plans: dict[tuple[str, Any], int | None] = field(default_factory=dict)

    def get_world(self) -> World:
        if self.world is None:
            self.world = World(self.graph)
        return self.world


def _cached(cache: dict[Any, Any], key: Any, make: Any) -> Any:
    hit = cache.get(key)
    if hit is None:
        if len(cache) >= _CACHE_LIMIT:
            cache.clear()
        hit = cache[key] = make()
    return hit


def _same_wire(graph: SceneGraph, doc: Any) -> bool:
    """``graph`` has exactly the nodes and edges of the wire document ``doc`` (lossless wire form only)."""
    if not isinstance(doc, dict) or not set(doc) <= {"nodes", "edges", "timestamp"} \
            or not isinstance(doc.get("nodes"), list) or not isinstance(doc.get("edges"), list):
        return False
    nodes, edges = to_wire(graph)
    return len(nodes) == len(doc["nodes"]) and len(edges) == len(doc["edges"]) \
        and set(nodes) == set(doc["nodes"]) and set(edges) == set(doc["edges"])


class Checker:
    """Checks rows one at a time.

    Rows showing the same scene share one parsed graph and one compiled world (a shard has ~8x fewer
    distinct scenes than rows); goals, ``meta`` graphs and plan lengths are cached the same way.  The
    caches hold only pure functions of their key, so a cached check is the same check."""

    def __init__(self) -> None:
        self._plan_len: dict[tuple[str, frozenset[Any], frozenset[Any]], int | None] = {}
        self._scenes: dict[str, _Scene] = {}
        self._goals: dict[str, Any] = {}
        self._wire: dict[tuple[tuple[str, ...], tuple[str, ...]], _Scene] = {}

    def scene(self, text: str) -> _Scene:
        def make() -> _Scene:
            g = loads(text)
            return _Scene(g, list(g.ids), render_compact(g))

        out: _Scene = _cached(self._scenes, text, make)
        return out

    def goal(self, text: str) -> Any:
        return _cached(self._goals, text, lambda: goal_from_json(json.loads(text)))

    def meta_graph(self, doc: Any) -> _Scene:
        """A ``meta`` graph (``after``/``final``), cached on its node and edge lists when in wire form."""
        if isinstance(doc, dict) and "format" not in doc and isinstance(doc.get("nodes"), list) \
                and isinstance(doc.get("edges"), list) and all(isinstance(x, str) for x in doc["nodes"]) \
                and all(isinstance(x, str) for x in doc["edges"]):
            key = (tuple(doc["nodes"]), tuple(doc["edges"]))
            out: _Scene = _cached(self._wire, key, lambda: _Scene(from_wire_doc(doc), [], ""))
            return out
        return _Scene(from_wire_doc(doc), [], "")

    def satisfied(self, goal_s: str, scene: _Scene) -> bool:
        """``evaluate(goal, scene.graph).satisfied`` on the scene's cached world and grounding."""
        w = scene.get_world()
        gg = _cached(scene.grounded, goal_s, lambda: ground(self.goal(goal_s), w))
        return bool(gg.evaluate(w.initial).satisfied)

    def plan_length(self, scene: _Scene, goal_s: str, gg: Any, state: Any) -> int | None:
        """Optimal plan length from ``state`` of the scene's world, cached per (scene, goal, state) and then on
        (goal, the state's graph as node and edge sets): the state after row t's action is usually row
        t+1's scene, compiled as another world."""
        from robosr.planning.search import plan

        near = (goal_s, state)
        if near in scene.plans:
            return scene.plans[near]
        world = scene.get_world()
        g = world.to_graph(state)
        key = (goal_s, frozenset(g.nodes), frozenset(g.edges))
        if key not in self._plan_len:
            if len(self._plan_len) >= 4 * _CACHE_LIMIT:
                self._plan_len.clear()
            res = plan(world, gg, state, max_expansions=50_000)
            self._plan_len[key] = res.length if res.solved else None
        scene.plans[near] = self._plan_len[key]
        return scene.plans[near]

    def check(self, row: dict[str, Any]) -> tuple[Problem, str] | None:
        try:
            return self._check(row)
        except (RobosrError, ValueError, KeyError, TypeError, AttributeError, IndexError, RecursionError) as exc:
            return Problem.SCHEMA, f"{type(exc).__name__}: {exc}"

    def _check(self, row: dict[str, Any]) -> tuple[Problem, str] | None:
        missing = [c for c in COLUMNS if c not in row]
        if missing:
            return Problem.SCHEMA, f"missing columns {missing}"
        t = TaskType(row["task_type"])
        msgs = row["messages"]
        if [m["role"] for m in msgs] != ["system", "user", "assistant"]:
            return Problem.SCHEMA, f"messages roles {[m['role'] for m in msgs]}; expected system, user, assistant"
        ref = row["reference"]
        if msgs[-1]["content"] != ref:
            return Problem.SCHEMA, "reference differs from the assistant message"
        if row["split"] not in SPLITS:
            return Problem.SCHEMA, f"split {row['split']!r} not in {SPLITS}"
        scene = self.scene(row["scene_graph"])
        sg = scene.graph
        if list(row["valid_objects"]) != scene.ids:
            return Problem.SCHEMA, "valid_objects are not the node ids of scene_graph"
        meta = json.loads(row["meta"])
        if not isinstance(meta, dict):
            return Problem.SCHEMA, f"meta is a JSON {type(meta).__name__}, expected an object"
        dyn = Dynamics(meta["dynamics"])
        if dyn is Dynamics.DOMAIN:  # a declarative domain's row: re-checked with the domain it names
            from robosr.data.domain import check_domain_row

            return check_domain_row(row, meta, sg)
        user = msgs[1]["content"]
        if not meta.get("noise") and t is not TaskType.TEXT_TO_SCENE and scene.compact not in user:
            return Problem.PROMPT_MISMATCH, "the prompt does not show scene_graph"
        if t is TaskType.FORWARD:
            return self._forward(scene, meta, ref, dyn)
        if t is TaskType.INVERSE:
            return self._inverse(scene, meta, ref, dyn)
        if t is TaskType.NEXT_ACTION:
            return self._next_action(row, scene, meta, ref, dyn)
        if t is TaskType.GOAL_INTERP:
            return self._goal(row, meta, ref)
        if t is TaskType.TEXT_TO_SCENE:
            if ref != P.canonical_scene(sg):
                return Problem.SCENE_TEXT, "answer is not the canonical rendering of scene_graph"
            text = user.removeprefix("Description: ").rsplit("\n", 1)[0]
        else:
            text = ref
        if P.parse_description(text) != P.scene_facts(sg):
            return Problem.SCENE_TEXT, "the description does not state exactly the objects, relations and states"
        return None

    def _forward(self, scene: _Scene, meta: dict[str, Any], ref: str, dyn: Dynamics) -> tuple[Problem, str] | None:
        sg = scene.graph
        if dyn is Dynamics.ROBOSR:  # apply_command's semantics on the cached world
            w = scene.get_world()
            act = w.resolve(parse_command(meta["action"]))
            out = None if isinstance(act, Outcome) else w.apply(w.initial, act)
            after = w.to_graph(out.state) if out is not None and out.ok else sg
        elif dyn is Dynamics.SYMBOLIC:
            from robosr.data.sources.symbolic import step

            after = step(sg, meta["action"])
        else:
            after = self.meta_graph(meta["after"]).graph
        want = P.forward_answer(diff(sg, after))
        if want != ref:
            return Problem.FORWARD_MISMATCH, f"expected {want!r}"
        return None

    def _inverse(self, scene: _Scene, meta: dict[str, Any], ref: str, dyn: Dynamics) -> tuple[Problem, str] | None:
        sg = scene.graph
        cmds = P.parse_inverse_answer(ref)
        if dyn is Dynamics.ROBOSR:
            w = scene.get_world()
            s = w.initial
            for c in cmds:
                act = w.resolve(parse_command(c))
                out = act if isinstance(act, Outcome) else w.apply(s, act)
                if not out.ok:
                    return Problem.INVERSE_INVALID, f"{c!r}: {out.message}"
                s = out.state
            if _same_wire(w.to_graph(s), meta["after"]):  # fast path: the 'after' wire lists, order aside
                return None
            target_scene = self.meta_graph(meta["after"])
            target = target_scene.graph
            same_order = tuple(n.id for n in target.nodes) == w.names  # state_of's own shortcut, cached
            if s != (target_scene.get_world().initial if same_order else w.state_of(target)):
                return Problem.INVERSE_MISMATCH, "replay does not reach the 'after' scene"
            return None
        target = self.meta_graph(meta["after"]).graph
        if dyn is Dynamics.SYMBOLIC:
            from robosr.data.sources.symbolic import step

            g = sg
            for c in cmds:
                g = step(g, c)
            if diff(g, target).edges_only.render() != "(no change)":
                return Problem.INVERSE_MISMATCH, "symbolic replay does not reach the 'after' scene"
        return None

    def _next_action(self, row: dict[str, Any], scene: _Scene, meta: dict[str, Any], ref: str,
                     dyn: Dynamics) -> tuple[Problem, str] | None:
        sg = scene.graph
        line = ref.splitlines()[-1] if ref else ""
        goal = self.goal(row["goal"])
        if line.strip() == f"Action: {END}":
            final_ok = self.satisfied(row["goal"], scene)
            return None if final_ok else (Problem.END_TOO_EARLY, "END but the goal does not hold")
        cmd_text = extract_command(line)
        if cmd_text is None:
            return Problem.ACTION_UNPARSABLE, f"no command in {line!r}"
        if dyn is not Dynamics.ROBOSR:
            return self._recorded_plan(sg, goal, cmd_text, meta, dyn)
        w = scene.get_world()
        act = w.resolve(parse_command(cmd_text))
        out = act if isinstance(act, Outcome) else w.apply(w.initial, act)
        if not out.ok:
            return Problem.ACTION_INVALID, out.message
        gg = _cached(scene.grounded, row["goal"], lambda: ground(goal, w))
        l0 = self.plan_length(scene, row["goal"], gg, w.initial)
        l1 = self.plan_length(scene, row["goal"], gg, out.state)
        if l0 is None or l1 is None or l1 != l0 - 1:
            return Problem.ACTION_NOT_OPTIMAL, f"plan length {l0} before, {l1} after {cmd_text!r}"
        return None

    def _recorded_plan(self, sg: SceneGraph, goal: Any, cmd: str, meta: dict[str, Any],
                       dyn: Dynamics) -> tuple[Problem, str] | None:
        """Without a planner: the action must start the recorded plan, which replays to the goal."""
        remaining = meta.get("remaining") or []
        if not remaining or remaining[0] != cmd:
            return Problem.ACTION_NOT_OPTIMAL, f"{cmd!r} is not the next step of the recorded plan"
        if dyn is Dynamics.SYMBOLIC:
            from robosr.data.sources.symbolic import step

            g = sg
            for c in remaining:
                g = step(g, c)
            if not evaluate(goal, g).satisfied:
                return Problem.ACTION_INVALID, "the recorded plan from here does not reach the goal"
        return None

    def _goal(self, row: dict[str, Any], meta: dict[str, Any], ref: str) -> tuple[Problem, str] | None:
        final_scene = self.meta_graph(meta["final"])
        final = final_scene.graph
        rels, states, forbidden = P.parse_goal_answer(ref)
        edges = set(final.edges)
        for e in rels:
            if e not in edges:
                return Problem.GOAL_TARGET_FALSE, f"{e} does not hold in the final state"
        for e in forbidden:
            if e in edges:
                return Problem.GOAL_TARGET_FALSE, f"forbidden {e} holds in the final state"
        for name, st in states:
            if final.node(name).state != st:
                return Problem.GOAL_TARGET_FALSE, f"{name} is not {st} in the final state"
        if row["goal"] and not self.satisfied(row["goal"], final_scene):
            return Problem.GOAL_UNSATISFIED, "the final state does not satisfy the goal"
        return None


def verify_rows(rows: Iterable[dict[str, Any]], *, sample_rate: float = 1.0, leaks: bool = True
                ) -> tuple[VerifyReport, dict[str, set[str]]]:
    """Check ``rows``; also returns scene key / trajectory id -> splits for the leak check (``leaks``)."""
    report = VerifyReport()
    checker = Checker()
    where: dict[str, set[str]] = {}
    for row in rows:
        if leaks:
            try:
                meta = json.loads(row["meta"]) if isinstance(row.get("meta"), str) else {}
            except (ValueError, RecursionError):
                meta = {}
            if not isinstance(meta, dict):
                meta = {}
            for k in (f"scene:{meta.get('scene_key')}", f"traj:{row.get('trajectory_id')}"):
                where.setdefault(k, set()).add(str(row.get("split")))
        if not _sampled(str(row.get("sample_id")), sample_rate):
            report.skipped += 1
            continue
        report.checked += 1
        t = str(row.get("task_type"))
        report.by_type[t] = report.by_type.get(t, 0) + 1
        res = checker.check(row)
        if res is not None:
            report.bad.append(BadSample(str(row.get("sample_id")), str(row.get("task_type")), res[0], res[1]))
    return report, where
