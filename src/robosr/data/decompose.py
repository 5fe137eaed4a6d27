"""Decompose episodes into the paper's six sample types (one scene yields many samples).

Every label comes from a transition model: for robosr episodes the world model (``World.apply``)
computes forward targets, random-walk inverse targets and reasoning traces; next actions are the
steps of optimal plans (A* suffixes stay optimal), ``END`` at the goal.  Per-scene work (graphs,
renderings, JSON) is cached per view so a unit's samples cost little beyond string formatting.
"""

from __future__ import annotations

import json
import random
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from robosr.data.augment import AugmentConfig, View, corrupt, random_view
from robosr.data.records import Dynamics, Episode, Row, TaskType, dedup_key
from robosr.prompts import END, robosr_action_answer, robosr_planning_messages
from robosr.prompts import data as P
from robosr.schema.diff import diff
from robosr.schema.graph import Edge, SceneGraph
from robosr.schema.jsonio import dumps, to_json_dict
from robosr.schema.vocab import DEFAULT_CATEGORIES
from robosr.schema.wire import to_wire
from robosr.world.goal_io import goal_dumps
from robosr.world.goals import Assignment, Goal, HasState, Located, NotLocated, Selector
from robosr.world.model import CLOSE_V, IN, MOVE, ON, OPEN_V, Action, State, World


@dataclass(frozen=True, slots=True)
class MixConfig:
    """How samples are generated inside a unit (rates are per sample)."""

    reasoning_rate: float = 0.5
    history_rate: float = 0.5
    explicit_goal_rate: float = 0.2
    forward_plan_rate: float = 0.4  # forward samples on the trajectory's own action (else a random one)
    forward_refused_rate: float = 0.1  # refused commands: answer '(no change)'
    inverse_max_steps: int = 4
    inverse_random_walk_rate: float = 0.4
    views_per_unit: int = 6
    augment: AugmentConfig = field(default_factory=AugmentConfig)


@dataclass(slots=True)
class RobosrTrace:
    """World-model side of a robosr episode: compiled world, states and resolved actions."""

    world: World
    states: list[State]
    actions: list[Action | None]  # None: not a world action (never for robosr episodes)
    graph_cache: dict[State, SceneGraph] = field(default_factory=dict)

    def graph(self, s: State) -> SceneGraph:
        g = self.graph_cache.get(s)
        if g is None:
            g = self.graph_cache[s] = self.world.to_graph(s)
        return g


def wire_doc(g: SceneGraph) -> dict[str, Any]:
    """A graph for ``meta``: GSR wire form where it is lossless (GSR names), else full robosr JSON."""
    if all(n.category != "item" or (n.affordances == DEFAULT_CATEGORIES.defaults("item") and n.state is None)
           for n in g.nodes):
        nodes, edges = to_wire(g)
        return {"nodes": nodes, "edges": edges}
    return to_json_dict(g)


def goal_facts(goal: Goal) -> tuple[list[Edge], list[tuple[str, str]], list[Edge]] | None:
    """The goal as explicit relations/states/forbidden relations, or ``None`` if it needs a choice."""
    rels: list[Edge] = []
    states: list[tuple[str, str]] = []
    forbidden: list[Edge] = []
    for c in goal.conditions:
        if isinstance(c, HasState):
            states.append((c.obj, c.state))
        elif isinstance(c, Located | NotLocated) and isinstance(c.target, str) and c.relation in ("in", "on"):
            subs = (c.subject,) if isinstance(c.subject, str) else (c.subject.names or ())
            if not subs:
                return None
            (rels if isinstance(c, Located) else forbidden).extend(Edge(s, c.relation, c.target) for s in subs)
        else:
            return None
    return rels, states, forbidden


def goal_target(goal: Goal, final: SceneGraph) -> tuple[list[Edge], list[tuple[str, str]], list[Edge]]:
    """The goal-interpretation target: each goal object's location in the final state, required states and
    forbidden relations (so it is, by construction, satisfied by the trajectory's final state)."""
    rels: dict[str, Edge] = {}
    states: list[tuple[str, str]] = []
    forbidden: list[Edge] = []

    def subjects(s: str | Selector) -> tuple[str, ...]:
        return (s,) if isinstance(s, str) else (s.names or ())

    for c in goal.conditions:
        if isinstance(c, HasState):
            states.append((c.obj, c.state))
        elif isinstance(c, NotLocated) and isinstance(c.target, str):
            forbidden.extend(Edge(s, c.relation, c.target) for s in subjects(c.subject))
        elif isinstance(c, Located | Assignment):
            subs = subjects(c.subject) if isinstance(c, Located) else tuple(
                x for g in c.groups for x in subjects(g))
            for s in subs:
                loc = final.location(s)
                if loc is not None:
                    rels[s] = loc
    return list(rels.values()), states, forbidden


def all_actions(world: World) -> list[Action]:
    acts: list[Action] = []
    for z in range(world.n):
        if world.openable[z]:
            acts += [Action(OPEN_V, z), Action(CLOSE_V, z)]
    for x in range(world.n):
        if world.movable[x]:
            for y in range(world.n):
                if y != x:
                    acts.append(Action(MOVE, x, y, ON))
                    if y != world.table:
                        acts.append(Action(MOVE, x, y, IN))
    return acts


def reasoning_for(tr: RobosrTrace, t: int, goal: Goal) -> str | None:
    """Why ``actions[t]`` comes now: the precondition it clears for a later plan step, else the goal fact."""
    w, s, a = tr.world, tr.states[t], tr.actions[t]
    if a is None:
        return None
    s1 = tr.states[t + 1]
    for later in tr.actions[t + 1:]:
        if later is None:
            continue
        out = w.apply(s, later)
        if out.ok or out.reason is None:
            continue
        after = w.apply(s1, later)
        if after.ok or after.reason is not out.reason:
            text = P.precondition_reasoning(out.reason.value, dict(out.args))
            if text:
                return text
    cmd = w.text(a)
    facts = goal_facts(goal)
    if a.verb == MOVE:
        rel = "in" if a.rel == IN else "on"
        fact = f"{w.names[a.x]} {rel} {w.names[a.y]}"
        if facts is None or any(f"{e.subject} {e.relation} {e.object}" == fact for e in facts[0]):
            return P.goal_reasoning(cmd, fact)
        return f"{w.names[a.x]} is in the way, so it goes to {w.names[a.y]}"
    state = "open" if a.verb == OPEN_V else "closed"
    return P.goal_reasoning(cmd, f"{w.names[a.x]} {state}")


class UnitSampler:
    """Generates rows for one unit (a scene and its episodes) under per-type quotas."""

    def __init__(self, unit_tag: str, episodes: list[Episode], traces: list[RobosrTrace | None],
                 rng: random.Random, mix: MixConfig) -> None:
        self.tag = unit_tag
        self.eps = episodes
        self.traces = traces
        self.rng = rng
        self.mix = mix
        g0 = episodes[0].graphs[0]
        self.views = [View()] + [random_view(g0, rng, mix.augment, allow_recolour=i % 2 == 0)
                                 for i in range(1, mix.views_per_unit)]
        # views whose names keep their colours, safe next to natural-language instructions
        self.text_safe = [i for i in range(len(self.views)) if i == 0 or i % 2 == 1]
        self._g: dict[tuple[int, int], SceneGraph] = {}
        self._json: dict[int, str] = {}
        self._goal_json: dict[tuple[int, int], str] = {}
        self.seen: set[int] = set()
        self.rows: list[Row] = []
        self.action_pool: list[list[Action]] = [(all_actions(t.world) if t else []) for t in traces]

    # -- caches ------------------------------------------------------------------------------------
    def vgraph(self, vi: int, g: SceneGraph) -> SceneGraph:
        key = (vi, id(g))
        out = self._g.get(key)
        if out is None:
            out = self._g[key] = self.views[vi].graph(g)
        return out

    def sg_json(self, g: SceneGraph) -> str:
        out = self._json.get(id(g))
        if out is None:
            out = self._json[id(g)] = dumps(g)
        return out

    def goal_json(self, vi: int, ei: int) -> str:
        goal = self.eps[ei].goal
        if goal is None:
            return ""
        out = self._goal_json.get((vi, ei))
        if out is None:
            out = self._goal_json[(vi, ei)] = goal_dumps(self.views[vi].goal(goal))
        return out

    def _noisy(self, g: SceneGraph) -> tuple[SceneGraph, tuple[str, ...]]:
        aug = self.mix.augment
        if self.rng.random() < aug.noise_rate:
            return corrupt(g, self.rng, aug.noise_edges)
        return g, ()

    def emit(self, ttype: TaskType, ei: int, vi: int, prompt: list[dict[str, str]], answer: str,
             graph: SceneGraph, instruction: str, meta: dict[str, Any]) -> bool:
        messages = prompt + [{"role": "assistant", "content": answer}]
        key = dedup_key(messages)
        if key in self.seen:
            return False
        self.seen.add(key)
        ep = self.eps[ei]
        meta.update(scene_key=ep.scene_key, dynamics=ep.dynamics.value, view=list(self.views[vi].ops))
        self.rows.append({
            "sample_id": f"{self.tag}-{ttype.value}-{len(self.rows)}",
            "task_type": ttype.value, "source": ep.source, "family": ep.family, "split": "", "heldout": "none",
            "trajectory_id": ep.episode_id, "messages": messages, "scene_graph": self.sg_json(graph),
            "goal": self.goal_json(vi, ei), "instruction": instruction, "valid_objects": list(graph.ids),
            "reference": answer, "meta": json.dumps(meta, separators=(",", ":")), "_key": key,
        })
        return True

    def fill(self, quotas: dict[TaskType, int]) -> list[Row]:
        makers: dict[TaskType, Callable[[], bool]] = {
            TaskType.NEXT_ACTION: self.next_action, TaskType.FORWARD: self.forward, TaskType.INVERSE: self.inverse,
            TaskType.GOAL_INTERP: self.goal_interp, TaskType.SCENE_TO_TEXT: self.scene_to_text,
            TaskType.TEXT_TO_SCENE: self.text_to_scene,
        }
        for ttype, quota in quotas.items():
            made = tries = 0
            while made < quota and tries < 4 * quota + 8:
                tries += 1
                made += bool(makers[ttype]())
        return self.rows

    # -- the six types --------------------------------------------------------------------------------
    def _pick(self, need_goal: bool = False) -> int | None:
        cands = [i for i, e in enumerate(self.eps) if (e.goal is not None or not need_goal)]
        return self.rng.choice(cands) if cands else None

    def next_action(self) -> bool:
        rng, mix = self.rng, self.mix
        ei = self._pick(need_goal=True)
        if ei is None:
            return False
        ep = self.eps[ei]
        steps = [t for t, ok in enumerate(ep.optimal_from) if ok] + [len(ep.actions)]
        t = rng.choice(steps)
        assert ep.goal is not None
        facts = goal_facts(ep.goal)
        explicit = (facts is not None and rng.random() < mix.explicit_goal_rate) or not ep.instructions
        vi = rng.randrange(len(self.views)) if explicit else rng.choice(self.text_safe)
        v = self.views[vi]
        if explicit:
            if facts is None:
                return False
            rels, states, forbidden = facts
            instruction = P.explicit_instruction([Edge(v.name(e.subject), e.relation, v.name(e.object)) for e in rels]
                                                 + [Edge(v.name(e.subject), "not " + e.relation, v.name(e.object))
                                                    for e in forbidden],
                                                 [(v.name(n), s) for n, s in states], rng)
        else:
            instruction = v.text(rng.choice(ep.instructions))
        graph = self.vgraph(vi, ep.graphs[t])
        shown, noise = self._noisy(graph)
        history: list[str] = []
        if rng.random() < mix.history_rate:
            skip = set(ep.meta.get("perturbation_steps", ()))
            history = [v.text(a) for i, a in enumerate(ep.actions[:t]) if i not in skip]
        reasoning = None
        tr = self.traces[ei]
        if t == len(ep.actions):
            action = END
            if rng.random() < mix.reasoning_rate:
                reasoning = P.done_reasoning()
        else:
            action = v.text(ep.actions[t])
            if tr is not None and rng.random() < mix.reasoning_rate:
                r = reasoning_for(tr, t, ep.goal)
                reasoning = v.text(r) if r else None
        prompt = robosr_planning_messages(shown, instruction, history)
        meta: dict[str, Any] = {"t": t, "noise": list(noise), "history": len(history), "explicit_goal": explicit}
        if ep.dynamics is not Dynamics.ROBOSR:  # no planner for this dynamics: keep the recorded plan to replay
            meta["remaining"] = [v.text(a) for a in ep.actions[t:]]
        return self.emit(TaskType.NEXT_ACTION, ei, vi, prompt, robosr_action_answer(action, reasoning), graph,
                         instruction, meta)

    def forward(self) -> bool:
        rng, mix = self.rng, self.mix
        ei = self._pick()
        assert ei is not None
        ep, tr = self.eps[ei], self.traces[ei]
        t = rng.randrange(len(ep.graphs))
        vi = rng.randrange(len(self.views))
        v = self.views[vi]
        before = ep.graphs[t]
        valid = True
        if t < len(ep.actions) and (tr is None or rng.random() < mix.forward_plan_rate):
            cmd, after = ep.actions[t], ep.graphs[t + 1]
        elif tr is not None:
            s = tr.states[t]
            want_ok = rng.random() >= mix.forward_refused_rate
            for _ in range(12):
                a = rng.choice(self.action_pool[ei])
                out = tr.world.apply(s, a)
                if out.ok == want_ok and (not out.ok or out.state != s):
                    break
            else:
                return False
            cmd, after, valid = tr.world.text(a), tr.graph(out.state) if out.ok else before, out.ok
        else:
            return False
        g0, g1 = self.vgraph(vi, before), self.vgraph(vi, after)
        shown, noise = self._noisy(g0)
        answer = P.forward_answer(diff(g0, g1))
        meta = {"t": t, "noise": list(noise), "action": v.text(cmd), "valid": valid}
        if ep.dynamics is Dynamics.RECORDED:
            meta["after"] = wire_doc(g1)
        return self.emit(TaskType.FORWARD, ei, vi, P.forward_messages(shown, v.text(cmd)), answer, g0, "", meta)

    def inverse(self) -> bool:
        rng, mix = self.rng, self.mix
        ei = self._pick()
        assert ei is not None
        ep, tr = self.eps[ei], self.traces[ei]
        vi = rng.randrange(len(self.views))
        v = self.views[vi]
        n = rng.randint(1, mix.inverse_max_steps)
        if tr is not None and rng.random() < mix.inverse_random_walk_rate:
            t = rng.randrange(len(ep.graphs))
            s = tr.states[t]
            cmds: list[str] = []
            for _ in range(n):
                for _try in range(20):
                    a = rng.choice(self.action_pool[ei])
                    out = tr.world.apply(s, a)
                    if out.ok and out.state != s:
                        break
                else:
                    return False
                cmds.append(tr.world.text(a))
                s = out.state
            before, after = ep.graphs[t], tr.graph(s)
        else:
            if len(ep.actions) == 0:
                return False
            n = min(n, len(ep.actions))
            t = rng.randrange(0, len(ep.actions) - n + 1)
            cmds = list(ep.actions[t:t + n])
            before, after = ep.graphs[t], ep.graphs[t + n]
        g0, g1 = self.vgraph(vi, before), self.vgraph(vi, after)
        if g0 == g1:
            return False
        shown, noise = self._noisy(g0)
        meta = {"t": t, "n": n, "noise": list(noise), "after": wire_doc(g1)}
        return self.emit(TaskType.INVERSE, ei, vi, P.inverse_messages(shown, g1),
                         P.inverse_answer([v.text(c) for c in cmds]), g0, "", meta)

    def goal_interp(self) -> bool:
        rng = self.rng
        cands = [i for i, e in enumerate(self.eps) if e.goal is not None and e.instructions]
        if not cands:
            return False
        ei = rng.choice(cands)
        ep = self.eps[ei]
        assert ep.goal is not None
        vi = rng.choice(self.text_safe)
        v = self.views[vi]
        t = 0 if rng.random() < 0.7 else rng.randrange(len(ep.graphs))
        graph = self.vgraph(vi, ep.graphs[t])
        final = self.vgraph(vi, ep.graphs[-1])
        rels, states, forbidden = goal_target(v.goal(ep.goal), final)
        instruction = v.text(rng.choice(ep.instructions))
        shown, noise = self._noisy(graph)
        meta = {"t": t, "noise": list(noise), "final": wire_doc(final)}
        return self.emit(TaskType.GOAL_INTERP, ei, vi, P.goal_messages(shown, instruction),
                         P.goal_answer(rels, states, forbidden), graph, instruction, meta)

    def _abstraction_graph(self) -> tuple[int, int, SceneGraph]:
        ei = self._pick()
        assert ei is not None
        ep = self.eps[ei]
        vi = self.rng.randrange(len(self.views))
        t = self.rng.randrange(len(ep.graphs))
        return ei, vi, self.vgraph(vi, ep.graphs[t])

    def scene_to_text(self) -> bool:
        ei, vi, g = self._abstraction_graph()
        return self.emit(TaskType.SCENE_TO_TEXT, ei, vi, P.scene_to_text_messages(g), P.describe_scene(g, self.rng),
                         g, "", {})

    def text_to_scene(self) -> bool:
        ei, vi, g = self._abstraction_graph()
        return self.emit(TaskType.TEXT_TO_SCENE, ei, vi, P.text_to_scene_messages(P.describe_scene(g, self.rng)),
                         P.canonical_scene(g), g, "", {})
