# A tiny sweep for tests and quick checks: two values per parameter at one speed, few strides.
speeds: [0.5]
duty_factor: {start: 0.22, stop: 0.24, step: 0.02}
phase_shift: {start: 0.50, stop: 0.50, step: 0.02}
stride_duration: {start: 0.22, stop: 0.24, step: 0.02}
power_speed: 0.5
power_stride_durations: [0.22, 0.24]
