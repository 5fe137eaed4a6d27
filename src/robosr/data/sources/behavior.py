"""BEHAVIOR-100 plans (eai-eval layout) stepped through the PDDL domain with unified-planning.

Config: ``domain`` (``resources/behavior/behavior.pddl``), ``problems`` (folder of ``<activity>.pddl``
problem files), ``plans`` (JSON ``{activity: ["(op arg ...)", ...]}``, as ``gold_pddl_plan.json``),
optional ``instructions`` (JSON ``{activity: text}``).  Each gold plan is applied step by step with
unified-planning's sequential simulator (conditional effects included); the state after each
step becomes a scene graph: ``ontop`` -> ``on``, ``inside`` -> ``in``, ``holding x`` -> ``x in hand``,
``open`` -> state (for objects
that have an ``open`` fact anywhere), other fluents dropped.  The per-step graphs are *recorded*
(dynamics ``recorded``): verify checks forward targets against them.
"""

from __future__ import annotations

import json
import random
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from robosr.data.records import Dynamics, Episode, TaskType, scene_key
from robosr.data.sources.base import SOURCES, UnitEpisodes
from robosr.errors import ConfigError, DataError
from robosr.schema.graph import CLOSED, OPEN, Edge, Node, SceneGraph, make_attributes
from robosr.schema.vocab import Affordances
from robosr.world.goals import Goal, HasState, Located

PREDICATES = {"ontop": "on", "inside": "in"}


@dataclass(frozen=True, slots=True)
class Behavior100Config:
    name: ClassVar[str] = "behavior100"
    domain: str = ""
    problems: str = ""
    plans: str = ""
    instructions: str = ""

    def build(self) -> Behavior100Source:
        return Behavior100Source(self)


SOURCES.add("behavior100", Behavior100Config)


def _name(token: str) -> str:
    return re.sub(r"[^a-z0-9_]+", "_", token.lower())


def _graph(facts: list[tuple[str, tuple[str, ...]]], objects: list[str], openable: set[str]) -> SceneGraph:
    true = set(facts)
    nodes = []
    for o in objects:
        state = (OPEN if ("open", (o,)) in true else CLOSED) if o in openable else None
        nodes.append(Node(_name(o), "item", make_attributes({"family": _name(o).rsplit("_", 1)[0]}), state,
                          Affordances(container=True, openable=state is not None)))
    edges = [Edge(_name(a[0]), PREDICATES[p], _name(a[1])) for p, a in facts if p in PREDICATES and len(a) == 2]
    edges += [Edge(_name(a[0]), "in", "hand") for p, a in facts if p == "holding" and len(a) == 1]
    return SceneGraph(tuple(nodes), tuple(edges))


def step_plan(domain: Path, problem: Path, plan: list[str]) -> tuple[list[SceneGraph], list[str], Goal]:
    try:
        from unified_planning.io import PDDLReader
        from unified_planning.shortcuts import SequentialSimulator, get_environment
    except ImportError as exc:  # pragma: no cover - environment dependent
        raise ConfigError("the behavior100 source needs unified-planning (pip install 'robosr[planning]')") from exc
    get_environment().error_used_name = False  # a predicate and an action are both called 'open'
    get_environment().credits_stream = None
    with warnings.catch_warnings():  # "Name open already defined" (allowed above)
        warnings.simplefilter("ignore", UserWarning)
        prob = PDDLReader().parse_problem(str(domain), str(problem))
    objects = [o.name for o in prob.all_objects]
    actions = {a.name.lower(): a for a in prob.actions}

    def facts(state: Any) -> list[tuple[str, tuple[str, ...]]]:
        """True ground boolean fluents of a UP state (closed world: unset means the default, false)."""
        chain = []
        cur = state
        while cur is not None:  # UPState keeps only the changes against its parent
            chain.append(cur._values)
            cur = cur._father
        merged: dict[Any, Any] = {}
        for values in reversed(chain):
            merged.update(values)
        out = []
        for fe, val in merged.items():
            if val.is_true() and fe.is_fluent_exp():
                out.append((fe.fluent().name.lower(), tuple(str(a) for a in fe.args)))
        return sorted(out)

    with SequentialSimulator(problem=prob) as sim:
        state = sim.get_initial_state()
        seq = [facts(state)]
        texts = []
        for i, step in enumerate(plan):
            toks = step.strip().strip("()").split()
            if not toks or toks[0].lower() not in actions:
                raise DataError(f"{problem.name} plan step {i}: unknown operator in {step!r}")
            act = actions[toks[0].lower()]
            args = [prob.object(t) for t in toks[1:]]
            nxt = sim.apply(state, act, args)
            if nxt is None:
                raise DataError(f"{problem.name} plan step {i}: {step!r} is not applicable")
            state = nxt
            seq.append(facts(state))
            texts.append(" ".join(toks).lower())
    openable = {a[0] for fs in seq for p, a in fs if p == "open"}
    for g in prob.goals:  # objects the goal opens or closes are openable too
        for lit in (g.args if g.is_and() else [g]):
            base = lit.arg(0) if lit.is_not() else lit
            if base.is_fluent_exp() and base.fluent().name.lower() == "open":
                openable.add(str(base.args[0]))
    graphs = [_graph(fs, objects, openable) for fs in seq]
    conds: list[Any] = []
    for g in prob.goals:
        for lit in (g.args if g.is_and() else [g]):
            neg = lit.is_not()
            base = lit.arg(0) if neg else lit
            if not base.is_fluent_exp():
                continue
            p = base.fluent().name.lower()
            names = tuple(str(a) for a in base.args)
            if p in PREDICATES and not neg and len(names) == 2:
                conds.append(Located(_name(names[0]), PREDICATES[p], _name(names[1])))
            elif p == "open":
                conds.append(HasState(_name(names[0]), CLOSED if neg else OPEN))
    return graphs, texts, Goal(tuple(conds))


class Behavior100Source:
    name = "behavior100"

    def __init__(self, cfg: Behavior100Config) -> None:
        plans = json.loads(Path(cfg.plans).read_text(encoding="utf-8"))
        instr = json.loads(Path(cfg.instructions).read_text(encoding="utf-8")) if cfg.instructions else {}
        if not isinstance(plans, dict):
            raise DataError(f"{cfg.plans}: expected {{activity: [plan steps]}}")
        if not Path(cfg.domain).exists():
            raise DataError(f"BEHAVIOR domain file {cfg.domain} does not exist")
        self.episodes: list[Episode] = []
        self.skipped: list[tuple[str, str]] = []  # (activity, why): unreadable problem or inapplicable step
        for activity, plan in sorted(plans.items()):
            problem = Path(cfg.problems) / f"{activity}.pddl"
            if not problem.exists():
                self.skipped.append((activity, f"no problem file {problem}"))
                continue
            try:
                graphs, texts, goal = step_plan(Path(cfg.domain), problem, list(plan))
            except (DataError, SyntaxError, ValueError, KeyError) as exc:
                self.skipped.append((activity, f"{type(exc).__name__}: {exc}"))
                continue
            except Exception as exc:  # unified-planning's own parse errors have no common base class
                if type(exc).__module__.startswith("unified_planning"):
                    self.skipped.append((activity, f"{type(exc).__name__}: {exc}"))
                    continue
                raise
            short = activity.split("_0_")[0]  # '<activity>_0_<scene>_int_...' problem ids
            text = instr.get(activity) or instr.get(short) or short.replace("_", " ")
            self.episodes.append(Episode(
                "behavior100", f"b100_{short}", f"b100-{activity}", scene_key(graphs[0]), tuple(graphs),
                tuple(texts), (text,), goal if goal.conditions else None, (False,) * len(texts), Dynamics.RECORDED,
                {"task_types": [t.value for t in TaskType if t is not TaskType.NEXT_ACTION and t is not TaskType.INVERSE]}))

    def unit(self, index: int, rng: random.Random) -> UnitEpisodes | None:
        return [(self.episodes[index % len(self.episodes)], None)] if self.episodes else None
