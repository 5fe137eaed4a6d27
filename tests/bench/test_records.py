"""Episode records: lossless, strict, versioned JSON."""

from __future__ import annotations

import json

import pytest

from robosr.agents.base import build_agent
from robosr.bench.records import EPISODE_VERSION, episode_from_json, episode_to_json
from robosr.bench.runner import run_episode
from robosr.errors import SchemaError, UnknownKeyError, VersionError
from robosr.tasks.gsr.configs import load_gsr_tasks, sample_configs_path
from tests.bench.tiny import Scripted, tiny_task


def _records():  # type: ignore[no-untyped-def]
    tasks = load_gsr_tasks(sample_configs_path())
    planner = build_agent("planner")
    out = [run_episode(t, planner, mode="perturb", seed=5, perturb_probability=0.5) for t in tasks]
    out.append(run_episode(tiny_task(), Scripted(["Action: move red_cube1 in red_cube2"])))
    out.append(run_episode(tiny_task(), Scripted(["nonsense", "END"]), mode="feedback"))
    return out


def test_round_trip_through_json_text_is_exact() -> None:
    records = _records()
    assert any(r.perturbations for r in records)
    for r in records:
        doc = json.loads(json.dumps(episode_to_json(r)))
        assert episode_from_json(doc) == r


def test_unknown_keys_wrong_types_and_versions_are_rejected() -> None:
    doc = episode_to_json(_records()[-2])
    with pytest.raises(UnknownKeyError, match="bogus"):
        episode_from_json({**doc, "bogus": 1})
    with pytest.raises(VersionError):
        episode_from_json({**doc, "version": EPISODE_VERSION + 1})
    with pytest.raises(SchemaError, match="format"):
        episode_from_json({**doc, "format": "robosr.task"})
    with pytest.raises(SchemaError, match=r"\$\.official_success"):
        episode_from_json({**doc, "official_success": 1})
    with pytest.raises(SchemaError, match=r"\$\.seed"):
        episode_from_json({**doc, "seed": True})
    with pytest.raises(SchemaError, match=r"steps\[0\]\.status"):
        episode_from_json({**doc, "steps": [{**doc["steps"][0], "status": "exploded"}]})
    with pytest.raises(SchemaError, match=r"steps\[0\]\.reason"):
        episode_from_json({**doc, "steps": [{**doc["steps"][0], "reason": "bad_luck"}]})
    with pytest.raises(SchemaError, match="moved"):
        episode_from_json({**doc, "moved": [["a", "in"]]})


def test_domain_reasons_are_typed_and_read_back() -> None:
    from dataclasses import replace

    from robosr.bench.env import DomainReason
    from robosr.bench.records import StepStatus
    from robosr.world.model import Reason

    base = _records()[-2]
    refused = next(s for s in base.steps if s.status is StepStatus.REFUSED)
    steps = (replace(refused, reason=DomainReason("handle_not_grasped")),
             replace(refused, index=refused.index + 1, reason=DomainReason("unknown_target")))
    r = replace(base, profile="domain:household", steps=steps)
    doc = json.loads(json.dumps(episode_to_json(r)))
    assert doc["version"] == EPISODE_VERSION == 3 and doc["steps"][0]["reason"] == "handle_not_grasped"
    back = episode_from_json(doc)
    assert back == r and isinstance(back.steps[0].reason, DomainReason)
    assert not back.steps[0].reason.hallucination and back.steps[1].reason.hallucination  # type: ignore[union-attr]
    assert DomainReason("not_movable").common_sense and not DomainReason("handle_not_grasped").common_sense
    with pytest.raises(SchemaError, match=r"steps\[0\]\.reason"):
        episode_from_json({**doc, "steps": [{**doc["steps"][0], "reason": "Not A Code"}]})
    # the built-in profiles keep the strict Reason enum: a domain code is not one of them
    with pytest.raises(SchemaError, match=r"steps\[0\]\.reason"):
        episode_from_json({**doc, "profile": "gsr"})
    # v2 files (gsr/robosr reasons) still read, as the same record
    old = episode_to_json(base)
    v2 = episode_from_json({**old, "version": 2})
    assert v2 == base and any(isinstance(s.reason, Reason) for s in v2.steps)
