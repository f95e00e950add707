# @package hydra.launcher
# Slurm sweeps through submitit: python -m chauffeurnet.train -m experiment=m0,m1,m2,m3,m4 hydra/launcher=slurm
defaults:
  - submitit_slurm
timeout_min: 240
gpus_per_node: 1
tasks_per_node: 1
cpus_per_task: 8
mem_gb: 32
nodes: 1
