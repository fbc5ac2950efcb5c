"""The trajectory library's settings (``trajopt`` in conf/ and params.yaml; trajopt/dvc.yaml, pipeline/trajopt/)."""

from __future__ import annotations

from dataclasses import field
from typing import Literal

import numpy as np

from controller.gait import Gait
from robot.schema import integer, number, section

Measure = Literal["cot", "cot_positive", "cot_electrical"]


@section
class TrajectoryGait:
    """A gait of the library: the contact sequence of this gait of the study (``controller.gait.Gait``;
    its timing fixes only the order of the phases, whose durations the programme frees), and the first
    guess's stride duration (s), split as this timing splits it."""

    gait: Gait
    stride_guess: number(ge=0.05, le=2.0, unit="s") = 0.3


def _gaits() -> dict[str, TrajectoryGait]:
    return {
        # the paper's bound: front pair, flight, rear pair, flight
        "bound": TrajectoryGait(Gait(0.22, 0.50, 0.30, "bound"), 0.25),
        # the bound without flight: all four down between the pairs' stances
        "bound_no_flight": TrajectoryGait(Gait(0.60, 0.50, 0.30, "bound"), 0.3),
        "pronk": TrajectoryGait(Gait(0.40, 0.50, 0.30, "pronk"), 0.25),
        # the trot and the pace with a flight between their pairs' stances
        "trot": TrajectoryGait(Gait(0.40, 0.50, 0.30, "trot"), 0.3),
        "pace": TrajectoryGait(Gait(0.40, 0.50, 0.30, "pace"), 0.3),
        # ... and without: all four down between the pairs' stances (the map's trot and pace at low speed,
        # duty factors above 0.5)
        "trot_no_flight": TrajectoryGait(Gait(0.60, 0.50, 0.30, "trot"), 0.3),
        "pace_no_flight": TrajectoryGait(Gait(0.60, 0.50, 0.30, "pace"), 0.3),
        # a transverse gallop: FR, both front, FL, flight, RR, both rear, RL, flight
        "gallop": TrajectoryGait(Gait(0.30, 0.50, 0.30, "gallop", 0.1), 0.3),
        # a lateral-sequence walk: three feet and two feet down in turn
        "walk": TrajectoryGait(Gait(0.60, 0.50, 0.40, "walk", 0.25), 0.5),
    }


Gains = tuple[number(ge=0.0), number(ge=0.0), number(ge=0.0)]


@section
class TrackingSettings:
    """The closed loop that tracks a stride of the library in MuJoCo (pipeline/trajopt/track.py): which
    strides, the controller's gains and the run's length.  Gains per world axis (x, y, z)."""

    gaits: tuple[str, ...] = ("bound", "trot", "trot_no_flight")
    speeds: tuple[number(gt=0.0, le=5.0, unit="m/s"), ...] = (0.5, 1.5, 2.5)
    measure: Measure = "cot_electrical"  # the library's strides of this measure are tracked
    kp_joint: number(ge=0.0, le=1000.0, unit="N m/rad") = 60.0
    kd_joint: number(ge=0.0, le=100.0, unit="N m s/rad") = 2.0
    # the trunk's position and velocity errors as a force through the feet down (N/m, N s/m).  Forward, the
    # speed is held and the distance weakly (x: 50 N/m, an integral of the speed error), so that a deficit
    # of speed the damping alone leaves (the plant losing energy the trajectory does not) cannot accumulate
    kp_position: Gains = (50.0, 400.0, 3000.0)
    kd_position: Gains = (150.0, 100.0, 300.0)
    # the trunk's attitude and rate errors as a moment (N m/rad, N m s/rad)
    kp_attitude: Gains = (1000.0, 1200.0, 100.0)
    kd_attitude: Gains = (40.0, 40.0, 8.0)
    # damping of the least-squares share of the wrench among the feet down (relative to the grasp map's scale)
    regularisation: number(gt=0.0, le=1.0) = 1e-3
    # s: a swinging foot lands this much further forward per m/s the trunk runs ahead of the reference,
    # scheduled over the stride's speed: (speed m/s, gain s) pairs in rising speed, linear between them and
    # constant beyond.  The electrical bound keeps its timing at 0.3-0.4 s at 0.5 m/s (a shoulder meets the
    # ground below 0.25), at 0.1-0.25 s at 1.5 m/s (at 0.3 it alternates long and short strides) and at
    # 0.0-0.15 s at 2.5 m/s (it falls at 0.2); the trot at every gain tried: 0.25-0.45 s at 0.5 m/s, 0.15-0.3 s
    # at 1.5 m/s, 0.0-0.3 s at 2.5 m/s (docs/trajectory_optimum.md)
    foot_placement: tuple[tuple[number(gt=0.0, le=5.0, unit="m/s"), number(ge=0.0, le=1.0, unit="s")], ...] = (
        (0.5, 0.35),
        (1.5, 0.25),
        (2.5, 0.125),
    )
    # s: ... and this much further sideways per m/s of the lateral velocity error (the trot falls at 0.1)
    foot_placement_sideways: number(ge=0.0, le=1.0, unit="s") = 0.3
    # ... and this much further per metre the trunk is off the reference sideways, in a stride that stands on
    # two feet not side by side (a diagonal or one side's pair), which cannot resist a roll about their line
    lateral_placement: number(ge=0.0, le=10.0) = 0.5
    # N m: each joint's command, its PD at the tick's state included, kept this far inside the actuator's
    # torque limit (a controller that respects the limit, not one that leans on the clamp)
    torque_margin: number(ge=0.0, le=10.0, unit="N m") = 0.5
    settle_strides: integer(ge=0, le=1000) = 10
    record_strides: integer(ge=1, le=1000) = 30

    def __post_init__(self) -> None:
        speeds = [speed for speed, _ in self.foot_placement]
        if not speeds or any(b <= a for a, b in zip(speeds[:-1], speeds[1:], strict=True)):
            raise ValueError(
                f"trajopt.tracking.foot_placement: its speeds must rise and there must be one, got {speeds}"
            )

    def forward_placement(self, speed: float) -> float:
        """s per m/s: ``foot_placement``'s forward gain at a stride's ``speed`` (m/s)."""
        speeds, gains = zip(*self.foot_placement, strict=True)
        return float(np.interp(speed, speeds, gains))


Range = tuple[number(ge=-10.0, le=10.0), number(ge=-10.0, le=10.0)]


@section
class AnchorModel:
    """The anchor's choices (DLARlab/EnergyOptimalGaitSelection's ``getBounds.m`` and phase constraints,
    docs/trajectory_optimum.md), imposed on this library's bound and pronk for the comparison with its
    numbers (pipeline/report/anchor.py): ideal torque sources, a planar stride (lateral position, yaw, roll
    and hip abduction at zero) and the terms below."""

    gaits: tuple[str, ...] = ("bound", "pronk", "bound_no_flight")
    speeds: tuple[number(gt=0.0, le=5.0, unit="m/s"), ...] = (0.5, 1.5, 2.5)
    pitch: number(gt=0.0, le=1.5, unit="rad") = 0.0873  # |trunk pitch| at most: 5 degrees
    phase_min: number(gt=0.0, le=1.0, unit="s") = 0.05  # every phase's shortest
    # each swing's middle ``clearance_share`` of nodes at least this high (its lowest point above the ground)
    clearance: number(ge=0.0, le=0.2, unit="m") = 0.03
    clearance_share: number(ge=0.0, le=1.0) = 0.5
    # a foot down's calf joint: -110 to -70 degrees
    stance_calf: Range = (-1.9199, -1.2217)
    # a landing foot's centre at the node before touchdown: |horizontal velocity| at most, vertical within
    landing_horizontal: number(ge=0.0, le=10.0, unit="m/s") = 0.1
    landing_vertical: Range = (-2.0, -0.01)
    # m: the trunk origin's lowest height, the programme's floor alone (the anchor's library has no fall test)
    trunk_min: number(ge=0.0, le=0.5, unit="m") = 0.08

    def __post_init__(self) -> None:
        for name, (lower, upper) in (("stance_calf", self.stance_calf), ("landing_vertical", self.landing_vertical)):
            if not lower < upper:
                raise ValueError(f"trajopt.anchor.{name}: lower {lower} must be below upper {upper}")


@section
class TrajectoryDesign:
    """The energy-optimal stride of every gait of ``gaits`` at every speed of ``speeds``, for every
    measure of ``measures``, on the study's actuator (``actuator`` in params.yaml; pipeline/trajopt/
    problem.py says what is modelled).  Each gait's strides are solved in a chain: from the slowest speed
    up, each warm-started from the cheapest stride below (the slowest, and with ``cold_every_speed`` every
    speed, also from ``cold_guesses``), then down again, each from the cheapest stride above; a speed's
    stride is the cheapest accepted one of all its solves."""

    speeds: tuple[number(gt=0.0, le=5.0, unit="m/s"), ...] = (
        0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.0,
    )  # fmt: skip
    gaits: tuple[str, ...] = (
        "bound", "bound_no_flight", "pronk", "trot", "trot_no_flight", "pace", "pace_no_flight", "gallop", "walk",
    )  # fmt: skip
    # what each gait of ``gaits`` is: its contact sequence and first guess
    sequences: dict[str, TrajectoryGait] = field(default_factory=_gaits)
    measures: tuple[Measure, ...] = ("cot", "cot_electrical")
    friction: number(gt=0.0, le=2.0) = 0.6  # the ground's (the simulation's foot friction, robot.model)
    # per phase: 8 nodes 20 ms apart left the bound at 0.5 m/s 0.05-0.06 rad off its integration
    # (docs/trajectory_optimum.md)
    nodes: integer(ge=3, le=40) = 10
    # W: |x| is optimised as sqrt(x^2 + e^2) - e and max(x, 0) as (x + sqrt(x^2 + e^2)) / 2
    smoothing: number(gt=0.0, le=100.0, unit="W") = 0.1
    friction_smoothing: number(gt=0.0, le=10.0, unit="rad/s") = 0.1  # the Coulomb friction's sign
    # m: the step of every swing, the gait map's clearance (``gait_map.clearance``)
    clearance: number(ge=0.0, le=0.2, unit="m") = 0.03
    # true: every swing node's foot at least clearance (1 - cos 2 pi x) / 2 above the ground at the swing's
    # time fraction x, the gait map's swing law as a floor; false: the middle node alone at ``clearance``
    swing_profile: bool = True
    phase_min: number(gt=0.0, le=1.0, unit="s") = 0.01
    phase_max: number(gt=0.0, le=2.0, unit="s") = 0.6
    # a flight's shortest duration where longer than ``phase_min``.  The faithful test merges a foot's
    # lift-offs shorter than 10 ms into its stance (pipeline/analysis/gait.py, ``chatter_gap``), so a
    # tracked stride's flights at 10 ms are ones it may not see (docs/trajectory_optimum.md)
    flight_min: number(ge=0.0, le=1.0, unit="s") = 0.025
    # the longest interval between two nodes (a phase lasts at most this x (nodes - 1)): collocation holds
    # the dynamics at the nodes only, and wider intervals let a stride cheat between them
    max_step: number(gt=0.0, le=0.2, unit="s") = 0.016
    pitch_limit: number(gt=0.0, le=1.5, unit="rad") = 0.6  # |trunk pitch| and |roll|, and |yaw|
    # m: the trunk origin kept this far above the study's fall height (``protocol.failure.min_height``) at
    # every node, so that a solved stride is not a fall by the test its tracking is judged by
    trunk_margin: number(ge=0.0, le=0.3, unit="m") = 0.02
    # m: every collision body but the feet (trunk, hips, thighs, calves) this far above the ground at every
    # node; the fall test fails a run on any of them touching it
    body_clearance: number(ge=0.0, le=0.1, unit="m") = 0.005
    # the stride guesses of the chain's first, cold solve, as fractions of the gait's ``stride_guess``
    cold_guesses: tuple[number(gt=0.0, le=10.0), ...] = (1.0, 1.6)
    # true: the cold guesses at every speed too, and the chain goes on from the cheapest stride of each
    # speed (the warm starts alone can keep a chain in a poor local optimum)
    cold_every_speed: bool = True
    # IPOPT's iteration limit: the costliest strides (the trot at 2.5 m/s from a cold guess) need more than 1500
    max_iter: integer(ge=10, le=100000) = 3000
    tol: number(gt=0.0, le=1.0) = 1e-6
    # A stride is accepted when IPOPT converged and Pinocchio's independent integration of each phase
    # stays within these of the solved nodes (pipeline/trajopt/check.py)
    check_position: number(gt=0.0, le=1.0, unit="m") = 0.002
    check_angle: number(gt=0.0, le=1.0, unit="rad") = 0.05
    check_foot: number(gt=0.0, le=1.0, unit="m") = 0.002
    check_force: number(gt=0.0, le=100.0, unit="N") = 0.1  # the friction cone's and the push's violation
    # The smoothing's effect: these gaits at these speeds solved again with the smoothing x and / this
    smoothing_gaits: tuple[str, ...] = ("bound", "trot")
    smoothing_speeds: tuple[number(gt=0.0, le=5.0, unit="m/s"), ...] = (1.5,)
    smoothing_factor: number(gt=1.0, le=1000.0) = 10.0
    # the anchor's model, for the comparison with its numbers
    anchor: AnchorModel = field(default_factory=AnchorModel)
    # rad or m/s: the worst violation of a solved stride's optional terms (the anchor's) that is accepted
    check_terms: number(gt=0.0, le=1.0) = 1e-3
    workers: integer(ge=1, le=512) = 2
    tracking: TrackingSettings = field(default_factory=TrackingSettings)

    def __post_init__(self) -> None:
        if not self.phase_min < self.phase_max:
            raise ValueError(f"phase_min {self.phase_min} s must be below phase_max {self.phase_max} s")
        for name in self.gaits:
            if name not in self.sequences:
                raise ValueError(f"gait {name!r} has no entry in trajopt.sequences ({', '.join(self.sequences)})")
        for name in (*self.smoothing_gaits, *self.anchor.gaits):
            if name not in self.sequences:
                raise ValueError(f"{name!r} is not a gait of trajopt.sequences ({', '.join(self.sequences)})")
        for name in self.tracking.gaits:
            if name not in self.gaits:
                raise ValueError(f"trajopt.tracking.gaits: {name!r} is not a gait of trajopt.gaits")
        for v in self.tracking.speeds:
            if v not in self.speeds:
                raise ValueError(f"trajopt.tracking.speeds: {v} m/s is not a speed of trajopt.speeds")
        if self.tracking.measure not in self.measures:
            raise ValueError(f"trajopt.tracking.measure {self.tracking.measure!r} is not one of trajopt.measures")
        if list(self.speeds) != sorted(set(self.speeds)):
            raise ValueError(f"speeds must increase, without repeats: {list(self.speeds)}")
