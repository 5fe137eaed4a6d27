"""The decoding grammar of the per-step ``model`` agent's reply: one GSR command over the observed names.

The reply is what :func:`robosr.prompts.robosr_action_answer` writes -- an optional ``Reasoning:``
line, then ``Action: `` and one command in the canonical forms of :func:`robosr.world.format_command`
(``move X in Y``, ``move X on Y``, ``move X to table``, ``open Z``, ``close Z``) or ``END``.  The
object slots are narrowed to the node ids of the *observed* graph by role: a subject is something
that moves, a target something that holds or supports, ``open``/``close`` take what opens.  Full ids
are used (``short_cabinet/drawer_low``), as both profiles' prompts ask.

The reasoning line is printable text of at most ``reasoning_tokens`` tokens without a comma or a
colon: GSR-bench's reference reply parser splits the reply on commas and executes the first piece
that is a command, and robosr's lenient reader takes the first ``Action:`` anywhere, so either could
otherwise read a command out of the reasoning instead of the action line.
"""

from __future__ import annotations

from dataclasses import dataclass

from robosr.errors import ConfigError
from robosr.lm.constrained import alternatives
from robosr.schema.graph import SceneGraph

# one line of printable text without a comma or a colon (a reasoning 'Action: ...' would be read first
# by robosr's lenient reply reader): no control character (str.splitlines() also breaks at
# \x0b, \x0c, \x1c-\x1e, \x85, \u2028 and \u2029), so every reader sees the same two lines
_REASON_CHAR = r"[^\x{0}-\x{1f}\x{7f}\x{85}\x{2028}\x{2029},:]"
_NOT_SUBJECTS = frozenset({"drawer", "cabinet", "table"})
_TARGET_KINDS = frozenset({"table", "plate", "bowl", "box", "lid_box", "drawer"})


@dataclass(frozen=True, slots=True)
class CommandRoles:
    """Node ids of one observed graph by the command slot they may fill."""

    movable: tuple[str, ...]
    targets: tuple[str, ...]  # ``in``/``on`` targets other than the table
    tables: tuple[str, ...]  # ``move X to <table>``
    openable: tuple[str, ...]


def command_roles(graph: SceneGraph) -> CommandRoles:
    nodes = graph.nodes
    movable = [n.id for n in nodes if n.affordances.movable and n.category not in _NOT_SUBJECTS]
    tables = [n.id for n in nodes if n.category == "table"]
    targets = [n.id for n in nodes if n.category != "table"
               and (n.affordances.container or n.category in _TARGET_KINDS)]
    openable = [n.id for n in nodes if n.affordances.openable]
    return CommandRoles(tuple(movable), tuple(targets), tuple(tables), tuple(openable))


def command_grammar(roles: CommandRoles, *, reasoning_tokens: int = 48) -> str:
    """The reply grammar in llguidance's Lark dialect; ``reasoning_tokens=0`` forbids the reasoning line."""
    if reasoning_tokens < 0:
        raise ConfigError(f"reasoning_tokens must be >= 0, got {reasoning_tokens}")
    actions = ['"END"']
    rules: list[str] = []
    if roles.movable and (roles.targets or roles.tables):
        if roles.targets:
            actions.append('"move " SUBJECT " " PREP " " TARGET')
            rules += ['PREP: "in" | "on"', f"TARGET: {alternatives(roles.targets)}"]
        if roles.tables:
            actions.append('"move " SUBJECT " to " TABLE')
            rules.append(f"TABLE: {alternatives(roles.tables)}")
        rules.append(f"SUBJECT: {alternatives(roles.movable)}")
    if roles.openable:
        actions.append('("open " | "close ") OPENABLE')
        rules.append(f"OPENABLE: {alternatives(roles.openable)}")
    head = ['start: (reasoning "\\n")? "Action: " action'] if reasoning_tokens else ['start: "Action: " action']
    if reasoning_tokens:
        head += ['reasoning: "Reasoning: " reason', f"reason[max_tokens={reasoning_tokens}]: /{_REASON_CHAR}+/"]
    head.append("action: " + " | ".join(actions))
    return "\n".join(head + rules) + "\n"


def graph_command_grammar(graph: SceneGraph, *, reasoning_tokens: int = 48) -> str:
    return command_grammar(command_roles(graph), reasoning_tokens=reasoning_tokens)


__all__ = ["CommandRoles", "command_grammar", "command_roles", "graph_command_grammar"]
