# Several GPUs on one node with DeepSpeed ZeRO-2 (optimizer + gradient sharding; pip install deepspeed).
# gradient_accumulation_steps/batch sizes come from the robosr recipe ("auto" in the trainer integration).
compute_environment: LOCAL_MACHINE
distributed_type: DEEPSPEED
deepspeed_config:
  zero_stage: 2
  offload_optimizer_device: none
  offload_param_device: none
  gradient_clipping: 1.0
  zero3_init_flag: false
num_machines: 1
num_processes: 2
mixed_precision: bf16
machine_rank: 0
rdzv_backend: static
same_network: true
use_cpu: false
