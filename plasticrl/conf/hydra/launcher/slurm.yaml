# Sweep jobs on a SLURM cluster (Hydra's submitit launcher): pip install -e '.[slurm]', then
#   plasticrl -m hydra/launcher=slurm hydra.launcher.partition=<yours> +experiment=reproduce
# One job per task; each job runs its population kernel on the node's cpus_per_task cores.
defaults:
  - submitit_slurm
  - _self_
timeout_min: 2880
cpus_per_task: 16
tasks_per_node: 1
mem_gb: 16
nodes: 1
array_parallelism: 16
