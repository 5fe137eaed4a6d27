"""Re-check a built dataset: every label replayed by its transition model, splits leak-free.

Per task type: forward targets equal ``diff(SG_t, apply(SG_t, A_t))``; inverse sequences replay from
``SG_t`` to ``SG_{t+n}``; next actions are valid and start an optimal plan (plan length drops by one;
``END`` only when the goal holds); goal-interpretation targets hold in the trajectory's final state
and that state satisfies the goal; scene abstraction answers match the scene graph.  Every bad
sample is reported with its id and a reason code.
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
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
from robosr.world.commands import extract_command, parse_command
from robosr.world.goal_io import goal_from_json
from robosr.world.goals import evaluate, ground
from robosr.world.model import Outcome, World, apply_command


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


class Checker:
    """Checks rows one at a time, caching plan lengths per (scene, goal, state)."""

    def __init__(self) -> None:
        self._plan_len: dict[tuple[str, str, Any], int | None] = {}

    def plan_length(self, sg: str, goal_s: str, world: World, gg: Any, state: Any) -> int | None:
        from robosr.planning.search import plan

        key = (sg, goal_s, state)
        if key not in self._plan_len:
            res = plan(world, gg, state, max_expansions=50_000)
            self._plan_len[key] = res.length if res.solved else None
        return self._plan_len[key]

    def check(self, row: dict[str, Any]) -> tuple[Problem, str] | None:
        try:
            return self._check(row)
        except (RobosrError, ValueError, KeyError, TypeError, json.JSONDecodeError) as exc:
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
        sg = loads(row["scene_graph"])
        if list(row["valid_objects"]) != list(sg.ids):
            return Problem.SCHEMA, "valid_objects are not the node ids of scene_graph"
        meta = json.loads(row["meta"])
        dyn = Dynamics(meta["dynamics"])
        user = msgs[1]["content"]
        if not meta.get("noise") and t is not TaskType.TEXT_TO_SCENE and render_compact(sg) not in user:
            return Problem.PROMPT_MISMATCH, "the prompt does not show scene_graph"
        if t is TaskType.FORWARD:
            return self._forward(sg, meta, ref, dyn)
        if t is TaskType.INVERSE:
            return self._inverse(sg, meta, ref, dyn)
        if t is TaskType.NEXT_ACTION:
            return self._next_action(row, sg, ref, dyn)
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

    def _forward(self, sg: SceneGraph, meta: dict[str, Any], ref: str, dyn: Dynamics) -> tuple[Problem, str] | None:
        if dyn is Dynamics.ROBOSR:
            after = apply_command(sg, meta["action"]).graph
        elif dyn is Dynamics.SYMBOLIC:
            from robosr.data.sources.symbolic import step

            after = step(sg, meta["action"])
        else:
            after = from_wire_doc(meta["after"])
        want = P.forward_answer(diff(sg, after))
        if want != ref:
            return Problem.FORWARD_MISMATCH, f"expected {want!r}"
        return None

    def _inverse(self, sg: SceneGraph, meta: dict[str, Any], ref: str, dyn: Dynamics) -> tuple[Problem, str] | None:
        target = from_wire_doc(meta["after"])
        cmds = P.parse_inverse_answer(ref)
        if dyn is Dynamics.ROBOSR:
            w = World(sg)
            s = w.initial
            for c in cmds:
                act = w.resolve(parse_command(c))
                out = act if isinstance(act, Outcome) else w.apply(s, act)
                if not out.ok:
                    return Problem.INVERSE_INVALID, f"{c!r}: {out.message}"
                s = out.state
            if s != w.state_of(target):
                return Problem.INVERSE_MISMATCH, "replay does not reach the 'after' scene"
            return None
        if dyn is Dynamics.SYMBOLIC:
            from robosr.data.sources.symbolic import step

            g = sg
            for c in cmds:
                g = step(g, c)
            if diff(g, target).edges_only.render() != "(no change)":
                return Problem.INVERSE_MISMATCH, "symbolic replay does not reach the 'after' scene"
        return None

    def _next_action(self, row: dict[str, Any], sg: SceneGraph, ref: str, dyn: Dynamics) -> tuple[Problem, str] | None:
        line = ref.splitlines()[-1] if ref else ""
        goal = goal_from_json(json.loads(row["goal"]))
        if line.strip() == f"Action: {END}":
            final_ok = evaluate(goal, sg).satisfied
            return None if final_ok else (Problem.END_TOO_EARLY, "END but the goal does not hold")
        cmd_text = extract_command(line)
        if cmd_text is None:
            return Problem.ACTION_UNPARSABLE, f"no command in {line!r}"
        if dyn is not Dynamics.ROBOSR:
            return self._recorded_plan(sg, goal, cmd_text, json.loads(row["meta"]), dyn)
        w = World(sg)
        act = w.resolve(parse_command(cmd_text))
        out = act if isinstance(act, Outcome) else w.apply(w.initial, act)
        if not out.ok:
            return Problem.ACTION_INVALID, out.message
        gg = ground(goal, w)
        l0 = self.plan_length(row["scene_graph"], row["goal"], w, gg, w.initial)
        l1 = self.plan_length(row["scene_graph"], row["goal"], w, gg, out.state)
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
        final = from_wire_doc(meta["final"])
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
        if row["goal"] and not evaluate(goal_from_json(json.loads(row["goal"])), final).satisfied:
            return Problem.GOAL_UNSATISFIED, "the final state does not satisfy the goal"
        return None


def verify_rows(rows: Iterable[dict[str, Any]], *, sample_rate: float = 1.0) -> tuple[VerifyReport, dict[str, set[str]]]:
    """Check ``rows``; also returns scene key / trajectory id -> splits for the leak check."""
    report = VerifyReport()
    checker = Checker()
    where: dict[str, set[str]] = {}
    for row in rows:
        meta = json.loads(row["meta"]) if isinstance(row.get("meta"), str) else {}
        for k in (f"scene:{meta.get('scene_key')}", f"traj:{row.get('trajectory_id')}"):
            where.setdefault(k, set()).add(str(row.get("split")))
        if not _sampled(str(row.get("sample_id")), sample_rate):
            report.skipped += 1
            continue
        report.checked += 1
        report.by_type[row["task_type"]] = report.by_type.get(row["task_type"], 0) + 1
        res = checker.check(row)
        if res is not None:
            report.bad.append(BadSample(str(row.get("sample_id")), str(row.get("task_type")), res[0], res[1]))
    return report, where


_SCENE_KEY = re.compile(r'"scene_key":"([0-9a-f]+)"')


def _verify_shard(args: tuple[str, float]) -> tuple[VerifyReport, dict[str, set[str]], list[str], list[int]]:
    """Check one shard; rows outside the sample are only read for the id / leak checks (light columns)."""
    import pyarrow.parquet as pq

    from robosr.data.records import dedup_key

    path, rate = args
    table = pq.read_table(path)
    ids = table.column("sample_id").to_pylist()
    splits = table.column("split").to_pylist()
    trajs = table.column("trajectory_id").to_pylist()
    metas = table.column("meta").to_pylist()
    where: dict[str, set[str]] = {}
    for sp, tr, meta in zip(splits, trajs, metas):
        m = _SCENE_KEY.search(meta)
        where.setdefault(f"scene:{m.group(1) if m else None}", set()).add(sp)
        where.setdefault(f"traj:{tr}", set()).add(sp)
    picked = [i for i, sid in enumerate(ids) if _sampled(sid, rate)]
    rows = table.take(picked).to_pylist() if len(picked) < len(ids) else table.to_pylist()
    report, _ = verify_rows(rows)
    report.skipped = len(ids) - len(picked)
    keys = [dedup_key(r["messages"]) for r in rows] if rate >= 1.0 else []
    return report, where, ids, keys


def verify_dataset(out: str | Path, *, sample_rate: float = 1.0, workers: int = 1) -> VerifyReport:
    """Verify every (or a hashed ``sample_rate`` share of) sample of the dataset under ``out``."""
    from robosr.extras import require

    require("data", "verifying a dataset", ("pyarrow",))
    out = Path(out)
    files = sorted(str(f) for f in (out / "data").glob("shard-*.parquet"))
    if not files:
        raise RobosrError(f"no shards under {out / 'data'}; is {out} a dataset built by 'robosr data build'?")
    jobs = [(f, sample_rate) for f in files]
    if workers > 1:
        import multiprocessing as mp

        with mp.get_context("fork").Pool(workers) as pool:
            parts = pool.map(_verify_shard, jobs, chunksize=1)
    else:
        parts = [_verify_shard(j) for j in jobs]
    total = VerifyReport()
    where: dict[str, set[str]] = {}
    ids: set[str] = set()
    keys: set[int] = set()
    for rep, w, sids, ks in parts:
        total.checked += rep.checked
        total.skipped += rep.skipped
        for t, n in rep.by_type.items():
            total.by_type[t] = total.by_type.get(t, 0) + n
        total.bad.extend(rep.bad)
        for k, v in w.items():
            where.setdefault(k, set()).update(v)
        for sid in sids:
            if sid in ids:
                total.bad.append(BadSample(sid, "", Problem.DUPLICATE, "sample id seen before"))
            ids.add(sid)
        for key in ks:  # full verification only: prompt+answer duplicates
            if key in keys:
                total.bad.append(BadSample(f"key:{key:016x}", "", Problem.DUPLICATE, "prompt+answer seen before"))
            keys.add(key)
    for k, splits in sorted(where.items()):
        if len(splits) > 1:
            total.bad.append(BadSample(k, "", Problem.SPLIT_LEAK, f"{k} appears in splits {sorted(splits)}"))
    return total
