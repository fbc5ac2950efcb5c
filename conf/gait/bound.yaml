# The gait under test: the paper's bound with two flight phases (paper defaults).
duty_factor: 0.22  # gamma, stance time / stride time, in (0, 1)
phase_shift: 0.5  # phi, rear touchdown to next front touchdown / stride time, in (0, 1)
stride_duration: 0.22  # T, s, a whole number of control ticks
