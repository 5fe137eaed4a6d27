"""Prompts of a declarative domain (:mod:`robosr.domains`): the one rendering the ``llm`` and ``model``
agents and the data engine share when an episode or a sample runs under ``domain:<name>``.

The system prompt is the domain's action vocabulary read from its schemas: for every action its
command forms (``put|move {x} on|onto {y}``), what each parameter must be (categories,
affordances) and what each precondition requires, with its reason code -- the same code a refusal
reports, so the model reads the refusal it gets against the rule it was told.  The scene is
:func:`robosr.schema.text.render_compact` with parts, plus the domain's flag states (``filled``,
``switched_on``) that have no GSR node state.  Goals are written in the domain's goal text
(:func:`robosr.domains.goals.goal_text`: ``rel(a, b)``, ``!rel(a, b)``, ``seq(rel, target: a|b < c)``).
Answers keep the compact chat format (:func:`robosr.prompts.robosr_action_answer`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from robosr.prompts import END, Message, planning_turn
from robosr.schema.graph import SceneGraph
from robosr.schema.text import render_compact

if TYPE_CHECKING:
    from robosr.domains.spec import ActionSchema, Domain, Param, Precondition

GOAL_FORMAT = "robosr.domain_goal"
GOAL_FORMS = ("facts like rel(a, b) and state(a), negated as !rel(a, b), and seq(rel, target: a|b < c) for an "
              "order (a or b first, then c), joined by ' & '")


class _Var(dict[str, str]):
    """Template variables shown as their upper-case names (``{x!r}`` -> ``'X'``)."""

    def __missing__(self, key: str) -> str:
        return key.upper()


def _template(text: str) -> str:
    try:
        return text.format_map(_Var())
    except (ValueError, IndexError, AttributeError):
        return text


def _param(p: Param) -> str:
    need = []
    if p.categories:
        need.append("a " + " or ".join(sorted(p.categories)))
    need += [f"{a}" for a in p.affordances]
    return f"{p.name.upper()}: " + (", ".join(need) if need else "any object")


def _precondition(p: Precondition) -> str:
    return f"{p.reason}: {_template(p.message)}" if p.message else p.reason


def action_lines(schema: ActionSchema) -> list[str]:
    """One action's vocabulary entry: forms, parameters, description and preconditions."""
    forms = " | ".join(f"'{_template(s)}'" for s in schema.syntax)
    head = f"- {schema.name}: {forms}"
    if schema.description:
        head += f" -- {schema.description}"
    lines = [head]
    if schema.params:
        lines.append("  parameters: " + "; ".join(_param(p) for p in schema.params))
    if schema.pre:
        lines.append("  refusals (reason: message): " + "; ".join(_precondition(p) for p in schema.pre))
    return lines


def action_vocabulary(domain: Domain) -> str:
    """Every action of the domain (alternative words separated by '|', parameters in upper case)."""
    return "\n".join(line for a in domain.actions for line in action_lines(a))


def planning_system(domain: Domain) -> str:
    return (f"You are RoBoSR, a robot task planner for the {domain.name} domain, reasoning over scene graphs. "
            f"Commands (exact object names for the upper-case parameters):\n{action_vocabulary(domain)}\n"
            f"Answer with one line 'Action: <command>' (optionally preceded by one 'Reasoning:' line), or "
            f"'Action: {END}' when the task is done.")


def node_flags(graph: SceneGraph) -> list[str]:
    """``state object`` for the domain's flag states (kept in the node attribute ``flags``)."""
    out = []
    for n in graph.nodes:
        flags = dict(n.attributes).get("flags")
        if flags:
            out += [f"{f} {n.id}" for f in str(flags).split("+") if f]
    return sorted(out)


def scene_text(graph: SceneGraph) -> str:
    """Objects, every relation (parts and spatial ones included) and the flag states."""
    flags = node_flags(graph)
    return render_compact(graph, include_parts=True) + ("\nStates: " + "; ".join(flags) if flags else "")


def planning_user(graph: SceneGraph, instruction: str, history: Sequence[str] = (),
                  feedback: str | None = None) -> str:
    return planning_turn(scene_text(graph), instruction, history, feedback)


def planning_messages(domain: Domain, graph: SceneGraph, instruction: str, history: Sequence[str] = (),
                      feedback: str | None = None) -> list[Message]:
    """The next-action prompt of a domain episode (``next_action`` samples, ``llm``/``model`` agents)."""
    return [{"role": "system", "content": planning_system(domain)},
            {"role": "user", "content": planning_user(graph, instruction, history, feedback)}]


def forward_system(domain: Domain) -> str:
    return (f"You are RoBoSR, a world model of the {domain.name} domain. Commands:\n{action_vocabulary(domain)}\n"
            "Predict what a command changes: removed facts as '- rel(a, b)', added facts as '+ rel(a, b)', one per "
            "line, sorted; 'no change' if it changes nothing; 'refused (<reason>): <message>' if a precondition "
            "refuses it.")


def forward_messages(domain: Domain, graph: SceneGraph, command: str) -> list[Message]:
    return [{"role": "system", "content": forward_system(domain)},
            {"role": "user", "content": f"Scene:\n{scene_text(graph)}\nCommand: {command}\nWhat changes?"}]


def inverse_messages(domain: Domain, before: SceneGraph, after: SceneGraph) -> list[Message]:
    system = (f"You are RoBoSR, reasoning backwards in the {domain.name} domain. Commands:\n"
              f"{action_vocabulary(domain)}\nAnswer with the one command that leads from the first scene to the "
              "second.")
    return [{"role": "system", "content": system},
            {"role": "user", "content": f"Before:\n{scene_text(before)}\nAfter:\n{scene_text(after)}\n"
                                        "Which command leads from before to after?"}]


def goal_messages(domain: Domain, graph: SceneGraph, instruction: str) -> list[Message]:
    rels = ", ".join(sorted(domain.predicate_names()))
    system = (f"You are RoBoSR. Read an instruction in the {domain.name} domain and write its goal as {GOAL_FORMS}. "
              f"Predicates: {rels}. Use the exact object names of the scene.")
    return [{"role": "system", "content": system},
            {"role": "user", "content": f"Scene:\n{scene_text(graph)}\nTask: {instruction}\nWhat is the goal?"}]


def _fact(f: tuple[str, ...]) -> str:
    return f"{f[0]}({', '.join(f[1:])})"


def forward_answer(before: frozenset[tuple[str, ...]], after: frozenset[tuple[str, ...]],
                   refusal: tuple[str | None, str] | None = None) -> str:
    """The forward target: removed then added facts, sorted, one per line; ``no change``; or the refusal
    as ``refused (<reason>): <message>``."""
    if refusal is not None:
        return f"refused ({refusal[0]}): {refusal[1]}"
    lines = [f"- {_fact(f)}" for f in sorted(before - after)] + [f"+ {_fact(f)}" for f in sorted(after - before)]
    return "\n".join(lines) or "no change"


def goal_document(domain_ref: str, text: str) -> str:
    """The ``goal`` column of a domain sample: the domain to load (shipped name or file) and the goal text."""
    import json

    return json.dumps({"format": GOAL_FORMAT, "version": 1, "domain": domain_ref, "goal": text},
                      separators=(",", ":"), ensure_ascii=False)


def read_goal_document(text: str) -> tuple[str, str] | None:
    """``(domain_ref, goal_text)`` of a domain sample's ``goal`` column, ``None`` for any other goal."""
    import json

    if not text or GOAL_FORMAT not in text:
        return None
    doc = json.loads(text)
    if not isinstance(doc, dict) or doc.get("format") != GOAL_FORMAT or doc.get("version") != 1 \
            or not isinstance(doc.get("domain"), str) or not isinstance(doc.get("goal"), str):
        return None
    return doc["domain"], doc["goal"]


__all__ = ["GOAL_FORMAT", "GOAL_FORMS", "forward_answer", "goal_document", "read_goal_document", "action_lines", "action_vocabulary", "forward_messages", "forward_system", "goal_messages",
           "inverse_messages", "node_flags", "planning_messages", "planning_system", "planning_user", "scene_text"]
