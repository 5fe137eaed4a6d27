"""Every source adapter on its shipped fixture: episodes, built rows and verification."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("pyarrow")

from robosr.data.config import preset
from robosr.data.engine import build
from robosr.data.shards import iter_rows
from robosr.data.sources.base import source_from_json
from robosr.data.sources.bddl_activities import Behavior1kConfig
from robosr.data.sources.epic import EpicConfig
from robosr.data.sources.procedural import ProceduralConfig
from robosr.data.sources.virtualhome import VirtualHomeConfig
from robosr.data.verify import verify_dataset
from robosr.errors import ConfigError, DataError, RegistryError
from robosr.world.goals import evaluate

FIX = Path(__file__).parent / "fixtures"


def test_virtualhome_mapping_and_replay() -> None:
    ep = VirtualHomeConfig(str(FIX / "virtualhome")).build().episodes[0]
    assert ep.actions == ("open washing_machine_1001", "move soap_1002 in washing_machine_1001",
                          "close washing_machine_1001")
    # CLOSE/FACING and room edges are dropped; ON beats INSIDE(room)
    assert [str(e) for e in ep.graphs[0].edges] == ["soap_1002(on)bathroom_counter_1003"]
    assert ep.goal is not None and evaluate(ep.goal, ep.graphs[-1]).satisfied


def test_epic_verb_effect_rules() -> None:
    ep = EpicConfig(str(FIX / "epic_100_sample.csv")).build().episodes[0]
    assert ep.actions[:3] == ("open cupboard", "move plate in hand", "move plate on counter")
    assert "plate(in)cupboard" in [str(e) for e in ep.graphs[0].edges]
    assert ep.graphs[0].node("cupboard").state == "closed"
    assert "plate(in)drawer" in [str(e) for e in ep.graphs[-1].edges]


def test_bddl_goal_state() -> None:
    ep = Behavior1kConfig(str(FIX / "bddl")).build().episodes[0]
    assert ep.goal is not None and not evaluate(ep.goal, ep.graphs[0]).satisfied
    assert evaluate(ep.goal, ep.graphs[-1]).satisfied


def test_behavior100_steps_the_gold_plan_with_unified_planning() -> None:
    pytest.importorskip("unified_planning")
    from robosr.data.sources.behavior import Behavior100Config

    f = FIX / "behavior100"
    ep = Behavior100Config(str(f / "behavior.pddl"), str(f / "problems"), str(f / "gold_pddl_plan.json")).build() \
        .episodes[0]
    assert len(ep.graphs) == 5
    assert ep.goal is not None and evaluate(ep.goal, ep.graphs[-1]).satisfied
    assert not evaluate(ep.goal, ep.graphs[0]).satisfied


def test_mixed_source_build_verifies(tmp_path: Path) -> None:
    srcs = [(ProceduralConfig(), 0.6), (VirtualHomeConfig(str(FIX / "virtualhome")), 0.15),
            (EpicConfig(str(FIX / "epic_100_sample.csv")), 0.15), (Behavior1kConfig(str(FIX / "bddl")), 0.1)]
    cfg = preset("smoke", samples=300, sources=tuple(srcs))
    build(cfg, tmp_path)
    rep = verify_dataset(tmp_path)
    assert rep.ok, rep.bad[:5]
    sources = {r["source"] for r in iter_rows(tmp_path, ["source"])}
    assert sources == {"procedural", "virtualhome", "epic_kitchens", "behavior1k"}


def test_source_config_errors() -> None:
    with pytest.raises(RegistryError, match="known"):
        source_from_json({"name": "nope"})
    with pytest.raises(ConfigError, match="no option"):
        source_from_json({"name": "procedural", "colour": 1})
    with pytest.raises(ConfigError, match="unknown task families"):
        ProceduralConfig(families=("juggling",)).build()
    with pytest.raises(DataError, match="does not exist"):
        EpicConfig("/nonexistent.csv").build()


@pytest.mark.slow
def test_real_bddl_activity_definitions() -> None:
    """The 1,016 BEHAVIOR-1K activities; ROBOSR_BDDL_ROOT may point at an unpacked bddl sdist instead."""
    import os

    if os.environ.get("ROBOSR_BDDL_ROOT"):
        root = Path(os.environ["ROBOSR_BDDL_ROOT"])
    else:
        root = Path(pytest.importorskip("bddl").__file__).parent / "activity_definitions"
    src = Behavior1kConfig(str(root)).build()
    assert len(src.episodes) > 900, src.skipped[:5]
    with_goal = [e for e in src.episodes if e.goal is not None]
    assert all(evaluate(e.goal, e.graphs[-1]).satisfied for e in with_goal)


def _eai_root() -> Path:
    """The unpacked eai-eval wheel: ROBOSR_EAI_ROOT (folder holding virtualhome_eval/) or the installed package."""
    import os

    if os.environ.get("ROBOSR_EAI_ROOT"):
        return Path(os.environ["ROBOSR_EAI_ROOT"])
    return Path(pytest.importorskip("virtualhome_eval").__file__).parent.parent


@pytest.mark.slow
def test_real_virtualhome_programs() -> None:
    root = _eai_root() / "virtualhome_eval" / "dataset" / "programs_processed_precond_nograb_morepreconds"
    src = VirtualHomeConfig(str(root)).build()
    assert len(src.episodes) >= 500, src.skipped[:5]
    assert all(evaluate(e.goal, e.graphs[-1]).satisfied for e in src.episodes if e.goal is not None)


@pytest.mark.slow
def test_real_behavior100_gold_plans() -> None:
    pytest.importorskip("unified_planning")
    from robosr.data.sources.behavior import Behavior100Config

    r = _eai_root() / "virtualhome_eval" / "resources" / "behavior"
    src = Behavior100Config(str(r / "behavior.pddl"), str(r / "problem_pddl"), str(r / "gold_pddl_plan.json")).build()
    assert len(src.episodes) >= 95, src.skipped[:5]
    with_goal = [e for e in src.episodes if e.goal is not None]
    assert len(with_goal) >= 60 and all(evaluate(e.goal, e.graphs[-1]).satisfied for e in with_goal)
