"""Python hooks, registered by name, for what a declarative rule cannot say.

Three kinds: ``relation`` hooks derive static facts from the scene graph once
(e.g. which drawer is above which, from poses or part names); ``condition`` hooks
test a state under a binding; ``effect`` hooks edit the fact set of the next state.
A domain file names them; loading fails if a named hook is not registered.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any

from robosr.errors import RegistryError
from robosr.schema.graph import SceneGraph

if TYPE_CHECKING:
    from robosr.domains.world import DomainWorld, DState

RelationHook = Callable[[SceneGraph], Iterable[tuple[str, str]]]
ConditionHook = Callable[["DomainWorld", "DState", tuple[str, ...]], bool]
EffectHook = Callable[["DomainWorld", set[tuple[str, ...]], tuple[str, ...]], None]

KINDS = ("relation", "condition", "effect")


class HookRegistry:
    def __init__(self) -> None:
        self._hooks: dict[tuple[str, str], Any] = {}

    def add(self, kind: str, name: str, fn: Any) -> None:
        if kind not in KINDS:
            raise RegistryError(f"hook kind {kind!r}; expected one of {KINDS}")
        if (kind, name) in self._hooks:
            raise RegistryError(f"{kind} hook {name!r} is already registered")
        self._hooks[(kind, name)] = fn

    def register(self, kind: str, name: str) -> Callable[[Any], Any]:
        def deco(fn: Any) -> Any:
            self.add(kind, name, fn)
            return fn

        return deco

    def known(self, name: str, kind: str) -> bool:
        return (kind, name) in self._hooks

    def names(self, kind: str) -> list[str]:
        return sorted(n for k, n in self._hooks if k == kind)

    def get(self, kind: str, name: str) -> Any:
        try:
            return self._hooks[(kind, name)]
        except KeyError:
            raise RegistryError(f"no {kind} hook {name!r}; known: {self.names(kind)}") from None


HOOKS = HookRegistry()


@HOOKS.register("relation", "drawer_above")
def drawer_above(graph: SceneGraph) -> Iterable[tuple[str, str]]:
    """``(j, i)``: drawer ``j`` is above drawer ``i`` of the same cabinet (poses, else part names),
    exactly as robosr's built-in world model orders them (the drawer rule)."""
    from robosr.world.model import World

    w = World(graph)
    for i, above in enumerate(w.above):
        for j in above:
            yield (w.names[j], w.names[i])


@HOOKS.register("condition", "edge_text_contains")
def edge_text_contains(world: DomainWorld, state: DState, args: tuple[str, ...]) -> bool:
    """Whether ``args[0]`` occurs as a substring of some edge's text ``subject(relation)object``: the
    current location edges, and the scene's other edges except ``part_of``.

    GSR-bench's validator looks ``open``/``close`` names up this way, so ``open cube`` finds
    ``red_cube1(on)table`` and is refused as "does not have open/close state" rather than "not
    found".  A declarative condition cannot say it: conditions compare whole names, never their
    substrings against the rendered text of edges (the ``gsr`` domain's one such lookup)."""
    name = args[0]
    loc = world.domain.location_relations
    for f in state.facts:
        if f[0] in loc and name in f"{f[1]}({f[0]}){f[2]}":
            return True
    return any(name in f"{e.subject}({e.relation}){e.object}" for e in world.base.edges
               if e.relation != "part_of" and e.relation not in loc)


__all__ = ["HOOKS", "HookRegistry", "drawer_above", "edge_text_contains"]
