"""State consistency: what the world model predicted after the last command vs what is observed.

Promoted from the ``interpreter`` agent so every agent (and the perceived environment's belief)
uses one check with typed kinds:

* ``missing``: a predicted object is not in the observation at all;
* ``dropped``: predicted in or on something, observed on the table or fallen (``out``);
* ``displaced``: observed at another place than predicted (anything else);
* ``state_changed``: a lid or drawer is open where closed was predicted, or the reverse.

A non-empty result means the plan was made for a state that no longer holds: re-plan from the
observation.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from robosr.errors import SceneGraphError
from robosr.schema.graph import SceneGraph
from robosr.schema.vocab import TABLE
from robosr.world.model import NOWHERE, State, World


class DiscrepancyKind(StrEnum):
    MISSING = "missing"
    DROPPED = "dropped"
    DISPLACED = "displaced"
    STATE_CHANGED = "state_changed"


@dataclass(frozen=True, slots=True)
class Discrepancy:
    kind: DiscrepancyKind
    obj: str
    expected: str
    observed: str

    def __str__(self) -> str:
        return f"{self.obj}: expected {self.expected}, observed {self.observed}"

    def to_json(self) -> dict[str, str]:
        return {"kind": self.kind.value, "object": self.obj, "expected": self.expected, "observed": self.observed}


def where(world: World, state: State, i: int) -> str:
    """``'in blue_box'``, ``'on table'``, ``'nowhere'``: object ``i``'s location in ``state``."""
    c = state.loc[i]
    if c < 0:
        return "nowhere"
    p = c >> 2
    parent = "hand" if p >= world.n else world.names[p]
    return f"{('on', 'in', 'out')[c & 3]} {parent}"


def state_discrepancies(world: World, expected: State, observed: State,
                        missing: frozenset[int] = frozenset()) -> tuple[Discrepancy, ...]:
    """Every difference between two states of ``world`` (objects in ``missing`` were not observed)."""
    out: list[Discrepancy] = []
    table = world.table
    for i, name in enumerate(world.names):
        if i in missing:
            out.append(Discrepancy(DiscrepancyKind.MISSING, name, where(world, expected, i), "nowhere"))
            continue
        e, o = expected.loc[i], observed.loc[i]
        if e != o:
            onto_table = o != NOWHERE and (o >> 2) == table and table >= 0
            fell = o != NOWHERE and o & 3 == 2
            was_held = e != NOWHERE and (e >> 2) != table
            kind = DiscrepancyKind.DROPPED if was_held and (onto_table or fell) else DiscrepancyKind.DISPLACED
            out.append(Discrepancy(kind, name, where(world, expected, i), where(world, observed, i)))
        if world.openable[i] and (expected.opened >> i & 1) != (observed.opened >> i & 1):
            want = "open" if expected.opened >> i & 1 else "closed"
            got = "open" if observed.opened >> i & 1 else "closed"
            out.append(Discrepancy(DiscrepancyKind.STATE_CHANGED, name, want, got))
    return tuple(out)


def check_consistency(world: World, expected: State, observed: SceneGraph) -> tuple[Discrepancy, ...]:
    """Compare the predicted state with an observed graph, which may lack objects (``missing``)."""
    names = set(observed.ids)
    missing = frozenset(i for i, n in enumerate(world.names) if n not in names and n != TABLE)
    if not missing:
        try:
            return state_discrepancies(world, expected, world.state_of(observed))
        except SceneGraphError:
            pass
    keep = [n for n in observed.ids if n in world.index]
    sub = observed.without_nodes([n for n in observed.ids if n not in world.index])
    present = World(sub)
    loc = list(expected.loc)
    opened = expected.opened
    for name in keep:
        i, j = world.index[name], present.index[name]
        c = present.initial.loc[j]
        if c >= 0:
            p = c >> 2
            pi = world.hand if p >= present.n else world.index[present.names[p]]
            loc[i] = pi * 4 + (c & 3)
        if world.openable[i]:
            bit = 1 << i
            opened = opened | bit if present.initial.opened >> j & 1 else opened & ~bit
    return state_discrepancies(world, expected, State(tuple(loc), opened), missing)


__all__ = ["Discrepancy", "DiscrepancyKind", "check_consistency", "state_discrepancies", "where"]
