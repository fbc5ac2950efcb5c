# The paper's simulation sweeps (section IV.A), one parameter at a time around the default gait at 0.5,
# 1.5 and 2.5 m/s: the defaults of pipeline/study/design.py SweepSpec (gamma 0.14-0.84, phi 0.20-0.80,
# T 0.14-0.44 s in steps of 0.02: the paper's ranges, gamma 0.14-0.70, phi 0.30-0.70, T 0.14-0.40 s,
# extended so that each boundary of the faithful region is closed by an observed failure).
