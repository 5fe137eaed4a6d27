# Several nodes (here 2 x 8 GPUs) with DeepSpeed ZeRO-2.  Run the same command on every node with its
# --machine_rank; main_process_ip is node 0's address.  num_processes counts all GPUs of all nodes.
#   accelerate launch --config_file configs/accelerate/multi_node_zero2.yaml --machine_rank $RANK \
#       --main_process_ip $MASTER_ADDR -m robosr.cli.main train sft --config qwen3_8b_sft.yaml
compute_environment: LOCAL_MACHINE
distributed_type: DEEPSPEED
deepspeed_config:
  zero_stage: 2
  offload_optimizer_device: none
  offload_param_device: none
  gradient_clipping: 1.0
  deepspeed_multinode_launcher: standard
num_machines: 2
num_processes: 16
machine_rank: 0
main_process_ip: 127.0.0.1
main_process_port: 29500
mixed_precision: bf16
rdzv_backend: c10d
same_network: false
use_cpu: false
