# CPU miniature, stage 2: a few GRPO steps on the tiny model with the world-model rewards.
version: 1
stage: grpo
name: tiny_grpo
model:
  id: ""
  path: runs/tiny/sft/final
  dtype: float32
  chat_template_kwargs: {enable_thinking: false}
lora:
  enabled: false
data:
  train: runs/tiny/data
  task_types: [next_action]
train:
  output_dir: runs/tiny/grpo
  epochs: 1
  max_steps: 5
  learning_rate: 2.0e-3
  lr_scheduler: constant
  warmup_ratio: 0.0
  per_device_batch_size: 8
  global_batch_size: 16
  world_size: 1
  max_length: 1024
  bf16: false
  gradient_checkpointing: false
  logging_steps: 1
  save_steps: 1000
  save_total_limit: 1
  use_cpu: true
grpo:
  num_generations: 4
  beta: 0.04
  max_completion_length: 64
  temperature: 1.0
reward:
  lambda_step: 1.0
  lambda_grounding: 0.5
  lambda_termination: 1.0
  lambda_progress: 0.5
  lambda_format: 1.0  # graded shaping: reward variance in every group while the policy is weak
