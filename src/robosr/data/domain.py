"""Samples of declarative domains in the data engine: the standard rows, labelled and re-checked by the
domain's own rules.

A domain unit (:mod:`robosr.data.sources.domain`) is one task of a domain, from its initial scene or
after a short random walk, with the optimal plan from there.  :class:`DomainUnitSampler` decomposes
it into the engine's sample types that a domain has -- ``next_action`` (the plan's step, ``END`` at
the goal), ``forward`` (a command's fact diff, ``no change``, or its refusal with the domain's
reason code), ``inverse`` (the command between two scenes) and ``goal_interp`` (the instruction's
goal in the domain's goal text) -- rendered by :mod:`robosr.prompts.domain`, in the engine's row
schema, so dedup, quotas, splits, shards, manifests and cards are the engine's.  Rows record the
domain (its shipped name or file) in ``meta`` and in the ``goal`` column, so ``robosr data verify``
(:func:`check_domain_row`) and the GRPO rewards load it again.
"""

from __future__ import annotations

import json
import random
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from robosr.data.records import Episode, Row, TaskType, dedup_key
from robosr.prompts import END, Message, robosr_action_answer
from robosr.prompts import domain as P
from robosr.schema.graph import SceneGraph
from robosr.schema.jsonio import dumps, loads

if TYPE_CHECKING:
    from robosr.data.decompose import MixConfig
    from robosr.domains.goals import DGoal
    from robosr.domains.spec import Domain
    from robosr.domains.world import DAction, DomainWorld, DState

TYPES = (TaskType.NEXT_ACTION, TaskType.FORWARD, TaskType.INVERSE, TaskType.GOAL_INTERP)


@dataclass(slots=True)
class DomainTrace:
    """The domain side of a unit: the compiled world, the trajectory's states and actions, the goal."""

    domain: Domain
    ref: str  # what loads the domain again (domain_ref)
    world: DomainWorld
    states: list[DState]
    actions: list[DAction]
    goal: DGoal
    goal_text: str
    graphs: dict[DState, SceneGraph] = field(default_factory=dict)

    def graph(self, s: DState) -> SceneGraph:
        g = self.graphs.get(s)
        if g is None:
            g = self.graphs[s] = self.world.to_graph(s)
        return g


def forward_label(world: DomainWorld, state: DState, action: DAction) -> tuple[str, DState | None]:
    """The forward answer of ``action`` in ``state`` and the next state (``None``: refused)."""
    out = world.apply(state, action)
    if not out.ok:
        return P.forward_answer(state.facts, state.facts, (out.reason, out.message)), None
    return P.forward_answer(state.facts, out.state.facts), out.state


class DomainUnitSampler:
    """Rows of one domain unit under per-type quotas (same interface as the GSR ``UnitSampler``)."""

    def __init__(self, unit_tag: str, episodes: list[Episode], traces: list[Any], rng: random.Random,
                 mix: MixConfig) -> None:
        self.tag, self.eps, self.rng, self.mix = unit_tag, episodes, rng, mix
        self.traces: list[DomainTrace] = traces
        self.pool = [tr.world.ground_actions() for tr in self.traces]
        self.seen: set[int] = set()
        self.rows: list[Row] = []

    def emit(self, ttype: TaskType, ei: int, prompt: list[Message], answer: str, graph: SceneGraph,
             instruction: str, meta: dict[str, Any]) -> bool:
        messages = prompt + [{"role": "assistant", "content": answer}]
        key = dedup_key(messages)
        if key in self.seen:
            return False
        self.seen.add(key)
        ep, tr = self.eps[ei], self.traces[ei]
        meta.update(scene_key=ep.scene_key, dynamics=ep.dynamics.value, domain=tr.ref, view=[])
        self.rows.append({
            "sample_id": f"{self.tag}-{ttype.value}-{len(self.rows)}", "task_type": ttype.value,
            "source": ep.source, "family": ep.family, "split": "", "heldout": "none",
            "trajectory_id": ep.episode_id, "messages": messages, "scene_graph": dumps(graph),
            "goal": P.goal_document(tr.ref, tr.goal_text), "instruction": instruction,
            "valid_objects": list(graph.ids), "reference": answer,
            "meta": json.dumps(meta, separators=(",", ":")), "_key": key,
        })
        return True

    def fill(self, quotas: dict[TaskType, int]) -> list[Row]:
        makers: dict[TaskType, Callable[[], bool]] = {
            TaskType.NEXT_ACTION: self.next_action, TaskType.FORWARD: self.forward,
            TaskType.INVERSE: self.inverse, TaskType.GOAL_INTERP: self.goal_interp}
        for ttype, quota in quotas.items():
            if ttype not in makers:
                continue
            made = tries = 0
            while made < quota and tries < 4 * quota + 8:
                tries += 1
                made += bool(makers[ttype]())
        return self.rows

    def _pick(self) -> tuple[int, Episode, DomainTrace]:
        ei = self.rng.randrange(len(self.eps))
        return ei, self.eps[ei], self.traces[ei]

    def next_action(self) -> bool:
        ei, ep, tr = self._pick()
        t = self.rng.randrange(len(tr.states))
        graph = tr.graph(tr.states[t])
        history = list(ep.actions[:t]) if self.rng.random() < self.mix.history_rate else []
        action = END if t == len(tr.actions) else tr.world.text(tr.actions[t])
        prompt = P.planning_messages(tr.domain, graph, ep.instructions[0], history)
        return self.emit(TaskType.NEXT_ACTION, ei, prompt, robosr_action_answer(action), graph, ep.instructions[0],
                         {"t": t, "history": len(history)})

    def forward(self) -> bool:
        ei, _ep, tr = self._pick()
        rng = self.rng
        t = rng.randrange(len(tr.states))
        s = tr.states[t]
        if t < len(tr.actions) and rng.random() < self.mix.forward_plan_rate:
            a = tr.actions[t]
        else:
            want_ok = rng.random() >= self.mix.forward_refused_rate
            for _ in range(12):
                a = rng.choice(self.pool[ei])
                if tr.world.apply(s, a).ok == want_ok:
                    break
            else:
                return False
        answer, nxt = forward_label(tr.world, s, a)
        graph = tr.graph(s)
        cmd = tr.world.text(a)
        return self.emit(TaskType.FORWARD, ei, P.forward_messages(tr.domain, graph, cmd), answer, graph, "",
                         {"t": t, "action": cmd, "valid": nxt is not None})

    def inverse(self) -> bool:
        ei, _ep, tr = self._pick()
        rng = self.rng
        t = rng.randrange(len(tr.states))
        s = tr.states[t]
        if t < len(tr.actions) and rng.random() >= self.mix.inverse_random_walk_rate:
            a = tr.actions[t]
            nxt = tr.states[t + 1]
        else:
            for _ in range(20):
                a = rng.choice(self.pool[ei])
                out = tr.world.apply(s, a)
                if out.ok and out.state != s:
                    nxt = out.state
                    break
            else:
                return False
        before, after = tr.graph(s), tr.graph(nxt)
        return self.emit(TaskType.INVERSE, ei, P.inverse_messages(tr.domain, before, after), tr.world.text(a), before,
                         "", {"t": t, "n": 1, "after": json.loads(dumps(after))})

    def goal_interp(self) -> bool:
        ei, ep, tr = self._pick()
        t = 0 if self.rng.random() < 0.7 else self.rng.randrange(len(tr.states))
        graph = tr.graph(tr.states[t])
        final = tr.graph(tr.states[-1])
        return self.emit(TaskType.GOAL_INTERP, ei, P.goal_messages(tr.domain, graph, ep.instructions[0]),
                         tr.goal_text, graph, ep.instructions[0], {"t": t, "final": json.loads(dumps(final))})


# -- verification ------------------------------------------------------------------------------------------
_PLAN_CACHE: dict[tuple[str, str, frozenset[Any]], int | None] = {}


def _plan_length(ref: str, goal_s: str, world: DomainWorld, goal: DGoal, state: DState) -> int | None:
    from robosr.domains.search import plan

    key = (ref, goal_s, state.facts)
    if key not in _PLAN_CACHE:
        if len(_PLAN_CACHE) > 16_384:
            _PLAN_CACHE.clear()
        res = plan(world, goal, state, max_expansions=50_000)
        _PLAN_CACHE[key] = len(res.actions) if res.solved else None
    return _PLAN_CACHE[key]


def ground_text(text: str, world: DomainWorld) -> DGoal:
    from robosr.domains.goals import ground_goal, parse_goal_text

    return ground_goal(parse_goal_text(text), world)


def check_domain_row(row: dict[str, Any], meta: dict[str, Any], graph: SceneGraph) -> tuple[Any, str] | None:
    """Re-check a domain row with the domain it names (the engine's :class:`~robosr.data.checker.Problem`s)."""
    from robosr.data.checker import Problem
    from robosr.domains.load import domain_by_ref
    from robosr.domains.world import DAction, DomainWorld
    from robosr.errors import CommandParseError, RobosrError

    ref = meta.get("domain")
    goal_doc = P.read_goal_document(row["goal"])
    if not isinstance(ref, str) or goal_doc is None or goal_doc[0] != ref:
        return Problem.SCHEMA, "a domain row names its domain in meta and in the goal column (robosr.domain_goal)"
    try:
        domain = domain_by_ref(ref)
    except RobosrError as exc:
        return Problem.SCHEMA, f"domain {ref!r} cannot be loaded: {exc}"
    world = DomainWorld(domain, graph)
    s = world.initial
    user, ref_answer = row["messages"][1]["content"], row["reference"]
    t = TaskType(row["task_type"])
    if P.scene_text(graph) not in user:
        return Problem.PROMPT_MISMATCH, "the prompt does not show scene_graph"
    goal = ground_text(goal_doc[1], world)
    if t is TaskType.NEXT_ACTION:
        line = ref_answer.splitlines()[-1] if ref_answer else ""
        if line.strip() == f"Action: {END}":
            return None if goal.satisfied(world, s) else (Problem.END_TOO_EARLY, "END but the goal does not hold")
        try:
            act = world.resolve(line, s)
        except CommandParseError as exc:
            return Problem.ACTION_UNPARSABLE, exc.reason
        out = world.apply(s, act) if isinstance(act, DAction) else act
        if not out.ok:
            return Problem.ACTION_INVALID, f"{out.reason}: {out.message}"
        l0 = _plan_length(ref, goal_doc[1], world, goal, s)
        l1 = _plan_length(ref, goal_doc[1], world, goal, out.state)
        if l0 is None or l1 is None or l1 != l0 - 1:
            return Problem.ACTION_NOT_OPTIMAL, f"plan length {l0} before, {l1} after {line!r}"
        return None
    if t is TaskType.FORWARD:
        act = world.resolve(meta["action"], s)
        want = forward_label(world, s, act)[0] if isinstance(act, DAction) else \
            P.forward_answer(s.facts, s.facts, (act.reason, act.message))
        return None if want == ref_answer else (Problem.FORWARD_MISMATCH, f"expected {want!r}")
    if t is TaskType.INVERSE:
        try:
            act = world.resolve(ref_answer, s)
        except CommandParseError as exc:
            return Problem.INVERSE_INVALID, exc.reason
        out = world.apply(s, act) if isinstance(act, DAction) else act
        if not out.ok:
            return Problem.INVERSE_INVALID, f"{ref_answer!r}: {out.reason}: {out.message}"
        if out.state != world.state_of(loads(json.dumps(meta["after"]))):
            return Problem.INVERSE_MISMATCH, "replay does not reach the 'after' scene"
        return None
    if t is TaskType.GOAL_INTERP:
        answered = ground_text(ref_answer, world)
        if set(answered.parts) != set(goal.parts):
            return Problem.GOAL_TARGET_FALSE, f"{ref_answer!r} is not the task's goal {goal_doc[1]!r}"
        final = world.state_of(loads(json.dumps(meta["final"])))
        return None if goal.satisfied(world, final) else (Problem.GOAL_UNSATISFIED,
                                                           "the final state does not satisfy the goal")
    return Problem.SCHEMA, f"task type {t.value!r} is not built from domains"


__all__ = ["TYPES", "DomainTrace", "DomainUnitSampler", "check_domain_row", "forward_label", "ground_text"]
