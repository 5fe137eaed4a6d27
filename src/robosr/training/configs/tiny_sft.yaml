# CPU miniature, stage 1: a tiny randomly initialised Qwen3-architecture model (built by
# `robosr train demo`, which sets model.path and data.train). A random base has nothing to preserve,
# so every weight trains (lora.enabled: false); the recipe shape is the paper's otherwise.
version: 1
stage: sft
name: tiny_sft
model:
  id: ""
  path: runs/tiny/base
  dtype: float32
  chat_template_kwargs: {enable_thinking: false}
lora:
  enabled: false
data:
  train: runs/tiny/data
  task_types: [next_action]
train:
  output_dir: runs/tiny/sft
  epochs: 1
  max_steps: 300
  learning_rate: 3.0e-3
  lr_scheduler: cosine
  warmup_ratio: 0.05
  per_device_batch_size: 8
  global_batch_size: 8
  world_size: 1
  max_length: 1024
  bf16: false
  gradient_checkpointing: false
  logging_steps: 10
  save_steps: 1000
  save_total_limit: 1
  use_cpu: true
