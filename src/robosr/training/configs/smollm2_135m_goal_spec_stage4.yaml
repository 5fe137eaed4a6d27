# Stage 4 of the shipped goal parser: continue the stage-3 adapter (copied to runs/goals/prev4 before
# it is replaced) on a fresh goal_spec build (seed 3) whose split trains on passives, relative clauses
# and ordinal drawer references and holds out container-subject, cleft and subordinate-clause sentences;
# learning rate decaying to zero.  Same base and LoRA shape as smollm2_135m_goal_spec.yaml.
version: 1
stage: sft
name: smollm2_135m_goal_spec_stage4
adapter: runs/goals/prev4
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
  train: runs/goals/data4
  task_types: [goal_spec]
train:
  output_dir: runs/goals/sft4
  epochs: 1
  max_steps: 1000
  learning_rate: 3.0e-4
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
