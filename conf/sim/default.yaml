# MuJoCo physics step (s, at most 0.0005) and the control tick (s, a multiple of it).
timestep: 0.0005
control_dt: 0.002
latency_ticks: 1  # command latency, control ticks (the authors' loop: 1)
contact_threshold: 1.0  # N: a foot sensor above this reads "in contact"
