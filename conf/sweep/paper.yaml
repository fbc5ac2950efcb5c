# The paper's simulation sweeps (section IV.A): at each speed, duty factor, phase shift and stride
# duration varied one at a time around the gait of conf/gait (the paper's defaults), steps of 0.02.
speeds: [0.5, 1.5, 2.5]
duty_factor: {start: 0.14, stop: 0.70, step: 0.02}
phase_shift: {start: 0.30, stop: 0.70, step: 0.02}
stride_duration: {start: 0.14, stop: 0.40, step: 0.02}
workers: 2  # worker processes of the sweep stage
# per-tick logs kept for: "figures" (the runs Figs. 1 and 4 read), "all", or "none"
keep_logs: figures
# runs of Fig. 4 (absolute joint power over one stride): speed and stride durations
power_speed: 0.5
power_stride_durations: [0.14, 0.24, 0.36]
