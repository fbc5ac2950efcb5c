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
