"""Run protocol of the paper (section IV) and the failure criteria.

Phases, on the simulation clock:

``stand``   hold the nominal stand with the FixedStand joint PD (``stand_time`` s);
``ramp``    bound at the default gait while the commanded speed rises from ``start_speed`` to the
            target at ``ramp_acceleration`` m/s^2;
``hold``    keep the target speed at the default gait for ``hold_time`` s (a sweep can snapshot here);
``switch``  the gait moves to the gait under test over ``transition_strides`` strides (parameters
            interpolated, one gait per stride), starting at the next stride boundary;
``settle``  ``settle_strides`` strides of the gait under test, not recorded; a push (``push``, N s in the
            world's x and y) on the trunk over its first ``push_duration`` s, when given, tests that the
            gait recovers before the recording;
``record``  ``record_strides`` strides recorded, then ``done``.

A run fails, with the first reason found, when the trunk tilts beyond ``max_tilt`` from vertical, the
trunk origin drops below ``min_height``, a body other than a foot touches the ground, the speed over the
last ``speed_window`` s misses the command by more than ``speed_tolerance`` (relative, at least
``speed_tolerance_abs``) once the target is reached, the QP fails ``max_qp_failures`` ticks in a row,
or the state is not finite.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import field

from controller.gait import Gait
from robot.schema import integer, number, section

PHASES = ("stand", "ramp", "hold", "switch", "settle", "record", "done")


@section
class FailureCriteria:
    max_tilt_deg: number(gt=0.0, le=180.0, unit="deg") = 60.0  # trunk z axis from vertical
    min_height: number(ge=0.0, lt=1.0, unit="m") = 0.15  # trunk origin above ground
    speed_window: number(gt=0.0, le=60.0, unit="s") = 1.0
    speed_tolerance: number(gt=0.0, le=10.0) = 0.3  # relative to the commanded speed
    speed_tolerance_abs: number(ge=0.0, le=10.0, unit="m/s") = 0.2
    max_qp_failures: integer(ge=1, le=100000) = 10  # consecutive failed solves
    body_contact: bool = True  # a non-foot body touching the ground is a failure


@section
class ProtocolSettings:
    stand_time: number(ge=0.0, le=60.0, unit="s") = 0.5
    # Stride phase of the default gait at which bounding starts: 0.61 is the rear pair's mid-stance,
    # where the planned pitch rate is zero, as it is when the robot stands.
    start_phase: number(ge=0.0, lt=1.0) = 0.61
    start_speed: number(ge=0.0, le=4.0, unit="m/s") = 0.1
    ramp_acceleration: number(gt=0.0, le=20.0, unit="m/s^2") = 0.5
    hold_time: number(ge=0.0, le=600.0, unit="s") = 2.0
    # the gait under test is reached gradually over this many strides
    transition_strides: integer(ge=1, le=1000) = 5
    settle_strides: integer(ge=0, le=10000) = 10
    record_strides: integer(ge=1, le=10000) = 30
    ramp_gait: Gait = field(default_factory=Gait)  # the gait of the ramp to speed
    # an impulse on the trunk at the start of the settle phase, N s along the world's x and y, spread
    # evenly over push_duration s (a replicate's perturbation, ``pipeline.study.replicates``; 0: none)
    push: tuple[number(ge=-50.0, le=50.0, unit="N s"), number(ge=-50.0, le=50.0, unit="N s")] = (0.0, 0.0)
    push_duration: number(gt=0.0, le=1.0, unit="s") = 0.1
    failure: FailureCriteria = field(default_factory=FailureCriteria)


class Protocol:
    """Commanded speed and phase of one run.  Call ``update`` once per control tick."""

    def __init__(self, settings: ProtocolSettings, target_speed: float) -> None:
        if not (math.isfinite(target_speed) and target_speed > 0.0):
            raise ValueError(f"target speed must be > 0 m/s, got {target_speed}")
        self.s = settings
        self.target = target_speed
        self.phase = "stand"
        self.phase_start = 0.0
        self.first_stride: int | None = None

    @property
    def ramp_duration(self) -> float:
        return max(self.target - self.s.start_speed, 0.0) / self.s.ramp_acceleration

    def speed(self, t: float) -> float:
        """Commanded forward speed, m/s."""
        if self.phase == "stand":
            return 0.0
        if self.phase == "ramp":
            return min(self.target, self.s.start_speed + self.s.ramp_acceleration * (t - self.phase_start))
        return self.target

    def _enter(self, phase: str, t: float) -> None:
        self.phase, self.phase_start = phase, t

    def push_force(self, t: float) -> tuple[float, float]:
        """The push's force on the trunk at ``t`` (N, world x and y): the impulse over its duration from
        the start of the settle phase, else none."""
        if self.phase != "settle" or t - self.phase_start >= self.s.push_duration - 1e-9:
            return 0.0, 0.0
        px, py = self.s.push
        return px / self.s.push_duration, py / self.s.push_duration

    def switch_due(self, t: float) -> bool:
        """The hold ends at ``t``: this tick's ``update`` enters "switch"."""
        return self.phase == "hold" and t - self.phase_start >= self.s.hold_time - 1e-9

    def update(self, t: float, stride_count: int, gait_switched: bool) -> str:
        """Advance the phase.  ``stride_count``: strides started since bounding began (the controller's
        running count); ``gait_switched``: the gait under test has taken over."""
        s = self.s
        if self.phase == "stand" and t - self.phase_start >= s.stand_time - 1e-9:
            self._enter("ramp", t)
        elif self.phase == "ramp" and t - self.phase_start >= self.ramp_duration - 1e-9:
            self._enter("hold", t)
        elif self.switch_due(t):
            self._enter("switch", t)
        elif self.phase == "switch" and gait_switched:
            self._enter("settle", t)
            self.first_stride = stride_count
        elif self.phase == "settle" and stride_count - self.first_stride >= s.settle_strides:
            self._enter("record", t)
        elif self.phase == "record" and stride_count - self.first_stride >= s.settle_strides + s.record_strides:
            self._enter("done", t)
        return self.phase


class FailureMonitor:
    """Checks the failure criteria every tick; ``check`` returns a reason or None."""

    def __init__(self, criteria: FailureCriteria, control_dt: float) -> None:
        self.c = criteria
        self.window = deque(maxlen=max(1, round(criteria.speed_window / control_dt)))
        self._full = self.window.maxlen
        self._cos_tilt = math.cos(math.radians(criteria.max_tilt_deg))
        self._window_sum = 0.0  # of the speeds in the window
        self._ticks = 0

    def check(
        self,
        height: float,
        uprightness: float,
        forward_speed: float,
        finite: bool,
        body_contact: str,
        qp_failures_in_a_row: int,
        commanded_speed: float,
        speed_is_held: bool,
    ) -> str | None:
        """The first failure of this tick, or None, from the trunk's height (m), the z component of its
        z axis (the cosine of the tilt) and its forward speed (m/s, world x)."""
        c = self.c
        if not finite:
            return "non-finite state"
        if uprightness < self._cos_tilt:
            return f"tilt beyond {c.max_tilt_deg:.0f} deg"
        if height < c.min_height:
            return f"trunk below {c.min_height} m"
        if body_contact and c.body_contact:
            return f"{body_contact} touched the ground"
        if qp_failures_in_a_row >= c.max_qp_failures:
            return f"QP failed {qp_failures_in_a_row} ticks in a row"
        window, full = self.window, self._full
        forward_speed = float(forward_speed)
        if len(window) == full:
            self._window_sum -= window[0]
        window.append(forward_speed)
        self._window_sum += forward_speed
        if speed_is_held and len(window) == full:
            # the running sum, re-added exactly every window so that rounding cannot accumulate
            self._ticks += 1
            if self._ticks % full == 0:
                self._window_sum = math.fsum(window)
            mean = self._window_sum / full
            tol = max(c.speed_tolerance * commanded_speed, c.speed_tolerance_abs)
            if abs(mean - commanded_speed) > tol:
                return f"speed not held ({mean:.2f} m/s over {c.speed_window} s, commanded {commanded_speed})"
        return None
