"""LoRA SFT and GRPO with world-model rewards (the training extra: torch, transformers, peft, trl).

Modules, lightest first: :mod:`~robosr.training.config` (strict YAML recipes and batch math) and
:mod:`~robosr.training.rewards` (pure Python) import no ML library;
:mod:`~robosr.training.data`, :mod:`~robosr.training.models`, :mod:`~robosr.training.sft`,
:mod:`~robosr.training.grpo` and :mod:`~robosr.training.demo` import torch/transformers/trl inside
their functions only, so ``import robosr.training`` stays cheap.
"""

from robosr.training.config import BatchPlan, Recipe, Stage, batch_plan, bundled_recipe, load_recipe

__all__ = ["BatchPlan", "Recipe", "Stage", "batch_plan", "bundled_recipe", "load_recipe"]
