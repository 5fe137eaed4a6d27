"""Domain task files: a scene, an instruction and a goal (versioned YAML/JSON, schema-checked).

``scene`` is either ``objects`` + ``relations`` (affordance defaults come from the
domain's ``categories``, then robosr's category vocabulary, then the object's own
``affordances``) or a GSR-bench ``wire`` scene (``nodes``/``edges`` strings).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

from robosr.domains.goals import DGoal, ground_goal
from robosr.domains.load import read_document
from robosr.domains.spec import Domain
from robosr.domains.validate import check_document
from robosr.domains.world import DomainWorld
from robosr.errors import DomainError, GoalError, SceneGraphError
from robosr.schema.graph import Edge, Node, SceneGraph, make_attributes
from robosr.schema.vocab import DEFAULT_CATEGORIES, HAND, Affordances

TASK_FORMAT = "robosr.domain_task"
_AFF = tuple(f.name for f in fields(Affordances) if f.name != "keypoints")


@dataclass(frozen=True, slots=True)
class DomainTask:
    id: str
    instruction: str
    graph: SceneGraph
    goal_doc: Any
    optimal: int | None = None
    source: str = "<task>"

    def world(self, domain: Domain) -> DomainWorld:
        return DomainWorld(domain, self.graph)

    def goal(self, world: DomainWorld) -> DGoal:
        try:
            return ground_goal(self.goal_doc, world, f"{self.source}: $.goal")
        except GoalError as exc:
            raise DomainError(str(exc)) from None


def _node(obj: dict[str, Any], domain: Domain) -> Node:
    cat = obj["category"]
    decl = domain.categories.get(cat)
    base = DEFAULT_CATEGORIES.defaults(cat) if DEFAULT_CATEGORIES.known(cat) else Affordances()
    values = dict(decl.values) if decl is not None else {}
    affords = list(values.pop("affords", ()))
    aff = replace(base, **{k: v for k, v in values.items() if k in _AFF})
    aff = replace(aff, **{k: v for k, v in (obj.get("affordances") or {}).items()})
    affords += [a for a in obj.get("affords", ()) if a not in affords]
    attrs = dict(obj.get("attributes") or {})
    if "colour" in obj:
        attrs["colour"] = obj["colour"]
    if affords:
        attrs["affords"] = "+".join(affords)
    if obj.get("flags"):
        attrs["flags"] = "+".join(sorted(obj["flags"]))
    state = obj.get("state")
    if state is None and aff.openable:
        state = "closed"
    return Node(obj["id"], cat, make_attributes(attrs), state, aff)


def scene_from_document(scene: dict[str, Any], domain: Domain, source: str) -> SceneGraph:
    if "wire" in scene:
        if "objects" in scene or "relations" in scene:
            raise DomainError(f"{source}: $.scene: give either 'wire' or 'objects'/'relations', not both")
        from robosr.schema.wire import from_wire

        try:
            return from_wire(scene["wire"]["nodes"], scene["wire"]["edges"])
        except SceneGraphError as exc:
            raise DomainError(f"{source}: $.scene.wire: {exc}") from None
    if "objects" not in scene:
        raise DomainError(f"{source}: $.scene: missing required key 'objects' (or 'wire')")
    nodes = tuple(_node(o, domain) for o in scene["objects"])
    ids = [n.id for n in nodes]
    if len(set(ids)) != len(ids):
        raise DomainError(f"{source}: $.scene.objects: duplicate ids {sorted({i for i in ids if ids.count(i) > 1})}")
    edges = []
    for i, (a, rel, b) in enumerate(scene.get("relations", ())):
        for end in (a, b):
            if end not in ids and end != HAND:
                raise DomainError(f"{source}: $.scene.relations[{i}]: {end!r} is not an object of the scene")
        if rel not in domain.relations and rel != "after":
            raise DomainError(f"{source}: $.scene.relations[{i}]: {rel!r} is not a relation of domain "
                              f"{domain.name!r} (declared: {sorted(domain.relations)})")
        edges.append(Edge(a, rel, b))
    return SceneGraph(nodes, tuple(edges))


def task_from_document(doc: Any, domain: Domain, source: str) -> DomainTask:
    check_document(doc, "task", source)
    graph = scene_from_document(doc["scene"], domain, source)
    task = DomainTask(doc["id"], doc.get("instruction", ""), graph, doc["goal"], doc.get("optimal"), source)
    task.goal(task.world(domain))  # ground once now, so a bad goal fails at load time
    return task


def load_task(path: str | Path, domain: Domain) -> DomainTask:
    return task_from_document(read_document(path), domain, str(path))


def load_tasks(path: str | Path, domain: Domain) -> list[DomainTask]:
    """One task file, or every ``*.yaml``/``*.yml``/``*.json`` file of a folder (sorted by name)."""
    p = Path(path)
    if p.is_dir():
        files = sorted(f for f in p.iterdir() if f.suffix in (".yaml", ".yml", ".json"))
        if not files:
            raise DomainError(f"{p}: no task files (*.yaml, *.yml, *.json)")
        return [load_task(f, domain) for f in files]
    return [load_task(p, domain)]


__all__ = ["DomainTask", "load_task", "load_tasks", "scene_from_document", "task_from_document"]
