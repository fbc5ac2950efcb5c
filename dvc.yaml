# The study: dvc repro regenerates every figure and table of the simulation part from params.yaml
# (conf/ composed by python -m pipeline.params).  Per-run folders are kept (persist) so an interrupted
# sweep resumes, but not cached: the sweep's aggregated tables are the cached outputs.
stages:
  smoke:
    cmd: python -m pipeline.smoke --params params.yaml --out reports/smoke.json
    deps:
      - robot
      - pipeline/smoke.py
    params:
      - sim.timestep
    metrics:
      - reports/smoke.json:
          cache: false

  sweep:
    cmd: python -m pipeline.stages sweep --params params.yaml --out data/sim/paper
    deps:
      - robot
      - controller
      - pipeline/simulate.py
      - pipeline/plant.py
      - pipeline/gait_analysis.py
      - pipeline/energetics.py
      - pipeline/sweep.py
      - pipeline/runs.py
      - pipeline/config.py
      - pipeline/stages.py
      - conf
    params:
      - speed
      - gait
      - controller
      - sim
      - scene
      - protocol
      - sweep
      - energetics
    outs:
      - data/sim/paper/runs:
          persist: true
          cache: false
      - data/sim/paper/runs.csv
      - data/sim/paper/strides.csv

  figures:
    cmd: python -m pipeline.stages figures --params params.yaml --sweep data/sim/paper --out reports/figures
    deps:
      - data/sim/paper/runs.csv
      - data/sim/paper/strides.csv
      - pipeline/figures.py
      - pipeline/stages.py
    params:
      - gait
      - sweep.power_speed
      - sweep.power_stride_durations
    plots:
      - reports/figures/fig3_cot.png:
          cache: false
      - reports/figures/fig4_power.png:
          cache: false
      - reports/figures/fig1_footfall.png:
          cache: false

  treadmill:
    cmd: python -m pipeline.stages treadmill --params params.yaml --out data/sim/treadmill
    deps:
      - robot
      - controller
      - pipeline/simulate.py
      - pipeline/plant.py
      - pipeline/hardware.py
      - pipeline/treadmill.py
      - pipeline/runs.py
      - pipeline/stages.py
      - conf
    params:
      - gait
      - controller
      - sim
      - protocol
      - treadmill
    outs:
      - data/sim/treadmill

  ingest:
    cmd: >-
      python -m pipeline.stages ingest --logs data/raw/hardware data/sim/treadmill
      --out data/processed/hardware
    deps:
      - data/raw/hardware
      - data/sim/treadmill
      - pipeline/hardware.py
      - pipeline/treadmill.py
      - pipeline/energetics.py
      - pipeline/stages.py
    outs:
      - data/processed/hardware/runs.csv
      - data/processed/hardware/strides.csv

  fig5:
    cmd: >-
      python -m pipeline.stages fig5 --params params.yaml --hardware data/processed/hardware
      --out reports/figures/fig5_treadmill.png
    deps:
      - data/processed/hardware/runs.csv
      - data/processed/hardware/strides.csv
      - pipeline/figures.py
      - pipeline/stages.py
    params:
      - gait
    plots:
      - reports/figures/fig5_treadmill.png:
          cache: false

  claims:
    cmd: >-
      python -m pipeline.stages claims --params params.yaml --sweep data/sim/paper
      --out reports/claims.md --metrics reports/metrics.json --feasibility reports/feasibility.md
      --hardware data/processed/hardware
    deps:
      - data/processed/hardware/runs.csv
      - data/processed/hardware/strides.csv
      - data/sim/paper/runs.csv
      - data/sim/paper/strides.csv
      - pipeline/claims.py
      - pipeline/feasibility.py
      - pipeline/stages.py
    params:
      - gait
    outs:
      - reports/claims.md:
          cache: false
      - reports/feasibility.md:
          cache: false
    metrics:
      - reports/metrics.json:
          cache: false

  recordings:
    cmd: >-
      python -m pipeline.stages recordings --params params.yaml --sweep data/sim/paper
      --out reports/recordings
    deps:
      - data/sim/paper/runs.csv
      - pipeline/recording.py
      - pipeline/record.py
      - pipeline/stages.py
    params:
      - gait
      - sweep.power_speed
      - sweep.power_stride_durations
    outs:
      - reports/recordings
