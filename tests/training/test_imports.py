"""The training package and the model agent import no ML library until a function needs it."""

from __future__ import annotations

import subprocess
import sys

from robosr.cli.main import main


def test_training_modules_import_no_heavy_libraries() -> None:
    code = ("import sys, robosr.training, robosr.training.rewards, robosr.training.data, robosr.training.sft, "
            "robosr.training.grpo, robosr.training.demo, robosr.training.evaluate, robosr.agents.model, "
            "robosr.cli.train\n"
            "print(sorted(m for m in ('torch', 'transformers', 'trl', 'peft', 'datasets', 'pyarrow') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_recipes_command_lists_the_bundled_recipes(capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["train", "recipes"]) == 0
    names = [line.split("\t")[0] for line in capsys.readouterr().out.splitlines()]
    assert {"qwen3_8b_sft", "qwen3_8b_grpo", "smollm2_135m_sft", "smollm2_135m_grpo"} <= set(names)


def test_unknown_recipe_and_bad_demo_base_are_errors(capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["train", "sft", "--config", "no_such_recipe", "--dry-run"]) == 2
    assert "no bundled recipe 'no_such_recipe'" in capsys.readouterr().err
    assert main(["train", "demo", "--out", "/nonexistent/x", "--base", "gpt5"]) == 2
    assert "--base" in capsys.readouterr().err
