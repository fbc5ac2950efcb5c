# Local parallel runs: one worker per core (2 here).  loky reuses worker processes; every run builds
# its own model, controller and recording stream, so nothing leaks between jobs.
defaults:
  - joblib
n_jobs: 2
