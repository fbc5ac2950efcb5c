# The sensitivity study (issue 13): outside the default pipeline, which it would make about 20 min longer
# (21 levels of 20 runs on 2 cores).
#   .venv/bin/dvc repro sensitivity/dvc.yaml
stages:
  sensitivity:
    wdir: ..
    cmd: >-
      .venv/bin/python -m pipeline.stages.sensitivity --params params.yaml --out data/sim/sensitivity
      --report reports/sensitivity.md --figure reports/figures/fig_sensitivity.png
    deps:
      - robot
      - controller
      - pipeline/__init__.py
      - pipeline/sim
      - pipeline/study
      - pipeline/analysis
      - pipeline/report/__init__.py
      - pipeline/report/sensitivity.py
      - pipeline/stages/__init__.py
      - pipeline/stages/sensitivity.py
    params:
      - params.yaml:
          - speed
          - gait
          - controller
          - paper_law
          - sim
          - scene
          - actuator
          - protocol
          - energetics
          - faithful
    outs:
      - data/sim/sensitivity:
          persist: true
          cache: false
      - reports/sensitivity.md:
          cache: false
    plots:
      - reports/figures/fig_sensitivity.png:
          cache: false
