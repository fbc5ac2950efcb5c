"""Many runs: the configuration schema, run folders, sweeps and their aggregated tables."""


class MachineError(RuntimeError):
    """Work stopped by a fault of the machine (a full disk, no memory, a file that cannot be read or
    written), not of the robot: nothing of the run it stopped is kept, and the work resumes from its
    complete runs once the fault is gone."""
