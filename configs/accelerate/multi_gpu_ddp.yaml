# Several GPUs on one node, data parallel (DDP).  num_processes = GPU count; robosr keeps the recipe's
# global batch by deriving gradient accumulation from WORLD_SIZE (override: --num_processes N).
compute_environment: LOCAL_MACHINE
distributed_type: MULTI_GPU
num_machines: 1
num_processes: 2
mixed_precision: bf16
gpu_ids: all
machine_rank: 0
main_training_function: main
rdzv_backend: static
same_network: true
use_cpu: false
