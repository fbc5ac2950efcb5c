# The trajectory library: outside the default pipeline (hours on 2 cores).  Every gait's energy-optimal
# stride at every speed, for eq. 3 and for the battery's energy, on the A1's actuator, solved by direct
# collocation (pipeline/trajopt/, docs/trajectory_optimum.md); each solve is a folder under data/trajopt, so
# an interrupted library resumes.  It reads the gait map's table for the controller's optima, and draws the
# map's figure again with each gait's trajectory optimum as a line.
#   .venv/bin/dvc repro -s trajopt/dvc.yaml     (params: trajopt in conf/config.yaml / params.yaml)
stages:
  trajectory_library:
    wdir: ..
    cmd: >-
      .venv/bin/python -m pipeline.stages.trajopt --params params.yaml --out data/trajopt --map reports/gait_map.csv
      --report reports/trajectory_optimum.md --figure reports/figures/fig_trajectory_optimum.png
      --map-figure reports/figures/fig_gait_map_trajectory.png
    deps:
      - robot
      - controller
      - pipeline/__init__.py
      - pipeline/sim
      - pipeline/study
      - pipeline/analysis
      - pipeline/trajopt
      - pipeline/report/__init__.py
      - pipeline/report/anchor.py
      - pipeline/report/trajopt.py
      - pipeline/report/gaitmap.py
      - pipeline/optimise
      - pipeline/stages/__init__.py
      - pipeline/stages/trajopt.py
      - reports/gait_map.csv
    params:
      - params.yaml:
          - actuator
          - ideal_plant
          - trajopt
          - gait_map
    outs:
      - data/trajopt/cot:
          persist: true
          cache: false
      - data/trajopt/cot_electrical:
          persist: true
          cache: false
      - data/trajopt/smoothing:
          persist: true
          cache: false
      - data/trajopt/solves.csv:
          cache: false
      - data/trajopt/library.csv:
          cache: false
      - data/trajopt/smoothing.csv:
          cache: false
      - data/trajopt/timing.csv:
          cache: false
      - data/trajopt/tracking.csv:
          cache: false
      - reports/trajectory_optimum.md:
          cache: false
    plots:
      - reports/figures/fig_trajectory_optimum.png:
          cache: false
      - reports/figures/fig_gait_map_trajectory.png:
          cache: false
