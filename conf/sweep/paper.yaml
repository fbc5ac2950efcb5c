# The paper's simulation sweeps (section IV.A): the defaults of pipeline/study/config.py SweepSpec
# (gamma 0.14-0.70, phi 0.30-0.70, T 0.14-0.40 s in steps of 0.02 at 0.5, 1.5, 2.5 m/s).
