"""Relation and category vocabularies.

Vocabularies are immutable values, not global registries: a project that needs
a new relation or object kind builds an extended vocabulary with
:meth:`RelationVocabulary.extend` / :meth:`CategoryVocabulary.extend` and passes
it to validation or the wire reader.  The defaults cover GSR-bench and the
RoBoSR representation.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from enum import StrEnum

from robosr.errors import RegistryError

COLOURS: tuple[str, ...] = ("red", "yellow", "blue", "green", "white")
"""GSR-bench colours, in ``colorIndex`` order (0 red ... 4 white)."""

TABLE = "table"
HAND = "hand"
"""Pseudo-node used by the simulator for ``X(in)hand`` while an object is carried."""


class RelationKind(StrEnum):
    LOCATION = "location"  # on / in / out / in-hand: at most one per object
    SPATIAL = "spatial"  # adjacent, tilted_against, partially_occluded
    STRUCTURAL = "structural"  # part_of


@dataclass(frozen=True, slots=True)
class RelationSpec:
    """What a relation means for validation and the world model."""

    name: str
    kind: RelationKind
    containment: bool = False  # subject is inside object (needs a container)
    symmetric: bool = False
    description: str = ""


_DEFAULT_RELATIONS = (
    RelationSpec("on", RelationKind.LOCATION, description="subject rests on top of object"),
    RelationSpec("in", RelationKind.LOCATION, containment=True, description="subject is inside object"),
    RelationSpec("out", RelationKind.LOCATION, description="subject fell off / is unsupported (run time)"),
    RelationSpec("adjacent", RelationKind.SPATIAL, symmetric=True, description="subject is next to object"),
    RelationSpec("tilted_against", RelationKind.SPATIAL, description="subject leans on object"),
    RelationSpec(
        "partially_occluded", RelationKind.SPATIAL, description="subject is partly hidden behind object"
    ),
    RelationSpec("part_of", RelationKind.STRUCTURAL, description="subject is an articulated part of object"),
)


@dataclass(frozen=True, slots=True)
class RelationVocabulary:
    specs: tuple[RelationSpec, ...] = _DEFAULT_RELATIONS
    _by_name: Mapping[str, RelationSpec] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        by_name: dict[str, RelationSpec] = {}
        for spec in self.specs:
            if spec.name in by_name:
                raise RegistryError(f"relation {spec.name!r} is defined twice")
            if not re.fullmatch(r"[a-z][a-z0-9_]*", spec.name):
                raise RegistryError(f"relation name {spec.name!r} must match [a-z][a-z0-9_]*")
            by_name[spec.name] = spec
        object.__setattr__(self, "_by_name", by_name)

    def __contains__(self, name: object) -> bool:
        return name in self._by_name

    def get(self, name: str) -> RelationSpec | None:
        return self._by_name.get(name)

    def names(self) -> tuple[str, ...]:
        return tuple(self._by_name)

    def extend(self, *specs: RelationSpec) -> RelationVocabulary:
        """A new vocabulary with ``specs`` added (duplicates are rejected)."""
        return RelationVocabulary(self.specs + tuple(specs))


DEFAULT_RELATIONS = RelationVocabulary()


@dataclass(frozen=True, slots=True)
class Keypoint:
    """A named functional point in the object's frame, e.g. a mug's handle."""

    name: str
    position: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class Affordances:
    """What an object can do; drives validation and the world model."""

    container: bool = False  # things can be ``in`` it
    support: bool = True  # things can be ``on`` it
    openable: bool = False  # has an open/closed state
    movable: bool = True
    capacity: int | None = None  # max objects ``in`` it before overflow
    keypoints: tuple[Keypoint, ...] = ()


_CATEGORY_AFFORDANCES: dict[str, Affordances] = {
    "table": Affordances(support=True, movable=False),
    "box": Affordances(container=True, capacity=7),
    "lid_box": Affordances(container=True, openable=True, capacity=7),
    "drawer": Affordances(container=True, openable=True, movable=False, support=False, capacity=8),
    "cabinet": Affordances(movable=False),
    "cube": Affordances(support=False),
    "mug": Affordances(support=False),
    "bowl": Affordances(container=True, capacity=1),
    "plate": Affordances(container=True, capacity=1),
    "item": Affordances(),
}

# LIBERO / HOPE / turbosquid assets that GSR-bench uses, by asset id -> category.
_ASSET_CATEGORIES: dict[str, str] = {
    "porcelain_mug": "mug",
    "white_yellow_mug": "mug",
    "red_coffee_mug": "mug",
    "plate": "plate",
    "red_bowl": "bowl",
    "akita_black_bowl": "bowl",
    "white_bowl": "bowl",
    "short_cabinet": "cabinet",
    "yellow_book": "book",
    "black_book": "book",
}

_ASSET_COLOURS: dict[str, tuple[str, ...]] = {
    "porcelain_mug": ("white",),
    "white_yellow_mug": ("white", "yellow"),
    "red_coffee_mug": ("red",),
    "red_bowl": ("red",),
    "yellow_book": ("yellow",),
    "black_book": ("black",),
    "white_bowl": ("white",),
}

_GSR_NAME = re.compile(r"^(?P<colour>[a-z]+)_(?P<kind>cube|mug)(?P<k>\d+)$")
_GSR_BOX = re.compile(r"^(?P<colour>[a-z]+)_(?P<kind>box|lid_box)$")


@dataclass(frozen=True, slots=True)
class NameInfo:
    """What a GSR-bench node name says about the object."""

    category: str
    colours: tuple[str, ...] = ()
    family: str = ""  # e.g. ``red_cube`` for red_cube3; the asset id for assets


@dataclass(frozen=True, slots=True)
class CategoryVocabulary:
    """Category -> default affordances, and GSR name -> category inference."""

    affordances: Mapping[str, Affordances] = field(default_factory=lambda: dict(_CATEGORY_AFFORDANCES))
    assets: Mapping[str, str] = field(default_factory=lambda: dict(_ASSET_CATEGORIES))

    def defaults(self, category: str) -> Affordances:
        return self.affordances.get(category, self.affordances.get("item", Affordances()))

    def known(self, category: str) -> bool:
        return category in self.affordances

    def extend(
        self, affordances: Mapping[str, Affordances] | None = None, assets: Mapping[str, str] | None = None
    ) -> CategoryVocabulary:
        aff = dict(self.affordances)
        for name, value in (affordances or {}).items():
            if name in aff:
                raise RegistryError(f"category {name!r} already exists; known: {sorted(aff)}")
            aff[name] = value
        ast = dict(self.assets)
        for name, cat in (assets or {}).items():
            if name in ast:
                raise RegistryError(f"asset {name!r} already mapped to {ast[name]!r}")
            ast[name] = cat
        return replace(self, affordances=aff, assets=ast)

    def infer(self, name: str) -> NameInfo:
        """Infer category, colours and family from a GSR-bench node name."""
        if name == TABLE:
            return NameInfo("table", (), TABLE)
        if "/" in name:
            part = name.rsplit("/", 1)[1]
            return NameInfo("drawer" if part.startswith("drawer") else part.split("_")[0], (), part)
        m = _GSR_NAME.match(name)
        if m and m["colour"] in COLOURS:
            return NameInfo(m["kind"], (m["colour"],), f"{m['colour']}_{m['kind']}")
        m = _GSR_BOX.match(name)
        if m and m["colour"] in COLOURS:
            return NameInfo(m["kind"], (m["colour"],), name)
        if name in self.assets:
            return NameInfo(self.assets[name], _ASSET_COLOURS.get(name, ()), name)
        tokens = name.split("_")
        colours = tuple(t for t in tokens if t in COLOURS or t == "black")
        last = tokens[-1].rstrip("0123456789")
        category = last if last in self.affordances and last not in ("table",) else "item"
        return NameInfo(category, colours, name)


DEFAULT_CATEGORIES = CategoryVocabulary()


def words(names: Iterable[str]) -> str:
    """``'a', 'b' and 'c'`` for messages."""
    items = [repr(n) for n in names]
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + " and " + items[-1]
