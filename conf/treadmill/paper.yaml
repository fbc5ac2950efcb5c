# The paper's hardware tests (section IV.C) simulated: a treadmill at 0.5 m/s, the gait parameters varied
# one at a time around conf/gait, with the actuator model below (pipeline/plant.py, sources in
# conf/actuator/motor.yaml).  Steps of 0.04 (the ground sweep's 0.02 would double the cost).
speed: 0.5
duty_factor: {start: 0.14, stop: 0.70, step: 0.04}
phase_shift: {start: 0.30, stop: 0.70, step: 0.04}
stride_duration: {start: 0.14, stop: 0.38, step: 0.04}
workers: 2
actuator:
  coulomb_friction: 0.2
  viscous_damping: 0.01
  rotor_inertia: 0.01
  knee_speed: 10.0
  max_speed: 21.0
  torque_noise: 0.2
  seed: 0
