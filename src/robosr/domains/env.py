"""A domain as the runner's environment: :class:`DomainEnvironment`.

:func:`robosr.bench.runner.run_episode` (``env=DomainEnvironment(domain)``) drives it with its
feedback loop, so a domain episode is an ordinary :class:`~robosr.bench.records.EpisodeRecord`:
the same records, metrics, resumable ``episodes.jsonl``, ``summary.json`` and tables as
``robosr bench gsr``.  What the domain brings:

* replies are read with the domain's command parser (:meth:`extract`, :meth:`read_command`), never
  GSR's, and applied under the domain's rules with the shared outcome taxonomy
  (:class:`robosr.bench.env.Outcome`): a refusal's ``reason`` is a
  :class:`~robosr.bench.env.DomainReason`, one of the codes the domain declares (:attr:`last_reason`
  keeps the code), and an accepted command's effect note maps to an outcome as the domain's
  ``notes`` say (the ``gsr`` domain: ``no_effect`` and ``no_completion`` = timeout); without a
  mapping, a command that changes nothing is ``no_effect``;
* observations are the domain's graphs; the records' wire form (``nodes``/``edges``) adds the flag
  states a GSR node string cannot show (``white_mug[filled]``);
* episodes are scored under the task's :class:`~robosr.domains.goals.DGoal` (:meth:`finish_episode`):
  ``official_*`` and ``strict_*`` are the goal's success and per-condition progress, the record's
  ``suite`` is the domain's name and its ``family`` the task's id prefix.

Only the ``feedback`` mode runs here: ``reference`` is GSR-bench's own protocol and ``perturb``
displaces objects with GSR's rules.
"""

from __future__ import annotations

import re
import time
from typing import TYPE_CHECKING, Any

from robosr.bench.env import DomainReason, Outcome, StepOutcome
from robosr.bench.records import EpisodeRecord, Mode
from robosr.domains.commands import normalize_command
from robosr.domains.spec import Domain
from robosr.domains.tasks import DomainTask
from robosr.domains.world import DAction, DomainWorld, DOutcome, DState
from robosr.errors import CommandParseError, ConfigError, DomainError
from robosr.schema.graph import SceneGraph
from robosr.schema.wire import node_string, to_wire

if TYPE_CHECKING:
    from robosr.bench.runner import EpisodeRun
    from robosr.domains.goals import DGoal


_ACTION = re.compile(r"^\s*(?:[-*>]\s*)?(?:\*\*)?action(?:\*\*)?\s*:", re.IGNORECASE)


def wire_form(graph: SceneGraph) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """GSR wire strings, with the domain's flag states on the node (``white_mug[filled]``)."""
    _, edges = to_wire(graph)
    nodes = []
    for n in graph.nodes:
        flags = dict(n.attributes).get("flags")
        nodes.append(node_string(n) + (f"[{flags}]" if flags else ""))
    return tuple(nodes), tuple(edges)


class DomainEnvironment:
    """Symbolic environment of one domain; ``profile`` is ``domain:<name>``."""

    def __init__(self, domain: Domain) -> None:
        self.domain = domain
        self.profile = domain.profile
        self.world: DomainWorld | None = None
        self.state: DState | None = None
        self.goal: DGoal | None = None
        self.last_reason: str | None = None
        self._codes = domain.reason_codes
        self._view: tuple[DState, SceneGraph, tuple[str, ...], tuple[str, ...]] | None = None

    # -- the Environment protocol ------------------------------------------------------------------------
    def reset(self, task: DomainTask) -> SceneGraph:
        if not isinstance(task, DomainTask):
            raise ConfigError(f"a DomainEnvironment runs domain tasks (robosr.domains.DomainTask), got "
                              f"{type(task).__name__}")
        self.world = w = task.world(self.domain)
        self.goal = task.goal(w)
        self.state = w.initial
        self._view = None
        self.last_reason = None
        return self.observe()

    def _live(self) -> tuple[DomainWorld, DState]:
        if self.world is None or self.state is None:
            raise ConfigError("DomainEnvironment used before reset()")
        return self.world, self.state

    def view(self) -> tuple[SceneGraph, tuple[str, ...], tuple[str, ...]]:
        """The current graph and its wire form (rendered once per state)."""
        w, s = self._live()
        v = self._view
        if v is None or v[0] is not s:
            g = w.to_graph(s)
            v = self._view = (s, g, *wire_form(g))
        return v[1], v[2], v[3]

    def observe(self) -> SceneGraph:
        return self.view()[0]

    def step(self, command: str) -> StepOutcome:
        try:
            act = self.read_command(command)
        except CommandParseError as exc:
            self.last_reason = "unparseable"
            return StepOutcome(Outcome.UNPARSEABLE, None, self.observe(), None, exc.reason)
        return self.step_action(act, command)

    def close(self) -> None:
        self.world = self.state = self.goal = None
        self._view = None

    # -- what the runner's loop uses -------------------------------------------------------------------------
    def check_mode(self, mode: Mode | str) -> None:
        if Mode(mode) is not Mode.FEEDBACK:
            raise ConfigError(f"domain {self.domain.name!r} runs in feedback mode only (reference is GSR-bench's "
                              f"protocol, perturb displaces with GSR's rules), got {Mode(mode).value}")

    def extract(self, reply: str) -> str | None:
        """The command of a reply under this domain's language: the first ``Action:`` line the domain's
        parser reads, else the first bare line it reads (as :func:`robosr.world.commands.extract_command`
        does for GSR); normalised (prefix, quotes, case), ``None`` if no line reads."""
        w, _ = self._live()
        lines = [ln.strip() for ln in reply.splitlines() if ln.strip()]
        # an 'Action:' line's payload, as GSR-bench's reply parser hands the validator only the command
        for ln in [_ACTION.sub("", x).strip() for x in lines if _ACTION.match(x)] + lines:
            try:
                w.parse(ln)
            except CommandParseError:
                continue
            return normalize_command(ln, w.domain.reader)
        return None

    def read_command(self, text: str) -> DAction | DOutcome:
        w, s = self._live()
        return w.resolve(text, s)

    def step_action(self, act: DAction | DOutcome, command: str) -> StepOutcome:
        w, s = self._live()
        self.last_reason = None
        out = act if isinstance(act, DOutcome) else w.apply(s, act)
        if not out.ok:
            self.last_reason = out.reason
            return StepOutcome(Outcome.REFUSED, command, self.observe(), self.reason(out.reason), out.message)
        notes = self.domain.notes
        if out.note is not None and out.note in notes:
            status = Outcome(notes[out.note])
        else:
            status = Outcome.NO_EFFECT if out.state == s and not notes else Outcome.EXECUTED
        self.state = out.state
        return StepOutcome(status, command, self.observe(), None, out.message)

    def reason(self, code: str | None) -> DomainReason:
        """The typed reason of a refusal; a code the domain does not declare is a bug in the domain."""
        if code is None or code not in self._codes:
            raise DomainError(f"{self.domain.source}: refusal reason {code!r} is not declared by domain "
                              f"{self.domain.name!r} (declared: {sorted(self._codes)})")
        return DomainReason(code)

    def set_state(self, state: DState) -> None:
        self.state = state

    # -- scoring -------------------------------------------------------------------------------------------
    def finish_episode(self, run: EpisodeRun, t_start: float, t_score: float) -> EpisodeRecord:
        """The episode's record, scored under the task's goal (see the module docstring)."""
        w, s = self._live()
        goal = self.goal
        assert goal is not None
        task: Any = run.task
        assert run.end is not None
        ev = goal.evaluate(w, s)
        progress = sum(c.met for c in ev) / len(ev) if ev else 1.0
        success = all(c.met for c in ev)
        visited: list[Any] = list(run.visited)  # this environment's states (DState)
        met_any = success or any(goal.satisfied(w, v) for v in dict.fromkeys(visited))
        _, nodes, edges = self.view()
        loc = w.domain.location_relations
        before = {f[1]: f for f in w.initial.facts if f[0] in loc}
        moved = tuple((f[1], f[0], f[2]) for f in sorted(s.facts) if f[0] in loc and before.get(f[1]) != f)
        subjects, targets = goal_roles(goal, w)
        parsed, match = _goal_parse(run.agent, goal, w)
        t_end = time.perf_counter()
        return EpisodeRecord(
            task_id=task.id, number=None, suite=self.domain.name, level="", family=task.id.split("/")[0],
            agent=run.agent.name, privileged=bool(run.agent.privileged), mode=run.mode, seed=run.seed,
            max_steps=run.budget, instruction=run.shown, steps=tuple(run.steps), end_reason=run.end,
            final_nodes=nodes, final_edges=edges, official_progress=progress, official_success=success,
            strict_progress=progress, strict_success=success, official_met_any_step=met_any,
            strict_met_any_step=met_any, goal_subjects=subjects, goal_targets=targets, moved=moved, error=run.error,
            profile=self.profile, parsed_goal=parsed, goal_match=match, seconds=t_end - t_start,
            agent_seconds=run.agent_seconds, scoring_seconds=t_end - t_score)


def goal_roles(goal: DGoal, world: DomainWorld) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """``(subjects, targets)`` of the goal's binary facts, in scene order."""
    from robosr.domains.goals import Lit, Seq

    subjects: set[str] = set()
    targets: set[str] = set()
    for p in goal.parts:
        if isinstance(p, Lit) and not p.negated:
            subjects.add(p.fact[1])
            targets.update(p.fact[2:])
        elif isinstance(p, Seq):
            subjects.update(x for g in p.groups for x in g)
            targets.add(p.target)
    names = world.names
    return tuple(n for n in names if n in subjects), tuple(n for n in names if n in targets)


def _goal_parse(agent: Any, goal: DGoal, world: DomainWorld) -> tuple[str | None, str | None]:
    """A goal-reading agent's parse (``parsed_dgoal``; ``None``: it could not read the instruction) and
    how it compares with the evaluator's goal: exact, equivalent (the same conditions in another
    order) or wrong (a Goal Understanding Error)."""
    text = getattr(agent, "parsed_goal", None)
    text = text if isinstance(text, str) else None
    if not hasattr(agent, "parsed_dgoal"):
        return text, None
    parsed = agent.parsed_dgoal
    if parsed is None:
        return text, "not_parsed"
    if parsed == goal:
        return text, "exact"
    return text, "equivalent" if set(parsed.parts) == set(goal.parts) else "wrong"


__all__ = ["DomainEnvironment", "goal_roles", "wire_form"]
