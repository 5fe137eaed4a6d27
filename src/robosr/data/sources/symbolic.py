"""Verb-effect rules for sources without robosr's precondition model (VirtualHome, EPIC, BDDL goals).

Commands use robosr's language (``move X in|on Y``, ``move X in hand``, ``open Z``, ``close Z``);
effects only: a move replaces the object's location edge, open/close set the state.  The same
function labels the samples and re-checks them in ``robosr data verify``.
"""

from __future__ import annotations

from robosr.errors import DataError
from robosr.schema.graph import CLOSED, OPEN, Edge, SceneGraph
from robosr.schema.vocab import HAND
from robosr.world.commands import Verb, parse_command


def step(graph: SceneGraph, command: str) -> SceneGraph:
    """The graph after ``command``; unknown objects raise :class:`DataError` naming them."""
    cmd = parse_command(command)
    if cmd.obj not in graph:
        raise DataError(f"symbolic step {command!r}: no object {cmd.obj!r} in the scene")
    if cmd.verb is Verb.MOVE:
        assert cmd.target is not None and cmd.prep is not None
        if cmd.target != HAND and cmd.target not in graph:
            raise DataError(f"symbolic step {command!r}: no target {cmd.target!r} in the scene")
        kept = tuple(e for e in graph.edges if not (e.subject == cmd.obj and e.relation in ("on", "in", "out")))
        return graph.with_edges(kept + (Edge(cmd.obj, cmd.prep.value, cmd.target),))
    return graph.with_state(cmd.obj, OPEN if cmd.verb is Verb.OPEN else CLOSED)


def rollout(graph: SceneGraph, commands: list[str]) -> list[SceneGraph]:
    out = [graph]
    for c in commands:
        out.append(step(out[-1], c))
    return out
