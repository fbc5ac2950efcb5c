# The cluster launcher's code path run on this machine (submitit_local), for testing it.
defaults:
  - submitit_local
timeout_min: 30
cpus_per_task: 1
