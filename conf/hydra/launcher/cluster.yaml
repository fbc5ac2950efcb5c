# A SLURM cluster through submitit: the same jobs as the local launcher, one task each.
defaults:
  - submitit_slurm
timeout_min: 30
cpus_per_task: 1
tasks_per_node: 1
mem_gb: 4
array_parallelism: 64
