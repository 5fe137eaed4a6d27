"""One fixed colour per failure category, episode class and step status, for plots and the viewer.

Colours are keyed by name, never by order of appearance, so two runs' plots
and pages agree; a name this table does not know (a newer record version) gets
a stable colour from :func:`colour` instead of shifting the others.
"""

from __future__ import annotations

FAILURE_COLOURS: dict[str, str] = {
    "hallucination": "#d62728",
    "planning": "#ff7f0e",
    "common_sense": "#9467bd",
    "goal_understanding": "#1f77b4",
    "format": "#8c564b",
    "agent_error": "#7f7f7f",
    "budget": "#bcbd22",
}

CLASS_COLOURS: dict[str, str] = {
    "true_success": "#2ca02c",
    "false_positive": "#17becf",
    "goal_error": "#e377c2",
    "planning_error": "#d95f02",
}

STATUS_COLOURS: dict[str, str] = {
    "executed": "#2ca02c",
    "refused": "#d62728",
    "repetition": "#ff7f0e",
    "repeated": "#ff7f0e",
    "unparseable": "#8c564b",
    "no_effect": "#bcbd22",
    "timeout": "#9467bd",
    "end": "#1f77b4",
    "error": "#7f7f7f",
}

FAILURE_TITLES: dict[str, str] = {
    "hallucination": "Hallucination",
    "planning": "Planning",
    "common_sense": "Common sense",
    "goal_understanding": "Goal understanding",
    "format": "Format",
    "agent_error": "Agent error",
    "budget": "Step budget",
}

_SPARE = ("#393b79", "#637939", "#8c6d31", "#843c39", "#7b4173", "#3182bd", "#31a354", "#756bb1")


def colour(name: str) -> str:
    """The fixed colour of a failure category, class or step status (a stable spare for unknown names)."""
    for table in (FAILURE_COLOURS, CLASS_COLOURS, STATUS_COLOURS):
        if name in table:
            return table[name]
    return _SPARE[sum(name.encode()) % len(_SPARE)]


def palette_json() -> dict[str, dict[str, str]]:
    """Everything the viewer needs, as one JSON-able document."""
    return {"failure": dict(FAILURE_COLOURS), "class": dict(CLASS_COLOURS), "status": dict(STATUS_COLOURS),
            "failure_title": dict(FAILURE_TITLES), "spare": {str(i): c for i, c in enumerate(_SPARE)}}
