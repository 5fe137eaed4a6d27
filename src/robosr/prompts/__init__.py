"""The one prompt-rendering module: LLM agents, the trained-model agent and the data engine
all render prompts here, so training data and evaluation never drift apart.

Two families:

* ``reference_*`` — GSR-bench's reference protocol (FORMAT.md §4): three
  messages, no history, the scene graph as indented JSON.
* ``robosr_*`` — robosr's compact chat format used for training data and the
  ``model`` agent: compact scene text (:func:`robosr.schema.render_compact`),
  the instruction, the commands executed so far, and one action (optionally
  preceded by a short reasoning line) as the answer.
"""

from __future__ import annotations

import json
from collections.abc import Sequence

from robosr.schema.graph import SceneGraph
from robosr.schema.text import render_compact
from robosr.schema.wire import to_wire

Message = dict[str, str]
END = "END"

REFERENCE_SYSTEM = (
    "You are a robot manipulation planner. Each turn, output exactly one command on a line of the form "
    "'Action: <command>', where <command> is 'move X in Y', 'move X into Y', 'move X on Y', 'move X to table', "
    "'put X in Y', 'open Z' or 'close Z'. Use the exact object names from the scene graph without state "
    "suffixes (drawers in full, e.g. short_cabinet/drawer_low). When the task is complete, output 'Action: END'."
)


def reference_observation(graph: SceneGraph, previous_action: str | None = None, status: str | None = None,
                          timestamp: int = 0) -> str:
    """The observation text of GSR-bench's reference tool (FORMAT.md §4) for what happened to
    ``previous_action``: executed, timed out (``no_effect``/``timeout``: the simulator never signalled
    completion) or refused as a repetition (text only, no graph)."""
    if status == "repeated" and previous_action is not None:
        return f"invalid, reason: The action \"{{'query': '{previous_action}'}}\" is the same as the one before last."
    nodes, edges = to_wire(graph)
    doc = {"timestamp": timestamp, "nodes": nodes, "edges": edges}
    body = "Current scene graph: " + json.dumps(doc, indent=2, ensure_ascii=False)
    if previous_action is None:
        return body
    if status in ("no_effect", "timeout"):
        return f"The action '{previous_action}' timed out waiting for completion signal.\n\n{body}"
    return f"The previous action '{previous_action}' was executed successfully.\n\n{body}"


def reference_messages(graph: SceneGraph, instruction: str, previous_action: str | None = None,
                       status: str | None = None) -> list[Message]:
    """The three messages of GSR-bench's reference agent (no history)."""
    return [
        {"role": "system", "content": REFERENCE_SYSTEM},
        {"role": "user", "content": reference_observation(graph, previous_action, status)},
        {"role": "user", "content": f" and user query is {instruction}"},
    ]


ROBOSR_SYSTEM = (
    "You are RoBoSR, a robot task planner that reasons over scene graphs. Commands: 'move X in Y', "
    "'move X on Y', 'move X to table', 'open Z', 'close Z', with exact object names. Answer with one line "
    "'Action: <command>' (optionally preceded by one 'Reasoning:' line), or 'Action: END' when the task is done."
)


def robosr_planning_user(
    graph: SceneGraph,
    instruction: str,
    history: Sequence[str] = (),
    feedback: str | None = None,
) -> str:
    return planning_turn(render_compact(graph), instruction, history, feedback)


def planning_turn(scene: str, instruction: str, history: Sequence[str] = (), feedback: str | None = None) -> str:
    """The per-step user message around an already rendered scene (GSR's and a domain's share it)."""
    lines = [f"Scene:\n{scene}", f"Task: {instruction}"]
    if history:
        lines.append("Done: " + "; ".join(history))
    if feedback:
        lines.append(f"Last command refused: {feedback}")
    lines.append("Next action?")
    return "\n".join(lines)


def robosr_planning_messages(
    graph: SceneGraph,
    instruction: str,
    history: Sequence[str] = (),
    feedback: str | None = None,
) -> list[Message]:
    """Prompt for the next single action (the paper's ``(SG_t, G) -> A_t``)."""
    return [
        {"role": "system", "content": ROBOSR_SYSTEM},
        {"role": "user", "content": robosr_planning_user(graph, instruction, history, feedback)},
    ]


def robosr_action_answer(action: str, reasoning: str | None = None) -> str:
    """The assistant answer format shared by training targets and the agents' parsers."""
    return f"Reasoning: {reasoning}\nAction: {action}" if reasoning else f"Action: {action}"


def reference_refusal(reason: str, previous_action: str | None = None) -> str:
    """The user message after a refused or unreadable reply (feedback/perturb modes; the reference
    protocol itself has no slot for it).  It follows the model's own reply, and deliberately ends on
    the command form rather than on a quotable 'Action: END', which small models copy back as a stop."""
    what = f"The command '{previous_action}'" if previous_action else "Your previous reply"
    return (f"{what} was not executed: {reason.rstrip('. ')}.\n"
            "Reply with the next step as one line 'Action: <command>'.")
