# The study: dvc repro regenerates every figure and table of the simulation part from params.yaml
# (conf/ composed by ./run params).  Per-run folders are kept (persist) so an interrupted sweep resumes,
# and cached like every output (about 85 MB): a sweep removes the folders its configuration does not use,
# so after an experiment `dvc checkout` must bring the default's back from the cache.  Each stage's code dependencies
# are what its entry point imports (tests/test_dvc_dependencies.py checks them).
stages:
  smoke:
    cmd: .venv/bin/python -m pipeline.stages.smoke --params params.yaml --out reports/smoke.json
    deps:
      - robot
      - controller
      - pipeline
    params:
      - sim.timestep
    outs:
      - reports/smoke.json:
          cache: false

  sweep:
    # the paper's one-at-a-time sweep: the study's controller on the A1's actuator (paper), the same on the
    # paper's plant, ideal torque sources (ideal), the paper's own law on the paper's plant (paper_law);
    # each reads the parameters of all three (a change to one only reads the others' runs back)
    foreach:
      paper: {study: main, out: data/sim/paper}
      ideal: {study: ideal, out: data/sim/paper_ideal}
      paper_law: {study: paper_law, out: data/sim/paper_law}
    do:
      cmd: .venv/bin/python -m pipeline.stages.sweep --params params.yaml --study ${item.study} --out ${item.out}
      deps:
        - robot
        - controller
        - pipeline/__init__.py
        - pipeline/sim
        - pipeline/study
        - pipeline/analysis
        - pipeline/stages/__init__.py
        - pipeline/stages/sweep.py
      params:
        - speed
        - gait
        - controller
        - paper_law
        - sim
        - scene
        - actuator
        - ideal_plant
        - protocol
        - sweep
        - energetics
        - faithful
      outs:
        - ${item.out}/runs:
            persist: true
        # the table behind every sweep figure and claim, in git
        - ${item.out}/runs.csv:
            cache: false
        - ${item.out}/strides.csv

  paper_law_changes:
    cmd: .venv/bin/python -m pipeline.stages.paper_law_changes --params params.yaml --out data/sim/paper_law_changes
    deps:
      - robot
      - controller
      - pipeline/__init__.py
      - pipeline/sim
      - pipeline/study
      - pipeline/analysis
      - pipeline/stages/__init__.py
      - pipeline/stages/paper_law_changes.py
    params:
      - speed
      - gait
      - paper_law
      - sim
      - scene
      - ideal_plant
      - protocol
      - sweep
      - energetics
      - faithful
    outs:
      - data/sim/paper_law_changes:
          persist: true

  gaits:
    cmd: .venv/bin/python -m pipeline.stages.gaits --params params.yaml --out data/sim/gaits
    deps:
      - robot
      - controller
      - pipeline/__init__.py
      - pipeline/sim
      - pipeline/study
      - pipeline/analysis
      - pipeline/stages/__init__.py
      - pipeline/stages/gaits.py
    params:
      - gait_check
      - controller
      - sim
      - scene
      - actuator
      - protocol
      - energetics
      - faithful
    outs:
      - data/sim/gaits/runs:
          persist: true
      - data/sim/gaits/runs.csv:
          cache: false
      - data/sim/gaits/strides.csv:
          cache: false

  faithful:
    cmd: >-
      .venv/bin/python -m pipeline.stages.faithful --params params.yaml --sweep data/sim/paper
      --ideal data/sim/paper_ideal --paper-law data/sim/paper_law --changes data/sim/paper_law_changes --gaits data/sim/gaits
      --out reports/faithful.md --figure reports/figures/fig_faithful_map.png
    deps:
      - data/sim/paper/runs.csv
      - data/sim/paper_ideal/runs.csv
      - data/sim/paper_law/runs.csv
      - data/sim/paper_law_changes
      - data/sim/gaits/runs.csv
      - robot
      - controller
      - pipeline/__init__.py
      - pipeline/sim
      - pipeline/study
      - pipeline/analysis
      - pipeline/report/__init__.py
      - pipeline/report/faithful_map.py
      - pipeline/stages/__init__.py
      - pipeline/stages/faithful.py
      - pipeline/stages/paper_law_changes.py
    params:
      - gait
      - sweep
      - paper_law
    outs:
      - reports/faithful.md:
          cache: false
      - reports/faithful.csv:
          cache: false
    plots:
      - reports/figures/fig_faithful_map.png:
          cache: false

  figures:
    cmd: >-
      .venv/bin/python -m pipeline.stages.figures --params params.yaml --sweep data/sim/paper --out reports/figures
      --replicates data/sim/replicates --plots reports/plots --ideal data/sim/paper_ideal
      --ideal-replicates data/sim/replicates_ideal
    deps:
      - data/sim/paper/runs.csv
      - data/sim/paper/strides.csv
      - data/sim/paper_ideal/runs.csv
      - data/sim/paper_ideal/strides.csv
      - data/sim/replicates_ideal/intervals.csv
      - data/sim/replicates/intervals.csv
      - pipeline/report/claims.py
      - robot
      - controller/__init__.py
      - controller/gait.py
      - controller/protocol.py
      - pipeline/__init__.py
      - pipeline/analysis
      - pipeline/report/__init__.py
      - pipeline/report/figures.py
      - pipeline/stages/__init__.py
      - pipeline/stages/figures.py
      - pipeline/study/__init__.py
      - pipeline/study/design.py
      - pipeline/study/runs.py
      - pipeline/study/tables.py
    params:
      - gait
      - sweep.power_speed
      - sweep.power_stride_durations
    plots:
      - reports/plots:
          cache: false
          x: value
          y: median_cot
          title: median COT of the faithful runs against the varied parameter
      - reports/figures/fig3_cot_ideal.png:
          cache: false
      - reports/figures/fig3_cot.png:
          cache: false
      - reports/figures/fig4_power.png:
          cache: false
      - reports/figures/fig1_footfall.png:
          cache: false

  treadmill:
    cmd: .venv/bin/python -m pipeline.stages.treadmill --params params.yaml --out data/sim/treadmill
    deps:
      - robot
      - controller
      - pipeline/__init__.py
      - pipeline/sim
      - pipeline/study
      - pipeline/analysis
      - pipeline/hardware/__init__.py
      - pipeline/hardware/formats.py
      - pipeline/hardware/treadmill.py
      - pipeline/stages/__init__.py
      - pipeline/stages/treadmill.py
    params:
      - gait
      - controller
      - sim
      - scene.contact
      - protocol
      - treadmill
    outs:
      - data/sim/treadmill

  ingest:
    cmd: >-
      .venv/bin/python -m pipeline.stages.ingest --logs data/raw/hardware data/sim/treadmill
      --out data/processed/hardware
    deps:
      - data/raw/hardware
      - data/sim/treadmill
      - robot
      - controller/__init__.py
      - controller/gait.py
      - pipeline/__init__.py
      - pipeline/analysis
      - pipeline/hardware/__init__.py
      - pipeline/hardware/formats.py
      - pipeline/hardware/ingest.py
      - pipeline/stages/__init__.py
      - pipeline/stages/ingest.py
      - pipeline/study/__init__.py
      - pipeline/study/design.py
      - pipeline/study/tables.py
    outs:
      - data/processed/hardware/runs.csv:
          cache: false
      - data/processed/hardware/strides.csv

  fig5:
    cmd: >-
      .venv/bin/python -m pipeline.stages.fig5 --params params.yaml --hardware data/processed/hardware
      --out reports/figures/fig5_treadmill.png
    deps:
      - data/processed/hardware/runs.csv
      - data/processed/hardware/strides.csv
      - robot
      - controller/__init__.py
      - controller/gait.py
      - controller/protocol.py
      - pipeline/__init__.py
      - pipeline/analysis
      - pipeline/report/__init__.py
      - pipeline/report/claims.py
      - pipeline/report/figures.py
      - pipeline/stages/__init__.py
      - pipeline/stages/fig5.py
      - pipeline/study/__init__.py
      - pipeline/study/design.py
      - pipeline/study/runs.py
      - pipeline/study/tables.py
    params:
      - gait
    plots:
      - reports/figures/fig5_treadmill.png:
          cache: false

  replicates:
    # the configurations the claims read, run with the replicate design, on each plant
    foreach:
      realistic: {sweep: data/sim/paper, out: data/sim/replicates}
      ideal: {sweep: data/sim/paper_ideal, out: data/sim/replicates_ideal}
    do:
      cmd: .venv/bin/python -m pipeline.stages.replicates --params params.yaml --sweep ${item.sweep} --plant ${key} --out ${item.out}
      deps:
        - ${item.sweep}/runs.csv
        - ${item.sweep}/strides.csv
        - robot
        - controller
        - pipeline/__init__.py
        - pipeline/sim
        - pipeline/study
        - pipeline/analysis
        - pipeline/report/__init__.py
        - pipeline/report/claims.py
        - pipeline/stages/__init__.py
        - pipeline/stages/replicates.py
      params:
        - speed
        - gait
        - controller
        - sim
        - scene
        - actuator
        - ideal_plant
        - protocol
        - sweep
        - energetics
        - faithful
        - replicates
      outs:
        - ${item.out}/runs:
            persist: true
        - ${item.out}/replicates.csv:
            cache: false
        - ${item.out}/intervals.csv:
            cache: false

  claims:
    cmd: >-
      .venv/bin/python -m pipeline.stages.claims --params params.yaml --sweep data/sim/paper
      --ideal data/sim/paper_ideal --ideal-replicates data/sim/replicates_ideal
      --paper-law data/sim/paper_law --replicates data/sim/replicates
      --hardware data/processed/hardware --out reports/claims.md --metrics reports/metrics.json
      --feasibility reports/feasibility.md --headline reports/headline.json --measures reports/measures.md
    deps:
      - data/processed/hardware/runs.csv
      - data/processed/hardware/strides.csv
      - data/sim/paper/runs.csv
      - data/sim/paper/strides.csv
      - data/sim/paper_ideal/runs.csv
      - data/sim/paper_ideal/strides.csv
      - data/sim/replicates_ideal/intervals.csv
      - data/sim/paper_law/runs.csv
      - data/sim/paper_law/strides.csv
      - data/sim/replicates/intervals.csv
      - robot
      - controller/__init__.py
      - controller/gait.py
      - pipeline/__init__.py
      - pipeline/analysis
      - pipeline/report/__init__.py
      - pipeline/report/anchor.py
      - pipeline/report/claims.py
      - pipeline/report/feasibility.py
      - pipeline/report/measures.py
      - pipeline/stages/__init__.py
      - pipeline/stages/claims.py
      - pipeline/study/__init__.py
      - pipeline/study/design.py
      - pipeline/study/tables.py
    params:
      - gait
    outs:
      - reports/claims.md:
          cache: false
      - reports/measures.md:
          cache: false
      - reports/measures.csv:
          cache: false
      - reports/feasibility.md:
          cache: false
      - reports/metrics.json:
          cache: false
    metrics:
      # few enough numbers for `dvc metrics show` in 120 columns; the rest in reports/metrics.json
      - reports/headline.json:
          cache: false

  recordings:
    cmd: >-
      .venv/bin/python -m pipeline.stages.recordings --params params.yaml --sweep data/sim/paper
      --out reports/recordings
    deps:
      - data/sim/paper/runs.csv
      - robot
      - controller/__init__.py
      - controller/gait.py
      - controller/protocol.py
      - pipeline/__init__.py
      - pipeline/analysis
      - pipeline/report/__init__.py
      - pipeline/report/recording.py
      - pipeline/stages/__init__.py
      - pipeline/stages/recordings.py
      - pipeline/study/__init__.py
      - pipeline/study/design.py
      - pipeline/study/runs.py
    params:
      - gait
      - sweep.power_speed
      - sweep.power_stride_durations
    outs:
      # the recordings' index; the .rrd files beside it are not hashed (the stage's docstring says why)
      - reports/recordings/index.json
