# The gait maps: outside the default pipeline, which they would make hours longer.  Each searches every
# gait's timing at every speed on the A1's actuator (gait_map.plant) for one energy measure: gait_map for
# the electrical COT (what the battery pays; gait_map.measure), gait_map_eq3 for the paper's eq. 3; each
# optimum is evaluated under every measure and on ideal torque sources.
#   .venv/bin/dvc repro gaitmap/dvc.yaml          (params: gait_map in conf/config.yaml / params.yaml)
stages:
  gait_map:
    wdir: ..
    cmd: >-
      .venv/bin/python -m pipeline.stages.gaitmap --params params.yaml --measure cot_electrical --out data/sim/gait_map
      --sweep data/sim/paper --report reports/gait_map.md --figures reports/figures
      --metrics reports/gait_map.json
    deps:
      - robot
      - controller
      - pipeline/__init__.py
      - pipeline/sim
      - pipeline/study
      - pipeline/analysis
      - pipeline/optimise
      - pipeline/report/__init__.py
      - pipeline/report/anchor.py
      - pipeline/report/gaitmap.py
      - pipeline/stages/__init__.py
      - pipeline/stages/gaitmap.py
      - data/sim/paper/runs.csv
    params:
      - params.yaml:
          - gait
          - controller
          - sim
          - scene
          - actuator
          - protocol
          - energetics
          - faithful
          - replicates
          - gait_map
    outs:
      - data/sim/gait_map/runs:
          persist: true
          cache: false
      - data/sim/gait_map/studies.journal:
          persist: true
          cache: false
      - data/sim/gait_map/optima.csv
      - data/sim/gait_map/trials.csv
      - data/sim/gait_map/slices.csv
      - data/sim/gait_map/edges.csv
      - data/sim/gait_map/local.csv
      - data/sim/gait_map/noise.csv
      - data/sim/gait_map/hips.csv
      - reports/gait_map.md:
          cache: false
      - reports/gait_map.csv:
          cache: false
      - reports/gait_map.json:
          cache: false
    plots:
      - reports/figures/fig_gait_map.png:
          cache: false
      - reports/figures/fig_gait_map_timing.png:
          cache: false
      - reports/figures/fig_gait_map_slices.png:
          cache: false
  gait_map_eq3:
    wdir: ..
    cmd: >-
      .venv/bin/python -m pipeline.stages.gaitmap --params params.yaml --measure cot --out data/sim/gait_map_eq3
      --sweep data/sim/paper --report reports/gait_map_eq3.md --figures reports/figures
      --metrics reports/gait_map_eq3.json
    deps:
      - robot
      - controller
      - pipeline/__init__.py
      - pipeline/sim
      - pipeline/study
      - pipeline/analysis
      - pipeline/optimise
      - pipeline/report/__init__.py
      - pipeline/report/anchor.py
      - pipeline/report/gaitmap.py
      - pipeline/stages/__init__.py
      - pipeline/stages/gaitmap.py
      - data/sim/paper/runs.csv
    params:
      - params.yaml:
          - gait
          - controller
          - sim
          - scene
          - actuator
          - protocol
          - energetics
          - faithful
          - replicates
          - gait_map
    outs:
      - data/sim/gait_map_eq3/runs:
          persist: true
          cache: false
      - data/sim/gait_map_eq3/studies.journal:
          persist: true
          cache: false
      - data/sim/gait_map_eq3/optima.csv
      - data/sim/gait_map_eq3/trials.csv
      - data/sim/gait_map_eq3/slices.csv
      - data/sim/gait_map_eq3/edges.csv
      - data/sim/gait_map_eq3/local.csv
      - data/sim/gait_map_eq3/noise.csv
      - data/sim/gait_map_eq3/hips.csv
      - reports/gait_map_eq3.md:
          cache: false
      - reports/gait_map_eq3.csv:
          cache: false
      - reports/gait_map_eq3.json:
          cache: false
    plots:
      - reports/figures/fig_gait_map_eq3.png:
          cache: false
      - reports/figures/fig_gait_map_eq3_timing.png:
          cache: false
      - reports/figures/fig_gait_map_eq3_slices.png:
          cache: false
  optimiser_check:
    wdir: ..
    cmd: >-
      .venv/bin/python -m pipeline.stages.optimiser_check --params params.yaml --out data/sim/optimiser_check
      --report reports/optimiser_check.md --figure reports/figures/fig_optimiser_check.png --map reports/gait_map.csv
    deps:
      - robot
      - controller
      - pipeline/__init__.py
      - pipeline/sim
      - pipeline/study
      - pipeline/analysis
      - pipeline/optimise
      - pipeline/stages/__init__.py
      - pipeline/stages/optimiser_check.py
      - reports/gait_map.csv
    params:
      - params.yaml:
          - gait
          - controller
          - sim
          - scene
          - actuator
          - protocol
          - energetics
          - faithful
          - replicates
          - gait_map
    outs:
      - data/sim/optimiser_check/runs:
          persist: true
          cache: false
      - data/sim/optimiser_check/studies.journal:
          persist: true
          cache: false
      - data/sim/optimiser_check/grid.csv
      - data/sim/optimiser_check/best.csv
      - data/sim/optimiser_check/checkpoints.csv
      - data/sim/optimiser_check/seeds.csv
      - data/sim/optimiser_check/map_optima.csv
      - reports/optimiser_check.md:
          cache: false
    plots:
      - reports/figures/fig_optimiser_check.png:
          cache: false
