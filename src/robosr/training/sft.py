"""Stage 1: LoRA supervised fine-tuning with trl's ``SFTTrainer``.

Rows are prompt/completion pairs (see :mod:`robosr.training.data`), so the loss
covers the assistant answer only; LoRA adapts every linear layer.  A recipe with
``adapter`` continues that adapter instead of starting a fresh one (in-domain
post-training, ``*_ft.yaml`` on the ``ft`` data preset).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from robosr.errors import ConfigError
from robosr.training.config import Recipe, Stage
from robosr.training.curves import write_curves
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
    from peft import LoraConfig
    from trl import SFTConfig


def lora_config(recipe: Recipe) -> LoraConfig:
    from peft import LoraConfig

    lo = recipe.lora
    return LoraConfig(r=lo.r, lora_alpha=lo.alpha, lora_dropout=lo.dropout, target_modules=lo.target_modules,
                      task_type="CAUSAL_LM", bias="none")


def sft_config(recipe: Recipe, *, world_size: int | None = None, use_cpu: bool | None = None) -> SFTConfig:
    from trl import SFTConfig

    if recipe.stage is not Stage.SFT:
        raise ConfigError(f"recipe {recipe.name!r} is a {recipe.stage.value} recipe, not sft")
    plan = plan_for(recipe, world_size)
    kwargs: dict[str, Any] = common_args(recipe, plan, use_cpu=use_cpu)
    kwargs.update(
        max_length=recipe.train.max_length,  # trl's default is 1024
        completion_only_loss=True,  # prompt tokens get label -100
        assistant_only_loss=False,
        packing=False,
        dataset_kwargs={"skip_prepare_dataset": False},
        eval_strategy="steps" if recipe.data.eval else "no",
        eval_steps=recipe.train.eval_steps,
    )
    try:
        return SFTConfig(**kwargs)
    except ValueError as exc:
        raise ConfigError(f"recipe {recipe.name!r}: trl rejected the SFT arguments: {exc}") from None


def dry_run(recipe: Recipe, *, world_size: int | None = None) -> TrainReport:
    """Validate a recipe end to end without loading weights: arguments, batch math, data columns."""
    from robosr.training.data import SFT_COLUMNS

    args = sft_config(recipe, world_size=world_size, use_cpu=True if dry_run_cpu(recipe) else None)
    lora_config(recipe)
    notes = check_model_source(recipe)
    rows = parquet_columns(recipe.data.train, SFT_COLUMNS, recipe.data)
    if recipe.adapter:
        notes.append(f"continues adapter: {recipe.adapter}" + ("" if Path(recipe.adapter).is_dir() else " (not built yet)"))
    if recipe.data.eval:
        parquet_columns(recipe.data.eval, SFT_COLUMNS)
    plan = plan_for(recipe, world_size)
    notes.append(f"batch: {plan.per_device} per device x {plan.world_size} device(s) x {plan.grad_accum} "
                 f"accumulation = {plan.global_batch}; max_length {args.max_length}; lr {args.learning_rate}")
    return TrainReport("sft", RunKind.DRY_RUN, recipe.train.output_dir, "", plan, rows, notes=tuple(notes))


def final_dir(recipe: Recipe) -> Path:
    return Path(recipe.train.output_dir) / "final"


def run_sft(recipe: Recipe, *, world_size: int | None = None) -> TrainReport:
    """Train, save the adapter + tokenizer under ``output_dir/final``, write the report."""
    quiet_libraries()
    from trl import SFTTrainer

    from robosr.training.data import SFT_COLUMNS, load_rows, to_prompt_completion
    from robosr.training.models import load_model, load_tokenizer

    args = sft_config(recipe, world_size=world_size)
    require_loggers(recipe)
    kw = recipe.model.chat_template_kwargs  # trl's SFT reads them per row (e.g. enable_thinking: false)
    train = to_prompt_completion(load_rows(recipe.data.train, recipe.data, SFT_COLUMNS), kw)
    evald = None
    if recipe.data.eval:
        evald = to_prompt_completion(load_rows(recipe.data.eval, recipe.data, SFT_COLUMNS, split="validation"), kw)
    if recipe.adapter:  # in-domain post-training: continue the base adapter (its LoRA shape, trainable)
        from robosr.training.grpo import load_policy

        model, tok, peft_config = load_policy(recipe)
    else:
        tok = load_tokenizer(recipe.model)
        model = load_model(recipe.model)
        peft_config = lora_config(recipe) if recipe.lora.enabled else None
    trainer = SFTTrainer(model=model, args=args, train_dataset=train, eval_dataset=evald, processing_class=tok,
                         peft_config=peft_config)
    with Timer() as timer:
        trainer.train(resume_from_checkpoint=resume_arg(recipe))
    out = final_dir(recipe)
    trainer.save_model(str(out))
    tok.save_pretrained(str(out))
    trainer.state.save_to_json(str(Path(recipe.train.output_dir) / "trainer_state.json"))  # full log history
    hist = trainer.state.log_history
    report = TrainReport("sft", RunKind.TRAINED, recipe.train.output_dir, str(out), plan_for(recipe, world_size),
                         len(train), trainer.state.global_step, timer.seconds, logged(hist, "loss"),
                         notes=write_curves(recipe.train.output_dir, stage="sft"))
    write_run_files(recipe, report)
    return report
