# RoBoSR stage 2: GRPO from the SFT adapter with the world-model reward R = λ1·R_S + λ2·R_G + λ3·R_T.
#
# GRPO's batch counts completions: global_batch_size 128 = 16 prompts x 8 generations per optimiser step;
# gradient_accumulation_steps = 128 / (per_device_batch_size x world_size) (here 8 x 2 GPUs -> 8).
# trl defaults that differ from this recipe are set explicitly (trl: lr 1e-6, beta 0.0).
# use_vllm: true (vllm installed, GPU) generates with vLLM colocated with training.
version: 1
stage: grpo
name: qwen3_8b_grpo
model:
  id: Qwen/Qwen3-8B
  path: null
  dtype: bfloat16
  chat_template_kwargs: {enable_thinking: false}
adapter: runs/qwen3_8b_sft/final
data:
  train: data/robosr                 # a `robosr data build` folder; the split below picks data/train-*.parquet
  task_types: [next_action]
  split: train
train:
  output_dir: runs/qwen3_8b_grpo
  epochs: 1
  learning_rate: 5.0e-6
  lr_scheduler: cosine
  warmup_ratio: 0.05
  optimizer: adamw_torch
  per_device_batch_size: 8
  global_batch_size: 128
  max_length: 2048
  bf16: true
  gradient_checkpointing: true
  seed: 0
  logging_steps: 5
  save_steps: 100
  save_total_limit: 3
  report_to: [tensorboard]
  resume_from_checkpoint: latest
grpo:
  num_generations: 8
  beta: 0.04
  max_completion_length: 128
  temperature: 1.0
  top_p: 1.0
  num_iterations: 1
  epsilon: 0.2
  loss_type: dapo
  scale_rewards: group
  use_vllm: false
  vllm_mode: colocate
  vllm_gpu_memory_utilization: 0.3
reward:
  lambda_step: 1.0         # λ1 · R_S
  lambda_grounding: 0.5    # λ2 · R_G
  lambda_termination: 1.0  # λ3 · R_T
  lambda_progress: 0.0     # optional dense progress reward (one world-model step)
  alpha: 1.0               # R_S = -alpha for more than one executable primitive
  beta: 1.0                # R_T = -beta for END with the goal unsatisfied
