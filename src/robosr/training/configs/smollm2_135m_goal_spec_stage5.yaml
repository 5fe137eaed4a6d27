# Stage 5 of the shipped goal parser: continue the stage-4 adapter (copied to runs/goals/prev5 before
# it is replaced) for 800 steps on a fresh goal_spec build (seed 4, same split as stage 4) whose exclusion
# answers are written as the goal text's colour exclusion ("every cube except yellow in red_box")
# instead of the complement's names; learning rate 2e-4 decaying to zero.  Same base and LoRA shape.
version: 1
stage: sft
name: smollm2_135m_goal_spec_stage5
adapter: runs/goals/prev5
model:
  id: HuggingFaceTB/SmolLM2-135M-Instruct
  path: runs/goals/base
  dtype: float32
  chat_template_kwargs: {}
lora:
  r: 16
  alpha: 32
  dropout: 0.0
  target_modules: '.*\.layers\.(1[89]|2[0-9])\.(self_attn\.(q|k|v|o)_proj|mlp\.(gate|up|down)_proj)'
data:
  train: runs/goals/data5
  task_types: [goal_spec]
train:
  output_dir: runs/goals/sft5
  epochs: 1
  max_steps: 800
  learning_rate: 2.0e-4
  lr_scheduler: cosine
  warmup_ratio: 0.02
  per_device_batch_size: 4
  global_batch_size: 4
  world_size: 1
  max_length: 384
  bf16: false
  gradient_checkpointing: false
  logging_steps: 10
  save_steps: 100
  resume_from_checkpoint: latest
  save_total_limit: 4
  use_cpu: true
