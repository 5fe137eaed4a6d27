# RoBoSR stage 1 (paper recipe): LoRA SFT of Qwen3-8B on the robosr dataset.
#
# Global batch: train.global_batch_size is what the paper fixes (128 = 4 per device x 16 accumulation x 2 GPUs).
# robosr derives gradient_accumulation_steps = global_batch_size / (per_device_batch_size x world_size) at
# launch (world_size from accelerate/torchrun's WORLD_SIZE, or train.world_size), and refuses a GPU count that
# does not divide it: on 1 GPU -> 32 accumulation steps, on 4 -> 8, on 8 -> 4, same optimisation throughout.
#
#   robosr train sft --config qwen3_8b_sft.yaml --dry-run --world-size 2     # validate without weights
#   accelerate launch --config_file configs/accelerate/multi_gpu_ddp.yaml -m robosr.cli.main train sft \
#       --config qwen3_8b_sft.yaml
version: 1
stage: sft
name: qwen3_8b_sft
model:
  id: Qwen/Qwen3-8B          # users with hub access; set path: for local weights
  path: null
  dtype: bfloat16
  chat_template_kwargs: {enable_thinking: false}
lora:
  r: 8
  alpha: 32
  dropout: 0.05
  target_modules: all-linear  # every linear layer (q/k/v/o and MLP), not the LM head
data:
  train: data/robosr                 # a `robosr data build ... --out data/robosr` folder (data/train-*.parquet)
  eval: null
  task_types: []                     # all six task types
  split: train
train:
  output_dir: runs/qwen3_8b_sft
  epochs: 20
  learning_rate: 1.0e-4
  lr_scheduler: cosine
  warmup_ratio: 0.05
  optimizer: adamw_torch
  weight_decay: 0.0
  per_device_batch_size: 4
  global_batch_size: 128
  max_length: 2048          # trl's default would be 1024
  bf16: true
  gradient_checkpointing: true
  seed: 0
  logging_steps: 10
  save_steps: 500
  save_total_limit: 3
  report_to: [tensorboard]
  resume_from_checkpoint: latest   # re-launching the same command continues from the newest checkpoint
