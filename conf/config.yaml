# Hydra primary config.  params.yaml is this configuration composed (kept in step by a test):
#   python -m pipeline.params   rewrites it after a change here.
defaults:
  - robot: a1
  - gait: bound
  - controller: paper
  - sim: default
  - scene: flat
  - actuator: ideal
  - protocol: paper
  - sweep: paper
  - treadmill: paper
  - energetics: default
  - override hydra/launcher: local_joblib
  - _self_

# target forward speed, m/s
speed: 0.5

run:
  # where a run writes its log, strides and metadata (one folder per configuration)
  out_dir: data/sim/runs
  # keep the per-tick log (parquet); the summary and strides are always written
  save_log: true
  # also write a Rerun recording of the run (recording.rrd in its folder)
  record: false

hydra:
  run:
    dir: outputs/hydra/run
  sweep:
    dir: outputs/hydra/multirun
    subdir: ${hydra.job.num}
  job:
    chdir: false
