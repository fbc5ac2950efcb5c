# Hydra primary config.  Every parameter and its default comes from conf/schema.yaml (generated from the
# code's dataclasses); the groups below choose; params.yaml is this configuration composed
# (./run params rewrites both; ./run repro and a test check them).
defaults:
  - schema
  - controller: reference
  - controller@paper_law.controller: paper
  - scene: flat
  - actuator: a1
  - actuator@ideal_plant.actuator: ideal
  - actuator@treadmill.actuator: a1
  - sweep: paper
  - override hydra/launcher: local_joblib
  - _self_

# the treadmill study's robot reports its torque with the noise of a current-based estimate (tauEst), N m
treadmill:
  actuator:
    torque_noise: 0.2

# the optimiser check (gaitmap/dvc.yaml): two seeds of the map's optimiser per dense grid, so that its four
# grids (bound and trot at 0.5 and 2.5 m/s) take about 2.3 h on 2 cores
gait_map:
  check_seeds: 2

hydra:
  help:
    app_name: gait-run
    template: |-
      ${hydra.help.app_name}: one run of the study's configuration, its verdict and COT on stdout; with -m, a
      multirun and one table of its runs.  Also: ./run py -m pipeline.run ...

      Usage: gait-run [key=value ...] [group=option ...] [-m key=a,b ...]
      Groups (group=option):
      $APP_CONFIG_GROUPS
      Examples: speed=1.5 gait.duty_factor=0.3 gait.stride_duration=0.26 | gait.pattern=trot |
                controller=paper | actuator=ideal | controller.mpc.force_weight=1e-3 | -m speed=0.5,1.5
      Every key with its default, unit and range: conf/schema.yaml.  The composed configuration: --cfg job.
      Hydra's own options: --hydra-help.
  run:
    dir: outputs/hydra/run
  sweep:
    # one folder per multirun (its jobs' folders, and the table of its runs: runs.csv, strides.csv)
    dir: outputs/hydra/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  callbacks:
    table:
      _target_: pipeline.run.MultirunTable
  job:
    chdir: false
