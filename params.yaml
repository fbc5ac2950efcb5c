sim:
  timestep: 0.0005
  control_dt: 0.002
