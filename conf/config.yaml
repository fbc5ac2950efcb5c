# Hydra primary config.  Every parameter and its default comes from conf/schema.yaml (generated from the
# code's dataclasses); the groups below choose; params.yaml is this configuration composed
# (./run params rewrites both; ./run repro and a test check them).
defaults:
  - schema
  - controller: reference
  - controller@paper_law.controller: paper
  - scene: flat
  - actuator: ideal
  - actuator@treadmill.actuator: motor
  - sweep: paper
  - override hydra/launcher: local_joblib
  - _self_

hydra:
  run:
    dir: outputs/hydra/run
  sweep:
    dir: outputs/hydra/multirun
    subdir: ${hydra.job.num}
  job:
    chdir: false
