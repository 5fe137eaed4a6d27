# CPU miniature of in-domain post-training: the tiny model trains every weight (no LoRA), so it
# continues from the SFT model's weights (model.path = the SFT final folder) rather than an adapter.
version: 1
stage: sft
name: tiny_ft
model:
  id: ""
  path: runs/tiny/sft/final
  dtype: float32
  chat_template_kwargs: {enable_thinking: false}
lora:
  enabled: false
data:
  train: runs/tiny/ft12
  task_types: [next_action]
train:
  output_dir: runs/tiny/ft
  epochs: 1
  max_steps: 60
  learning_rate: 1.0e-3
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
