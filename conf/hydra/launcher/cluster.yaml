# A SLURM cluster through submitit: the same jobs as the local launcher, one task each.
defaults:
  - submitit_slurm
timeout_min: 30
cpus_per_task: 1
tasks_per_node: 1
mem_gb: 4
array_parallelism: 64
# your cluster's partition and account (and, if it needs them, qos and constraint), e.g.
#   partition: cpu
#   account: my_project
# here or on the command line: hydra.launcher.partition=cpu hydra.launcher.account=my_project (a
# multirun); the sweep stages (sweep.launcher=slurm) read this file
partition: null
account: null
