"""Stage 2: GRPO from the SFT adapter with world-model rewards (trl's ``GRPOTrainer``).

The rewards (:mod:`robosr.training.rewards`) read the data engine's metadata
columns; trl forwards them to the reward functions and weights them with
``reward_weights`` = (λ1, λ2, λ3[, λ4]).  GRPO's per-device batch counts
*completions*: ``global_batch_size`` / ``num_generations`` prompts per optimiser step.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robosr.errors import ConfigError
from robosr.training.config import Recipe, Stage
from robosr.training.curves import write_curves, write_reward_curve
from robosr.training.rewards import paper_rewards
from robosr.training.run import (
    RunKind,
    Timer,
    TrainReport,
    check_model_source,
    common_args,
    dry_run_cpu,
    logged,
    parquet_columns,
    plan_for,
    quiet_libraries,
    require_loggers,
    resume_arg,
    write_run_files,
)

if TYPE_CHECKING:
    from trl import GRPOConfig


def reward_functions(recipe: Recipe) -> tuple[list[Any], list[float]]:
    rw = recipe.reward
    return paper_rewards(lambda_step=rw.lambda_step, lambda_grounding=rw.lambda_grounding,
                         lambda_termination=rw.lambda_termination, lambda_progress=rw.lambda_progress,
                         alpha=rw.alpha, beta=rw.beta, lambda_format=rw.lambda_format)


def grpo_config(recipe: Recipe, *, world_size: int | None = None, use_cpu: bool | None = None) -> GRPOConfig:
    from trl import GRPOConfig

    if recipe.stage is not Stage.GRPO:
        raise ConfigError(f"recipe {recipe.name!r} is a {recipe.stage.value} recipe, not grpo")
    g = recipe.grpo
    if g.use_vllm and importlib.util.find_spec("vllm") is None:
        raise ConfigError("grpo.use_vllm is true but vllm is not installed (pip install vllm, on a GPU machine)")
    plan = plan_for(recipe, world_size)
    _, weights = reward_functions(recipe)
    kwargs: dict[str, Any] = common_args(recipe, plan, use_cpu=use_cpu)
    kwargs.update(
        num_generations=g.num_generations,  # trl default 8
        beta=g.beta,  # trl default 0.0 (no KL term)
        max_completion_length=g.max_completion_length,
        temperature=g.temperature,
        top_p=g.top_p,
        num_iterations=g.num_iterations,
        epsilon=g.epsilon,
        loss_type=g.loss_type,
        scale_rewards=g.scale_rewards,
        use_vllm=g.use_vllm,
        vllm_mode=g.vllm_mode,
        vllm_gpu_memory_utilization=g.vllm_gpu_memory_utilization,
        reward_weights=weights,
        log_completions=g.log_completions,
        chat_template_kwargs=dict(recipe.model.chat_template_kwargs) or None,
    )
    try:
        return GRPOConfig(**kwargs)
    except ValueError as exc:
        raise ConfigError(f"recipe {recipe.name!r}: trl rejected the GRPO arguments: {exc}") from None


def dry_run(recipe: Recipe, *, world_size: int | None = None) -> TrainReport:
    """Validate a GRPO recipe without weights: arguments, batch math, reward columns, adapter path."""
    from robosr.training.data import GRPO_COLUMNS

    args = grpo_config(recipe, world_size=world_size, use_cpu=True if dry_run_cpu(recipe) else None)
    notes = check_model_source(recipe)
    if recipe.adapter:
        notes.append(f"adapter: {recipe.adapter}" + ("" if Path(recipe.adapter).is_dir() else " (not built yet)"))
    rows = parquet_columns(recipe.data.train, GRPO_COLUMNS, recipe.data, only_type="next_action")
    plan = plan_for(recipe, world_size)
    gens = recipe.grpo.num_generations
    notes.append(f"batch: {plan.global_batch} completions = {plan.global_batch // gens} prompts x {gens} generations; {plan.per_device} per device x {plan.world_size} x "
                 f"{plan.grad_accum} accumulation; lr {args.learning_rate}; beta {args.beta}")
    return TrainReport("grpo", RunKind.DRY_RUN, recipe.train.output_dir, "", plan, rows, notes=tuple(notes))


def load_policy(recipe: Recipe) -> tuple[Any, Any, Any]:
    """(model, tokenizer, peft_config): the SFT adapter made trainable, else a fresh LoRA (or full weights)."""
    from robosr.training.models import load_model, load_tokenizer
    from robosr.training.sft import lora_config

    model = load_model(recipe.model)
    if recipe.adapter:
        from peft import PeftModel

        adapter = Path(recipe.adapter)
        if not (adapter / "adapter_config.json").is_file():
            raise ConfigError(f"adapter {recipe.adapter!r} is not a peft adapter directory (no adapter_config.json)")
        tok_src = adapter if (adapter / "tokenizer_config.json").is_file() else None
        policy = PeftModel.from_pretrained(model, str(adapter), is_trainable=True)
        tok = load_tokenizer(recipe.model) if tok_src is None else _tokenizer_from(tok_src)
        return policy, tok, None
    return model, load_tokenizer(recipe.model), lora_config(recipe) if recipe.lora.enabled else None


def _tokenizer_from(path: Path) -> Any:
    from transformers import AutoTokenizer

    from robosr.training.models import ensure_pad

    tok = AutoTokenizer.from_pretrained(str(path))
    ensure_pad(tok)
    return tok


def run_grpo(recipe: Recipe, *, world_size: int | None = None) -> TrainReport:
    quiet_libraries()
    from trl import GRPOTrainer

    from robosr.training.data import GRPO_COLUMNS, load_rows, to_grpo_prompts

    args = grpo_config(recipe, world_size=world_size)
    require_loggers(recipe)
    train = to_grpo_prompts(load_rows(recipe.data.train, recipe.data, GRPO_COLUMNS))
    model, tok, peft_config = load_policy(recipe)
    funcs, _ = reward_functions(recipe)
    trainer = GRPOTrainer(model=model, reward_funcs=funcs, args=args, train_dataset=train, processing_class=tok,
                          peft_config=peft_config)
    with Timer() as timer:
        trainer.train(resume_from_checkpoint=resume_arg(recipe))
    out = Path(recipe.train.output_dir) / "final"
    trainer.save_model(str(out))
    tok.save_pretrained(str(out))
    trainer.state.save_to_json(str(Path(recipe.train.output_dir) / "trainer_state.json"))  # full log history
    hist = trainer.state.log_history
    curve = write_reward_curve(recipe.train.output_dir, hist)
    report = TrainReport("grpo", RunKind.TRAINED, recipe.train.output_dir, str(out), plan_for(recipe, world_size),
                         len(train), trainer.state.global_step, timer.seconds, logged(hist, "loss"),
                         logged(hist, "reward"),
                         notes=(*write_curves(recipe.train.output_dir, stage="grpo"), f"reward curve: {curve}"))
    write_run_files(recipe, report)
    return report
