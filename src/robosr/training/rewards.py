"""GRPO rewards computed by robosr's world model (pure Python: no torch).

The paper's reward is ``R = λ1·R_S + λ2·R_G + λ3·R_T``:

* ``R_S`` (step-wise constraint): 1 if the output is ``END`` and the goal holds in
  the current scene graph; ``-α`` if the output carries more than one executable
  primitive (the policy must emit exactly one action per step); 0 otherwise.
* ``R_G`` (scene-graph grounding): 1 if every object the predicted action names
  exists in the current graph, else 0 (``END`` names no object, so it scores 0).
* ``R_T`` (termination): 1 for ``END`` with the goal satisfied, ``-β`` for ``END``
  with the goal unsatisfied, 0 otherwise.

An optional dense reward ``R_P`` runs one world-model step: 1 if the action is
executable and raises the goal's progress, else 0.

An optional shaping reward ``R_F`` (λ5, ``lambda_format``) grades how far the
reply's first line got towards one grounded command: 0.25 for the ``Action:``
prefix, 0.5 x the share of its words that are verbs, ``END``, names of the scene
or prepositions, 0.25 if the line parses as a command or ``END``.  The paper's rewards are all-or-nothing,
so a weak policy (a tiny or briefly fine-tuned model) gets 0 for every completion
of a group, the group's reward standard deviation is 0 and GRPO has no gradient;
``R_F`` separates the completions of a group from the first step on.

Each reward is a callable with trl's reward-function signature
``f(prompts, completions, **columns) -> list[float]``; the columns are the
data engine's ``scene_graph`` (robosr JSON of SG_t), ``goal`` (goal JSON) and
``valid_objects`` (node ids of SG_t).  trl sums them with ``reward_weights``
(λ1..λ4) and logs each separately.

Declarative domains (:mod:`robosr.domains`): a row whose ``goal`` column is a domain goal document
(``robosr.domain_goal``: the domain's shipped name or file, and the goal text; what
``robosr data build --domain`` writes) is scored under that domain -- completions are read with the
domain's command parser, the goal is the domain's goal over its relations and states (ordering
included) and ``R_P`` steps the domain's rules.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from functools import lru_cache
from typing import Any

from robosr.errors import CommandParseError, DataError, RobosrError
from robosr.prompts import END
from robosr.schema.graph import SceneGraph
from robosr.schema.jsonio import loads as graph_loads
from robosr.world.commands import Command, Verb, parse_command
from robosr.world.goal_io import goal_from_json
from robosr.world.goals import Goal, evaluate
from robosr.world.model import apply_command


class CompletionKind(StrEnum):
    END = "end"
    COMMAND = "command"
    UNPARSEABLE = "unparseable"


@dataclass(frozen=True, slots=True)
class ParsedCompletion:
    kind: CompletionKind
    command: Command | None  # the first executable primitive (the one a runner would execute)
    primitives: int  # executable primitives in the whole output (END not counted)
    objects: tuple[str, ...] = ()  # under a domain: the names the first primitive's parameters take
    action: Any = None  # under a domain: that primitive as text the domain parses


_PREFIX = re.compile(r"^\s*(?:[-*>]\s*)?(?:\*\*)?action(?:\*\*)?\s*:\s*(?:\*\*)?\s*", re.IGNORECASE)
_END = re.compile(r"^[`'\"*\s]*end[`'\".!*\s]*$", re.IGNORECASE)


def completion_text(completion: Any) -> str:
    """trl passes a string (standard rows) or a list of messages (conversational rows)."""
    if isinstance(completion, str):
        return completion
    if isinstance(completion, list):
        return "".join(str(m.get("content", "")) for m in completion if isinstance(m, dict))
    if isinstance(completion, dict):
        return str(completion.get("content", ""))
    raise DataError(f"completion must be a string or a list of messages, got {type(completion).__name__}")


def parse_completion(text: str) -> ParsedCompletion:
    """Read every line as a possible primitive; the first ``Action:`` line decides the kind.

    Lines with an ``Action:`` prefix are primitives; bare lines count too when they
    parse as a command (``move a in b`` on its own line is executable by GSR's
    runner).  ``Reasoning:`` lines never count.
    """
    first: Command | None = None
    first_is_end = False
    decided = False
    count = 0
    for raw in text.splitlines():
        line = raw.strip()
        if not line or line.lower().startswith("reasoning"):
            continue
        has_prefix = bool(_PREFIX.match(line))
        body = _PREFIX.sub("", line) if has_prefix else line
        if _END.match(body):
            if not decided:
                first_is_end, decided = True, True
            continue
        try:
            cmd = parse_command(body)
        except CommandParseError:
            continue
        count += 1
        if not decided:
            first, decided = cmd, True
    if first_is_end:
        return ParsedCompletion(CompletionKind.END, None, count)
    if first is not None:
        return ParsedCompletion(CompletionKind.COMMAND, first, count)
    return ParsedCompletion(CompletionKind.UNPARSEABLE, None, count)


@dataclass(frozen=True, slots=True)
class _Scene:
    graph: SceneGraph
    goal: Goal | None
    satisfied: bool
    progress: float
    domain: Any = None  # a _DomainScene when the row's goal names a declarative domain

    def parse(self, text: str) -> ParsedCompletion:
        return parse_completion(text) if self.domain is None else self.domain.parse(text)


class _DomainScene:
    """SG_t under a declarative domain: its compiled world, the grounded goal, the domain's parser."""

    def __init__(self, graph: SceneGraph, ref: str, goal_text: str) -> None:
        from robosr.data.domain import ground_text
        from robosr.domains.load import domain_by_ref
        from robosr.domains.world import DomainWorld

        self.world = DomainWorld(domain_by_ref(ref), graph)
        self.goal = ground_text(goal_text, self.world)
        self.state = self.world.initial
        self.words = frozenset({"end"} | {w.lower() for a in self.world.domain.actions for syn in a.syntax
                                          for tok in syn.split() if not tok.startswith("{") for w in tok.split("|")})

    def parse(self, text: str) -> ParsedCompletion:
        """As :func:`parse_completion`, with the domain's command forms."""
        first: ParsedCompletion | None = None
        count = 0
        for raw in text.splitlines():
            line = raw.strip()
            if not line or line.lower().startswith("reasoning"):
                continue
            body = _PREFIX.sub("", line)
            if _END.match(body):
                if first is None:
                    first = ParsedCompletion(CompletionKind.END, None, 0)
                continue
            try:
                _, args = self.world.parse(body)
            except CommandParseError:
                continue
            count += 1
            if first is None:
                first = ParsedCompletion(CompletionKind.COMMAND, None, 0, args, body)
        if first is None:
            return ParsedCompletion(CompletionKind.UNPARSEABLE, None, count)
        return ParsedCompletion(first.kind, None, count, first.objects, first.action)

    def progress_after(self, parsed: ParsedCompletion) -> float | None:
        """The goal's progress after the completion's command, ``None`` if the domain refuses it."""
        from robosr.domains.world import DAction

        act = self.world.resolve(parsed.action, self.state)
        if not isinstance(act, DAction):
            return None
        out = self.world.apply(self.state, act)
        return self.goal.progress(self.world, out.state) if out.ok else None


@lru_cache(maxsize=4096)
def _scene(scene_graph: str, goal: str) -> _Scene:
    """Parse SG_t and the goal once per prompt (trl scores ``num_generations`` completions each)."""
    try:
        graph = graph_loads(scene_graph)
    except RobosrError as exc:
        raise DataError(f"reward column 'scene_graph' is not robosr scene-graph JSON: {exc}") from None
    if not goal:
        return _Scene(graph, None, False, 0.0)
    from robosr.prompts.domain import read_goal_document

    try:
        doc = read_goal_document(goal)
    except (json.JSONDecodeError, RecursionError) as exc:
        raise DataError(f"reward column 'goal' is not goal JSON: {exc}") from None
    if doc is not None:
        try:
            d = _DomainScene(graph, *doc)
        except RobosrError as exc:
            raise DataError(f"reward column 'goal' names domain {doc[0]!r}, which cannot score it: {exc}") from None
        return _Scene(graph, None, d.goal.satisfied(d.world, d.state), d.goal.progress(d.world, d.state), d)
    try:
        g = goal_from_json(json.loads(goal))
    except (json.JSONDecodeError, RobosrError) as exc:
        raise DataError(f"reward column 'goal' is not robosr goal JSON: {exc}") from None
    ev = evaluate(g, graph)
    return _Scene(graph, g, ev.satisfied, ev.progress)


def _objects(cmd: Command) -> tuple[str, ...]:
    if cmd.verb is Verb.MOVE and cmd.target is not None:
        return (cmd.obj, cmd.target)
    return (cmd.obj,)


def step_reward(parsed: ParsedCompletion, goal_satisfied: bool, alpha: float) -> float:
    if parsed.primitives > 1:
        return -alpha
    if parsed.kind is CompletionKind.END and goal_satisfied:
        return 1.0
    return 0.0


def grounding_reward(parsed: ParsedCompletion, valid_objects: Sequence[str]) -> float:
    names = _objects(parsed.command) if parsed.command is not None else parsed.objects
    if not names:
        return 0.0
    valid = set(valid_objects)
    return 1.0 if all(name in valid for name in names) else 0.0


def termination_reward(parsed: ParsedCompletion, goal_satisfied: bool, beta: float) -> float:
    if parsed.kind is not CompletionKind.END:
        return 0.0
    return 1.0 if goal_satisfied else -beta


def progress_reward(parsed: ParsedCompletion, scene: _Scene) -> float:
    """One world-model step: 1 if the command executes and the goal's progress rises."""
    if scene.domain is not None:
        after = scene.domain.progress_after(parsed) if parsed.action is not None else None
        return 1.0 if after is not None and after > scene.progress else 0.0
    if parsed.command is None or scene.goal is None:
        return 0.0
    out = apply_command(scene.graph, parsed.command)
    if not out.ok:
        return 0.0
    return 1.0 if evaluate(scene.goal, out.graph).progress > scene.progress else 0.0


_WORD = re.compile(r"[A-Za-z0-9_]+")
_NAME_WORD = re.compile(r"[A-Za-z0-9_/\-]+")
_VERBS = frozenset(v.value for v in Verb) | {"end"}
_PREPS = frozenset({"in", "on", "into", "onto", "inside", "to"})


def format_reward(text: str, valid_objects: Sequence[str], domain: _DomainScene | None = None) -> float:
    """Graded progress towards one grounded command, in [0, 1] (see the module docstring); under a
    ``domain`` its command words count as verbs and its parser decides what parses."""
    line = next((ln.strip() for ln in text.splitlines()
                 if ln.strip() and not ln.strip().lower().startswith("reasoning")), "")
    prefixed = bool(_PREFIX.match(line))
    body = _PREFIX.sub("", line) if prefixed else line
    words = (_WORD if domain is None else _NAME_WORD).findall(body)  # domain names may hold '/' (parts)
    if not words:
        return 0.25 if prefixed else 0.0
    valid = set(valid_objects)
    verbs = _VERBS if domain is None else domain.words
    known = sum(1 for w in words if w in valid or w.lower() in verbs or w.lower() in _PREPS) / len(words)
    score = 0.25 * prefixed + 0.5 * known
    if _END.match(body):
        return score + 0.25
    try:
        if domain is None:
            parse_command(body)
        else:
            domain.world.parse(body)
    except CommandParseError:
        return score
    return score + 0.25


def _column(kwargs: dict[str, Any], name: str, n: int) -> list[Any]:
    if name not in kwargs:
        raise DataError(f"reward needs dataset column {name!r}; got columns {sorted(kwargs)}")
    col = list(kwargs[name])
    if len(col) != n:
        raise DataError(f"column {name!r} has {len(col)} values for {n} completions")
    return col


class _Reward:
    """Base of the trl-compatible reward callables (``__name__`` is what trl logs)."""

    __name__ = "reward"

    def __call__(self, prompts: Sequence[Any] | None = None, completions: Sequence[Any] = (),
                 **kwargs: Any) -> list[float]:
        n = len(completions)
        graphs = _column(kwargs, "scene_graph", n)
        goals = _column(kwargs, "goal", n)
        valid = _column(kwargs, "valid_objects", n) if self.needs_valid else [()] * n
        out = []
        for comp, sg, goal, objs in zip(completions, graphs, goals, valid):
            scene = _scene(sg, goal or "")
            out.append(self.score(scene.parse(completion_text(comp)), scene, list(objs or ())))
        return out

    needs_valid = False

    def score(self, parsed: ParsedCompletion, scene: _Scene, valid_objects: list[str]) -> float:
        raise NotImplementedError  # pragma: no cover


class StepReward(_Reward):
    __name__ = "r_step"

    def __init__(self, alpha: float = 1.0) -> None:
        self.alpha = alpha

    def score(self, parsed: ParsedCompletion, scene: _Scene, valid_objects: list[str]) -> float:
        return step_reward(parsed, scene.satisfied, self.alpha)


class GroundingReward(_Reward):
    __name__ = "r_grounding"
    needs_valid = True

    def score(self, parsed: ParsedCompletion, scene: _Scene, valid_objects: list[str]) -> float:
        return grounding_reward(parsed, valid_objects)


class TerminationReward(_Reward):
    __name__ = "r_termination"

    def __init__(self, beta: float = 1.0) -> None:
        self.beta = beta

    def score(self, parsed: ParsedCompletion, scene: _Scene, valid_objects: list[str]) -> float:
        return termination_reward(parsed, scene.satisfied, self.beta)


class FormatReward(_Reward):
    __name__ = "r_format"
    needs_valid = True

    def __call__(self, prompts: Sequence[Any] | None = None, completions: Sequence[Any] = (),
                 **kwargs: Any) -> list[float]:
        valid = _column(kwargs, "valid_objects", len(completions))  # needs no scene: no graph parse
        goals = list(kwargs.get("goal") or [""] * len(completions))
        graphs = list(kwargs.get("scene_graph") or [""] * len(completions))
        out = []
        for c, v, goal, sg in zip(completions, valid, goals, graphs):
            dom = _scene(sg, goal).domain if goal and "robosr.domain_goal" in goal else None  # a domain's words
            out.append(format_reward(completion_text(c), list(v or ()), dom))
        return out

    def score(self, parsed: ParsedCompletion, scene: _Scene, valid_objects: list[str]) -> float:
        raise NotImplementedError  # pragma: no cover - __call__ works on the raw text


class ProgressReward(_Reward):
    __name__ = "r_progress"

    def score(self, parsed: ParsedCompletion, scene: _Scene, valid_objects: list[str]) -> float:
        return progress_reward(parsed, scene)


def paper_rewards(*, lambda_step: float = 1.0, lambda_grounding: float = 0.5, lambda_termination: float = 1.0,
                  lambda_progress: float = 0.0, alpha: float = 1.0, beta: float = 1.0,
                  lambda_format: float = 0.0) -> tuple[list[_Reward], list[float]]:
    """The reward callables and their weights (trl's ``reward_weights``); R_P only if λ4 > 0, R_F if λ5 > 0."""
    funcs: list[_Reward] = [StepReward(alpha), GroundingReward(), TerminationReward(beta)]
    weights = [lambda_step, lambda_grounding, lambda_termination]
    if lambda_progress > 0:
        funcs.append(ProgressReward())
        weights.append(lambda_progress)
    if lambda_format > 0:
        funcs.append(FormatReward())
        weights.append(lambda_format)
    return funcs, weights


def total_reward(completion: Any, scene_graph: str, goal: str, valid_objects: Sequence[str], *,
                 lambda_step: float = 1.0, lambda_grounding: float = 0.5, lambda_termination: float = 1.0,
                 lambda_progress: float = 0.0, alpha: float = 1.0, beta: float = 1.0,
                 lambda_format: float = 0.0) -> float:
    """The weighted sum for one completion (what trl computes from :func:`paper_rewards`)."""
    funcs, weights = paper_rewards(lambda_step=lambda_step, lambda_grounding=lambda_grounding,
                                   lambda_termination=lambda_termination, lambda_progress=lambda_progress,
                                   alpha=alpha, beta=beta, lambda_format=lambda_format)
    cols = {"scene_graph": [scene_graph], "goal": [goal], "valid_objects": [list(valid_objects)]}
    return sum(w * f(None, [completion], **cols)[0] for f, w in zip(funcs, weights))


__all__ = [
    "END", "CompletionKind", "FormatReward", "GroundingReward", "ParsedCompletion", "ProgressReward", "StepReward",
    "TerminationReward", "completion_text", "format_reward", "grounding_reward", "paper_rewards", "parse_completion",
    "progress_reward", "step_reward", "termination_reward", "total_reward",
]
