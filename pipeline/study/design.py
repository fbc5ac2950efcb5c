"""The study's designs: value grids and the paper's one-at-a-time sweep (``SweepSpec``), the configuration
sections the report stages read beside the gait (kept apart from the simulator's schema so that they
import only this)."""

from __future__ import annotations

from typing import Literal

from controller.gait import StrideDuration
from robot.schema import integer, number, section

Speed = number(gt=0.0, lt=4.0, unit="m/s")

#: the paper's feasible ranges at each speed (section IV.A: where its robot bounded), per gait parameter
#: (low, high); the faithful-run target of the reference controller is stated over these
PAPER_RANGES: dict[float, dict[str, tuple[float, float]]] = {
    0.5: {"duty_factor": (0.16, 0.68), "phase_shift": (0.32, 0.68), "stride_duration": (0.14, 0.34)},
    1.5: {"duty_factor": (0.18, 0.60), "phase_shift": (0.36, 0.68), "stride_duration": (0.14, 0.34)},
    2.5: {"duty_factor": (0.14, 0.50), "phase_shift": (0.44, 0.52), "stride_duration": (0.14, 0.34)},
}


def in_paper_range(speed: float, parameter: str, value: float) -> bool | None:
    """Whether ``value`` of ``parameter`` lies in the paper's feasible range at ``speed`` (None: the paper
    has no range at that speed)."""
    ranges = PAPER_RANGES.get(round(speed, 6))
    if ranges is None:
        return None
    low, high = ranges[parameter]
    return low - 1e-9 <= value <= high + 1e-9


@section
class Grid:
    """Values start, start + step, ... stop (inclusive), rounded to 1e-6."""

    start: number(ge=0.0, le=10.0)
    stop: number(ge=0.0, le=10.0)
    step: number(gt=0.0, le=10.0)

    def __post_init__(self) -> None:
        if self.stop < self.start:
            raise ValueError(f"needs start <= stop, got start {self.start}, stop {self.stop}")

    @property
    def values(self) -> list[float]:
        n = round((self.stop - self.start) / self.step)
        return [round(self.start + self.step * i, 6) for i in range(n + 1)]


@section
class SweepSpec:
    """The paper's simulation sweeps (section IV.A): at each speed, duty factor, phase shift and stride
    duration varied one at a time around the configuration's gait."""

    speeds: tuple[Speed, ...] = (0.5, 1.5, 2.5)
    # the paper's ranges (gamma 0.14-0.70, phi 0.30-0.70, T 0.14-0.40 s) extended so that an observed
    # failure closes each boundary of the faithful region
    duty_factor: Grid | None = Grid(0.14, 0.84, 0.02)
    phase_shift: Grid | None = Grid(0.20, 0.80, 0.02)
    stride_duration: Grid | None = Grid(0.14, 0.44, 0.02)
    workers: integer(ge=1, le=512) = 2  # worker processes of the sweep stage
    # where the sweeps' runs go: "local" (the worker processes here), "slurm" (a SLURM job array through
    # submitit, with conf/hydra/launcher/cluster.yaml's settings: partition, account, time, memory), or
    # "submitit_local" (that code path on this machine)
    launcher: Literal["local", "slurm", "submitit_local"] = "local"
    # per-tick logs kept for: "figures" (the runs Figs. 1 and 4 read), "all", or "none"
    keep_logs: Literal["figures", "all", "none"] = "figures"
    # runs of Fig. 4 (absolute joint power over one stride): speed and stride durations
    power_speed: Speed = 0.5
    power_stride_durations: tuple[StrideDuration, ...] = (0.14, 0.24, 0.36)

    def __post_init__(self) -> None:
        # an empty design would be a sweep of no runs, whose clean-up removes every run folder there
        if not self.speeds:
            raise ValueError("speeds must hold at least one speed, got []")
        if not self.power_stride_durations:
            raise ValueError("power_stride_durations must hold at least one stride duration, got []")
