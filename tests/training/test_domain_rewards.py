"""The GRPO rewards on real declarative-domain samples: a household build through the data engine, shaped
into GRPO prompts as the tiny recipe trains on them, scored under the domain each row names."""

from __future__ import annotations

import dataclasses
import json
from functools import cache
from pathlib import Path
from typing import Any

import pytest

from robosr.training.rewards import CompletionKind, paper_rewards

RECIPES = Path(__file__).resolve().parents[2] / "src" / "robosr" / "training" / "configs"


@cache
def _rows(tmp: str) -> list[dict[str, Any]]:
    pytest.importorskip("pyarrow")
    pytest.importorskip("datasets")
    from robosr.data.engine import build
    from robosr.data.sources.domain import domain_build_config
    from robosr.training.config import load_recipe
    from robosr.training.data import GRPO_COLUMNS, load_rows, to_grpo_prompts
    from robosr.training.grpo import reward_functions

    build(domain_build_config("household", samples=160, seed=1), tmp)
    recipe = load_recipe(RECIPES / "tiny_grpo.yaml")
    recipe = dataclasses.replace(recipe, data=dataclasses.replace(recipe.data, train=tmp))
    raw = load_rows(tmp, recipe.data, GRPO_COLUMNS)
    prompts = to_grpo_prompts(raw)  # exactly the columns trl hands the reward functions
    funcs, weights = reward_functions(recipe)
    refs = {r["sample_id"]: r["reference"] for r in raw}
    out = []
    for row, sid in zip(prompts, [r["sample_id"] for r in raw if r["task_type"] == "next_action"]):
        out.append({**row, "reference": refs[sid], "funcs": funcs, "weights": weights})
    return out


@pytest.fixture(scope="module")
def rows(tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, Any]]:
    return _rows(str(tmp_path_factory.mktemp("household")))


def _score(rows: list[dict[str, Any]], completion: Any) -> dict[str, list[float]]:
    funcs = rows[0]["funcs"]
    cols = {k: [r[k] for r in rows] for k in ("scene_graph", "goal", "valid_objects")}
    comps = [completion(r) for r in rows]
    return {f.__name__: f(None, comps, **cols) for f in funcs}


def test_reference_answers_score_as_the_domain_says(rows: list[dict[str, Any]]) -> None:
    assert rows and all(json.loads(r["goal"])["domain"] == "household" for r in rows)
    s = _score(rows, lambda r: r["reference"])
    for i, r in enumerate(rows):
        end = r["reference"] == "Action: END"
        assert s["r_step"][i] == (1.0 if end else 0.0) and s["r_termination"][i] == (1.0 if end else 0.0)
        assert s["r_grounding"][i] == (0.0 if end else 1.0) and s["r_format"][i] == 1.0
    # the optimal step raises the goal's progress at least sometimes (opening a lid first does not)
    assert 0 < sum(s["r_progress"]) < len(rows)


def test_wrong_completions_are_penalised_under_the_domain(rows: list[dict[str, Any]]) -> None:
    steps = [r for r in rows if r["reference"] != "Action: END"]
    early = _score(steps, lambda r: "Action: END")
    assert set(early["r_termination"]) == {-1.0}
    ghost = _score(steps, lambda r: "Action: pour teapot into ghost_cup")  # parses in household, names nothing real
    assert set(ghost["r_grounding"]) == {0.0} and set(ghost["r_progress"]) == {0.0}
    two = _score(steps, lambda r: r["reference"] + "\nAction: open lid_box")
    assert set(two["r_step"]) == {-1.0}
    other = _score(steps, lambda r: "Action: pick up the carafe")  # no command form of household
    assert max(other["r_format"]) <= 0.75 and set(other["r_grounding"]) == {0.0}


def test_domain_completions_parse_with_the_domain(rows: list[dict[str, Any]]) -> None:
    from robosr.training.rewards import _scene

    r = next(r for r in rows if "coffee_machine" in r["scene_graph"])
    scene = _scene(r["scene_graph"], r["goal"])
    parsed = scene.parse("Reasoning: fill it\nAction: press coffee_machine/button")
    assert parsed.kind is CompletionKind.COMMAND and parsed.objects == ("coffee_machine/button",)
    assert scene.parse("Action: pick up the carafe").kind is CompletionKind.UNPARSEABLE  # no household form
    funcs, weights = paper_rewards(lambda_progress=0.5)
    assert len(funcs) == len(weights) == 4
