"""Prompts and answers for the data engine's non-planning sample types.

The planning prompt (``next_action``) is :func:`robosr.prompts.robosr_planning_messages` with
:func:`robosr.prompts.robosr_action_answer`; this module renders the other five task types
(scene abstraction both ways, forward prediction, inverse reasoning, goal interpretation) so the
data engine, agents and reward functions share one format.  Answers are deterministic functions
of their labels (sorted, one fact per line) so a reward can compare them exactly.
"""

from __future__ import annotations

import random
import re
from collections.abc import Sequence

from robosr.errors import GoalError
from robosr.prompts import Message
from robosr.schema.diff import SceneDiff
from robosr.schema.graph import Edge, SceneGraph
from robosr.schema.text import render_compact
from robosr.schema.wire import node_string
from robosr.world.goal_text import parse_goal_text, render_goal
from robosr.world.goals import Condition, Goal, HasState, Located, NotLocated

SCENE_TO_TEXT_SYSTEM = (
    "You are RoBoSR. Describe a robot's tabletop scene graph in plain English: every object, its open/closed "
    "state and where it is. Use the exact object names."
)
TEXT_TO_SCENE_SYSTEM = (
    "You are RoBoSR. Turn a description of a tabletop scene into its scene graph: one line 'Objects: ...' "
    "(name, with (open)/(closed) for openable objects) and one line 'Relations: ...' ('A on B' / 'A in B'), "
    "both sorted by name."
)
FORWARD_SYSTEM = (
    "You are RoBoSR. Predict how a command changes the scene graph: list removed relations as '- A(rel)B', added "
    "relations as '+ A(rel)B' and state changes as '~ X: before -> after'; answer '(no change)' if the command "
    "is refused."
)
INVERSE_SYSTEM = (
    "You are RoBoSR. Given a scene graph before and after, list the commands (one per line, in order) that turn "
    "the first into the second. Commands: 'move X in Y', 'move X on Y', 'move X to table', 'open Z', 'close Z'."
)
GOAL_SYSTEM = (
    "You are RoBoSR. Read the instruction and write the goal scene relations and states it asks for, one per "
    "line, sorted: 'X in Y', 'X on Y', 'X not in Y' (forbidden) or 'Z open' / 'Z closed'."
)


# -- scene abstraction ---------------------------------------------------------------------------------------------
def canonical_scene(graph: SceneGraph) -> str:
    """The scene in sorted order: the ``text_to_scene`` target (a description fixes no order)."""
    nodes = sorted(graph.nodes, key=lambda n: n.id)
    edges = sorted((e for e in graph.edges if e.relation != "part_of"), key=lambda e: (e.subject, e.relation, e.object))
    return render_compact(SceneGraph(tuple(nodes), tuple(edges)))


_KIND_NOUN = {"cube": "cube", "mug": "mug", "box": "box", "lid_box": "lidded box", "drawer": "drawer",
              "bowl": "bowl", "plate": "plate", "cabinet": "cabinet", "book": "book", "table": "table"}
_ON = ("{s} is on {o}.", "{s} sits on {o}.", "{s} rests on top of {o}.", "On {o} there is {s}.",
       "You can see {s} on {o}.", "{s} has been placed on {o}.")
_IN = ("{s} is in {o}.", "{s} is inside {o}.", "{s} lies in {o}.", "Inside {o} is {s}.",
       "{o} contains {s}.", "{s} has been put into {o}.")
_OTHER = ("{s} is {rel} {o}.", "Seen from the camera, {s} is {rel} {o}.")
_REL_PHRASE = {"adjacent": "next to", "tilted_against": "tilted against", "partially_occluded": "partially hidden by"}
_PHRASE_REL = {v: k for k, v in _REL_PHRASE.items()}
_STATE = ("{s} is {st}.", "{s} is currently {st}.", "{s} stands {st}.", "Right now {s} is {st}.")
_OPENERS = ("The scene contains {objs}.", "On the workspace: {objs}.", "Objects present: {objs}.",
            "I can see {objs}.", "There are {n} objects: {objs}.")


def _noun(graph: SceneGraph, node_id: str, rng: random.Random) -> str:
    node = graph.node(node_id)
    kind = _KIND_NOUN.get(node.category, "object")
    colours = "/".join(node.colours)
    if rng.random() < 0.5:
        return node_id
    words = f"{colours + ' ' if colours else ''}{kind}"
    return f"{node_id} ({'an' if words[0] in 'aeiou' else 'a'} {words})"


def _join(items: Sequence[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def describe_scene(graph: SceneGraph, rng: random.Random) -> str:
    """A natural-language description of every object, state and relation, phrased at random.

    Exact node ids are kept (possibly with a colour/kind gloss) so the description determines
    the graph; sentence order, templates and glosses vary.
    """
    ids = [n.id for n in graph.nodes]
    listed = ids[:]
    rng.shuffle(listed)
    sentences = [rng.choice(_OPENERS).format(objs=_join(listed), n=len(listed))]
    facts: list[str] = []
    for e in graph.edges:
        if e.relation == "part_of":
            facts.append(f"{e.subject} is part of {e.object}.")
            continue
        s = _noun(graph, e.subject, rng)
        tmpl = rng.choice(_ON if e.relation == "on" else _IN if e.relation == "in" else _OTHER)
        rel = _REL_PHRASE.get(e.relation, e.relation.replace("_", " "))
        facts.append(tmpl.format(s=s, o=e.object, rel=rel))
    for n in graph.nodes:
        if n.state is not None:
            facts.append(rng.choice(_STATE).format(s=n.id, st=n.state))
    rng.shuffle(facts)
    return " ".join(sentences + facts)


_NAME_RE = r"[A-Za-z0-9_/\-]+"
_GLOSS_RE = r"(?: \((?:a|an) [a-z/ ]+\))?"


def _template_regex(tmpl: str) -> re.Pattern[str]:
    out = re.escape(tmpl)
    for key, pat in (("s", rf"(?P<s>{_NAME_RE}){_GLOSS_RE}"), ("o", rf"(?P<o>{_NAME_RE})"),
                     ("rel", r"(?P<rel>[a-z ]+?)"), ("st", r"(?P<st>open|closed)")):
        out = out.replace(re.escape("{" + key + "}"), pat)
    return re.compile(f"^{out}$")


# states and part_of first: the generic "{s} is {rel} {o}" template would also match them
_FACT_PATTERNS = ([(_template_regex(t), "state") for t in _STATE]
                  + [(re.compile(rf"^(?P<s>{_NAME_RE}) is part of (?P<o>{_NAME_RE})\.$"), "part_of")]
                  + [(_template_regex(t), "on") for t in _ON] + [(_template_regex(t), "in") for t in _IN]
                  + [(_template_regex(t), "") for t in _OTHER])
_OPENER_PATTERNS = [re.compile("^" + re.escape(t).replace(re.escape("{objs}"), "(?P<objs>.+)")
                               .replace(re.escape("{n}"), r"\d+") + "$") for t in _OPENERS]


def parse_description(text: str) -> tuple[set[str], set[tuple[str, str, str]], dict[str, str]]:
    """Read a :func:`describe_scene` text back: (object ids, (subject, relation, object) facts, states).

    The reward for ``scene_to_text`` and the check in ``robosr data verify``; raises ``ValueError`` on a
    sentence that no template produces.
    """
    sentences = [x.strip() + "." for x in re.split(r"(?<=\.)\s+", text.strip()) if x.strip()]
    sentences = [x[:-1] if x.endswith("..") else x for x in sentences]
    if not sentences:
        raise ValueError("empty description")
    objects: set[str] = set()
    m = next((p.match(sentences[0]) for p in _OPENER_PATTERNS if p.match(sentences[0])), None)
    if m is None:
        raise ValueError(f"first sentence {sentences[0]!r} does not list the objects")
    items = m["objs"]
    objects = {x.strip() for x in re.split(r", | and ", items) if x.strip()}
    facts: set[tuple[str, str, str]] = set()
    states: dict[str, str] = {}
    for sent in sentences[1:]:
        for pat, kind in _FACT_PATTERNS:
            fm = pat.match(sent)
            if fm is None:
                continue
            if kind == "state":
                states[fm["s"]] = fm["st"]
            else:
                rel = kind or _PHRASE_REL.get(fm["rel"], fm["rel"].replace(" ", "_"))
                facts.add((fm["s"], rel, fm["o"]))
            break
        else:
            raise ValueError(f"sentence {sent!r} matches no description template")
    return objects, facts, states


def scene_facts(graph: SceneGraph) -> tuple[set[str], set[tuple[str, str, str]], dict[str, str]]:
    """The same triple for a graph (what a correct description must say)."""
    return ({n.id for n in graph.nodes}, {(e.subject, e.relation, e.object) for e in graph.edges},
            {n.id: n.state for n in graph.nodes if n.state is not None})


def scene_to_text_messages(graph: SceneGraph) -> list[Message]:
    return [{"role": "system", "content": SCENE_TO_TEXT_SYSTEM},
            {"role": "user", "content": f"Scene:\n{render_compact(graph)}\nDescribe this scene."}]


def text_to_scene_messages(description: str) -> list[Message]:
    return [{"role": "system", "content": TEXT_TO_SCENE_SYSTEM},
            {"role": "user", "content": f"Description: {description}\nWrite the scene graph."}]


# -- forward / inverse -----------------------------------------------------------------------------------------------
def forward_messages(graph: SceneGraph, command: str) -> list[Message]:
    return [{"role": "system", "content": FORWARD_SYSTEM},
            {"role": "user", "content": f"Scene:\n{render_compact(graph)}\nCommand: {command}\nWhat changes?"}]


def forward_answer(delta: SceneDiff) -> str:
    """``delta.edges_only`` rendered with sorted lines (removals, additions, state changes)."""
    d = delta.edges_only
    return SceneDiff(added_edges=tuple(sorted(d.added_edges)), removed_edges=tuple(sorted(d.removed_edges)),
                     state_changes=tuple(sorted(d.state_changes, key=lambda c: c.node))).render()


def inverse_messages(before: SceneGraph, after: SceneGraph) -> list[Message]:
    return [{"role": "system", "content": INVERSE_SYSTEM},
            {"role": "user", "content": f"Before:\n{render_compact(before)}\nAfter:\n{render_compact(after)}\n"
                                        "Which commands lead from before to after?"}]


def inverse_answer(commands: Sequence[str]) -> str:
    return "\n".join(commands)


def parse_inverse_answer(text: str) -> list[str]:
    return [ln.strip() for ln in text.splitlines() if ln.strip()]


# -- goal interpretation ---------------------------------------------------------------------------------------------
def goal_messages(graph: SceneGraph, instruction: str) -> list[Message]:
    return [{"role": "system", "content": GOAL_SYSTEM},
            {"role": "user", "content": f"Scene:\n{render_compact(graph)}\nInstruction: {instruction}\n"
                                        "What are the goal relations and states?"}]


def goal_answer(relations: Sequence[Edge], states: Sequence[tuple[str, str]],
                forbidden: Sequence[Edge] = ()) -> str:
    """Sorted lines ``X in|on Y``, ``X not in|on Y`` (forbidden relations) and ``Z open|closed``: the
    grounded subset of the goal text (:mod:`robosr.world.goal_text`), rendered by its renderer."""
    conds: list[Condition] = [Located(e.subject, e.relation, e.object)
                              for e in sorted(relations, key=lambda e: (e.subject, e.relation, e.object))]
    conds += [NotLocated(e.subject, e.relation, e.object)
              for e in sorted(forbidden, key=lambda e: (e.subject, e.relation, e.object))]
    conds += [HasState(n, st) for n, st in sorted(states)]
    return render_goal(Goal(tuple(conds))) if conds else ""


def parse_goal_answer(text: str) -> tuple[list[Edge], list[tuple[str, str]], list[Edge]]:
    """Inverse of :func:`goal_answer`: (relations, states, forbidden), parsed with the goal grammar.

    Anything outside the grounded subset (selectors, sets, assignments) or not in the grammar raises
    ``ValueError`` (a :class:`~robosr.world.goal_text.GoalSyntaxError` names the token and what was expected).
    """
    if not text.strip():
        return [], [], []
    try:
        goal = parse_goal_text(text)
    except GoalError as exc:
        raise ValueError(str(exc)) from None
    rels: list[Edge] = []
    states: list[tuple[str, str]] = []
    forbidden: list[Edge] = []
    for c in goal.conditions:
        if isinstance(c, Located | NotLocated) and isinstance(c.subject, str) and isinstance(c.target, str) \
                and c.relation in ("in", "on"):
            (rels if isinstance(c, Located) else forbidden).append(Edge(c.subject, c.relation, c.target))
        elif isinstance(c, HasState):
            states.append((c.obj, c.state))
        else:
            raise ValueError(f"goal line {c.describe()!r} is not 'X in|on Y', 'X not in|on Y' or 'Z open|closed'")
    return rels, states, forbidden


def explicit_instruction(relations: Sequence[Edge], states: Sequence[tuple[str, str]], rng: random.Random) -> str:
    """The goal written out as relations: an equivalent goal form of a natural-language instruction."""
    facts = [f"{e.subject} {e.relation} {e.object}" for e in relations] + [f"{n} {s}" for n, s in states]
    rng.shuffle(facts)
    head = rng.choice(("Reach this goal: ", "Goal state: ", "Make these true: ", "Target: "))
    return head + "; ".join(facts)


# -- reasoning traces for next_action ----------------------------------------------------------------------------------
_REASON_TEMPLATES = {
    "object_covered": "{b} is on {x}, so {b} must be moved off first",
    "target_covered": "{b} is on {y}, so {y} must be cleared first",
    "target_closed": "{y} is closed, so it must be opened first",
    "source_closed": "{x} is inside {p}, which is closed, so {p} must be opened first",
    "source_covered": "{b} is on {p}, which holds {x}, so {b} must be moved first",
    "cube_in_covered_container": "{b} is on {p}, which holds {x}, so {b} must be moved first",
    "target_drawer_blocked": "{b} above {y} is open, so it must be closed first (drawer rule)",
    "source_drawer_blocked": "{b} above {p} is open, so it must be closed first (drawer rule)",
    "target_full": "{y} is full, so something must be taken out first",
}


def precondition_reasoning(reason: str, args: dict[str, str]) -> str | None:
    """A short trace naming the precondition an enabling action satisfies (``None`` if no template)."""
    tmpl = _REASON_TEMPLATES.get(reason)
    return tmpl.format(**args) if tmpl else None


def goal_reasoning(command: str, fact: str) -> str:
    return f"the goal needs {fact}, and nothing blocks '{command}' now"


def done_reasoning() -> str:
    return "every goal condition already holds"


def node_label(graph: SceneGraph, node_id: str) -> str:
    n = graph.get(node_id)
    return node_string(n) if n is not None else node_id
