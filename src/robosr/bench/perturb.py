"""Seeded environment perturbations for ``perturb`` mode.

Between agent turns the environment may displace something, so an agent that
trusts its own plan instead of the observed graph falls behind.  Every
perturbation is a *legal world-model transition* (it passes the same
FORMAT.md §3 rules as an agent command, and capacity overflows are excluded),
so the perturbed state is always a valid GSR state: nothing goes into a closed
or covered container, cubes and mugs are never targets, boxes never go into
containers, drawers respect the drawer rule and capacities hold.  A
displacement is blind to the goal: it may undo progress or, rarely, make some;
episodes are scored on the final state either way.

The draw is a pure function of ``(seed, task_id, turn)`` (a BLAKE2 hash decides
whether the environment acts, a string-seeded :class:`random.Random` what it
does; both are stable across processes and Python runs), so a run is
reproducible whatever the worker count or episode order.
"""

from __future__ import annotations

import hashlib
import random

from robosr.bench.records import Perturbation, PerturbKind
from robosr.world.model import CLOSE_V, IN, MOVE, ON, Action, State, World

DEFAULT_PROBABILITY = 0.3


def _key(seed: int, task_id: str, turn: int) -> str:
    return f"robosr.perturb:{seed}:{task_id}:{turn}"


def _hash(seed: int, task_id: str, turn: int) -> bytes:
    return hashlib.blake2b(_key(seed, task_id, turn).encode(), digest_size=16).digest()


def happens(seed: int, task_id: str, turn: int, probability: float) -> bool:
    """The seeded coin: the first 64 bits of a BLAKE2 hash of the key, mapped to [0, 1)."""
    return int.from_bytes(_hash(seed, task_id, turn)[:8], "big") / 2.0**64 < probability


def perturbation_rng(seed: int, task_id: str, turn: int) -> random.Random:
    """The generator for the choice of displacement (seeded by the hash's other 64 bits)."""
    return random.Random(int.from_bytes(_hash(seed, task_id, turn)[8:], "big"))


def candidates(world: World, state: State, kind: PerturbKind) -> list[tuple[Action, State]]:
    """Every legal displacement of ``kind`` in ``state``, in a deterministic order."""
    out: list[tuple[Action, State]] = []
    loc = state.loc
    if kind is PerturbKind.CLOSE:
        for z in range(world.n):
            if world.closable_target[z] and world.openable[z] and world.is_open(state, z):
                res = world.toggle(state, z, False)
                if res.ok:
                    out.append((Action(CLOSE_V, z), res.state))
        return out
    table = world.table
    if kind is PerturbKind.DROP_TO_TABLE:
        if table < 0:
            return out
        on_table = table * 4 + ON
        for x in range(world.n):
            if world.movable[x] and 0 <= loc[x] < world.n * 4 and loc[x] != on_table:
                res = world.move(state, x, table, ON)
                if res.ok and res.note is None and res.state != state:
                    out.append((Action(MOVE, x, table, ON), res.state))
        return out
    for x, c in _container_pairs(world, state):
        res = world.move(state, x, c, IN)
        if res.ok and res.note is None and res.state != state:
            out.append((Action(MOVE, x, c, IN), res.state))
    return out


def _container_pairs(world: World, state: State) -> list[tuple[int, int]]:
    """(object, container) pairs worth checking: a cheap pre-filter; world.move has the final word."""
    loc = state.loc
    receiving = [c for c in world.container_ids
                 if not (world.closable_target[c] and not world.is_open(state, c))
                 and world.on_top(state, c) < 0 and not (world.is_drawer[c] and world.drawer_blocker(state, c) >= 0)]
    pairs: list[tuple[int, int]] = []
    if not receiving:
        return pairs
    for x in range(world.n):
        if not world.movable[x] or world.is_container[x] or not 0 <= loc[x] < world.n * 4:
            continue  # fixed, a box (boxes only ever go to the table), nowhere, or in the hand
        parent = loc[x] >> 2
        pairs.extend((x, c) for c in receiving if c not in (parent, x))
    return pairs


_TRIES = 8


def _draw(world: World, state: State, kind: PerturbKind, rng: random.Random) -> tuple[Action, State] | None:
    """A uniform draw among :func:`candidates` of ``kind``.  Moves into containers are drawn by rejection
    sampling over the pre-filtered pairs (uniform over the legal ones, without checking every pair),
    falling back to the full enumeration after a few misses."""
    if kind is PerturbKind.MOVE_TO_CONTAINER:
        pairs = _container_pairs(world, state)
        if not pairs:
            return None
        for _ in range(_TRIES):
            x, c = pairs[rng.randrange(len(pairs))]
            res = world.move(state, x, c, IN)
            if res.ok and res.note is None and res.state != state:
                return Action(MOVE, x, c, IN), res.state
    options = candidates(world, state, kind)
    return options[rng.randrange(len(options))] if options else None


def perturb(
    world: World, state: State, *, seed: int, task_id: str, turn: int, probability: float = DEFAULT_PROBABILITY
) -> tuple[State, Perturbation] | None:
    """With ``probability``, one displacement: a kind uniformly among the kinds possible in ``state``
    (the first possible kind of a uniformly shuffled order), then a displacement of that kind
    uniformly; ``None`` when nothing happens (or nothing is possible)."""
    if not happens(seed, task_id, turn, probability):
        return None
    rng = perturbation_rng(seed, task_id, turn)
    kinds = list(PerturbKind)
    rng.shuffle(kinds)
    for kind in kinds:
        hit = _draw(world, state, kind, rng)
        if hit is not None:
            action, new_state = hit
            return new_state, Perturbation(kind, world.text(action))
    return None
