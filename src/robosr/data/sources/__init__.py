"""Data sources: registered config dataclasses whose ``build()`` gives a :class:`Source`.

Built-in: ``procedural`` (robosr world model + planner), ``virtualhome`` and ``behavior100``
(eai-eval formats), ``behavior1k`` (bddl activity definitions) and ``epic_kitchens`` (narration CSVs).
"""

from robosr.data.sources.base import SOURCES, Source, SourceConfig, UnitEpisodes, source_from_json

__all__ = ["SOURCES", "Source", "SourceConfig", "UnitEpisodes", "source_from_json"]
