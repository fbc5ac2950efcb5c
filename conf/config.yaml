# Hydra primary config. params.yaml is this config composed (kept in step by a test).
defaults:
  - sim: default
  - _self_
