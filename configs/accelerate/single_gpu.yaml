# One GPU.  accelerate launch --config_file configs/accelerate/single_gpu.yaml -m robosr.cli.main train sft --config R.yaml
compute_environment: LOCAL_MACHINE
distributed_type: "NO"
num_machines: 1
num_processes: 1
mixed_precision: bf16
gpu_ids: "0"
use_cpu: false
