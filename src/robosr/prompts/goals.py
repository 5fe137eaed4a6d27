"""Prompts for goal parsing (``goal_spec`` samples, the ``model`` and ``llm`` goal parsers).

The prompt is short on purpose: the instruction and the names present in the observed scene (with
their categories and colours), because constrained decoding -- not the prompt -- keeps the answer
inside the goal grammar and the scene.  The answer is goal text (:mod:`robosr.world.goal_text`) in
the compact form of :func:`robosr.world.goal_ground.compact_goal`.
"""

from __future__ import annotations

from robosr.prompts import Message
from robosr.schema.graph import SceneGraph

GOAL_SPEC_SYSTEM = "Write the goal of the instruction as goal text, one condition per line, using only the listed names."
LLM_GOAL_SYSTEM = (
    GOAL_SPEC_SYSTEM + " Forms: 'X in Y', 'X on Y', 'X not in Y', 'Z open', 'Z closed', 'every [colour] kind in Y', "
    "'every kind except colour in Y', '{a, b} in Y', 'each of a, b in distinct {d1, d2} only'. Answer with the goal text only."
)


def short_name(graph: SceneGraph, node_id: str) -> str:
    """The last path segment when it is unique in ``graph`` (``drawer_low`` for ``short_cabinet/drawer_low``)."""
    tail = node_id.rsplit("/", 1)[-1]
    if tail == node_id or tail in graph:
        return node_id
    return tail if sum(1 for i in graph.ids if i.endswith("/" + tail)) == 1 else node_id


def scene_names(graph: SceneGraph) -> list[str]:
    """Names a goal may use, in scene order: movable objects, containers, openable parts and the table."""
    return [short_name(graph, n.id) for n in graph.nodes if n.category != "cabinet"]


def scene_roles(graph: SceneGraph) -> tuple[list[str], list[str], list[str]]:
    """(movable, target, openable) names, short and full, for role-narrowed decoding."""
    def both(nodes: list[str]) -> list[str]:
        return list(dict.fromkeys([*(short_name(graph, n) for n in nodes), *nodes]))

    nodes = graph.nodes
    movable = both([n.id for n in nodes if n.affordances.movable and n.category not in ("drawer", "cabinet")])
    targets = both([n.id for n in nodes if n.affordances.container or n.category in ("table", "plate", "box",
                                                                                         "lid_box", "drawer")])
    openable = both([n.id for n in nodes if n.affordances.openable])
    return movable, targets, openable


def scene_kinds(graph: SceneGraph) -> list[str]:
    """Categories a selector may name: the small movable things (boxes are targets, not subjects)."""
    return sorted({n.category for n in graph.nodes if n.affordances.movable
                   and n.category not in ("box", "lid_box", "drawer", "cabinet", "table")})


def scene_colours(graph: SceneGraph) -> list[str]:
    return sorted({c for n in graph.nodes for c in n.colours})


def goal_spec_user(graph: SceneGraph, instruction: str) -> str:
    return f"Names: {', '.join(scene_names(graph))}\nInstruction: {instruction}\nGoal:"


def goal_spec_messages(graph: SceneGraph, instruction: str) -> list[Message]:
    return goal_spec_chat(goal_spec_user(graph, instruction))


def goal_spec_chat(user: str) -> list[Message]:
    """The ``goal_spec`` chat around a user turn (:func:`goal_spec_user`'s text)."""
    return [{"role": "system", "content": GOAL_SPEC_SYSTEM}, {"role": "user", "content": user}]


# Few-shot examples for the ``llm`` parser: (names, instruction, goal text); written for this module,
# not taken from any evaluation suite.
FEW_SHOT: tuple[tuple[str, str, str], ...] = (
    ("table, red_box, blue_box, red_cube1, red_cube2, blue_cube1",
     "Could you put every red block in the blue box?", "every red cube in blue_box"),
    ("table, drawer_low, drawer_middle, drawer_high, milk, popcorn, ketchup",
     "milk, popcorn and ketchup each go in their own drawer, nothing else in them",
     "each of milk, popcorn, ketchup in distinct {drawer_low, drawer_middle, drawer_high} only"),
    ("table, red_box, yellow_box, red_mug1, yellow_mug1, red_cube1",
     "sort the mugs and cubes into the box of matching colour",
     "every red cube/mug in red_box\nevery yellow cube/mug in yellow_box"),
    ("table, drawer_low, drawer_high, green_cube1", "open the top drawer", "drawer_high open"),
)


def llm_goal_messages(graph: SceneGraph, instruction: str) -> list[Message]:
    """Few-shot chat for an instruction-following LLM (the ``llm`` goal parser)."""
    msgs: list[Message] = [{"role": "system", "content": LLM_GOAL_SYSTEM}]
    for names, instr, goal in FEW_SHOT:
        msgs.append({"role": "user", "content": f"Names: {names}\nInstruction: {instr}\nGoal:"})
        msgs.append({"role": "assistant", "content": goal})
    msgs.append({"role": "user", "content": goal_spec_user(graph, instruction)})
    return msgs
