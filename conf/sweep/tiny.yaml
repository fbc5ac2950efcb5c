# @package _global_
# A tiny study for tests and quick checks, one word (sweep=tiny, or dvc exp run -S sweep=tiny): two values
# per parameter at one speed, short runs (a short hold and settle, 4 recorded strides), and a treadmill
# sweep of two stride durations.  Its numbers are a check of the machinery, not of the robot.
sweep:
  speeds: [0.5]
  duty_factor: {start: 0.22, stop: 0.24, step: 0.02}
  phase_shift: {start: 0.50, stop: 0.50, step: 0.02}
  stride_duration: {start: 0.22, stop: 0.24, step: 0.02}
  power_speed: 0.5
  power_stride_durations: [0.22, 0.24]
protocol:
  hold_time: 0.4
  transition_strides: 2
  settle_strides: 2
  record_strides: 4
treadmill:
  duty_factor: {start: 0.22, stop: 0.22}
  phase_shift: {start: 0.50, stop: 0.50}
  stride_duration: {start: 0.22, stop: 0.26}
