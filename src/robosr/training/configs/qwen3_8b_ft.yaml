# RoBoSR-8B-FT (paper): in-domain post-training of the RoBoSR-8B SFT adapter on k = 36 planner
# trajectories per GSR cell (procedurally generated tasks, never the evaluation configs).
#
#   robosr data build --preset ft --per-cell 36 --out data/robosr-ft36
#   robosr train sft --config qwen3_8b_ft.yaml --dry-run
version: 1
stage: sft
name: qwen3_8b_ft
model:
  id: Qwen/Qwen3-8B
  path: null
  dtype: bfloat16
  chat_template_kwargs: {enable_thinking: false}
adapter: runs/qwen3_8b_sft/final   # the base adapter to continue (its LoRA shape is kept)
data:
  train: data/robosr-ft36
  task_types: []
  split: train
train:
  output_dir: runs/qwen3_8b_ft
  epochs: 3
  learning_rate: 5.0e-5
  lr_scheduler: cosine
  warmup_ratio: 0.05
  per_device_batch_size: 4
  global_batch_size: 32
  max_length: 2048
  bf16: true
  gradient_checkpointing: true
  logging_steps: 5
  save_steps: 200
