"""Periodic gait scheduler: per-leg duty factor and phase offset plus the stride duration T.

The general form (paper section II.B) needs 8 + 1 numbers.  The bound the paper studies is a special case:
legs of a pair move together, one duty factor gamma for all legs and one phase shift phi, defined as the
time from the rear pair's touchdown to the front pair's next touchdown, as a fraction of T (the paper's
Fig. 2).  With the front pair as the reference (offset 0), the rear pair's offset is b = 1 - phi; the
flight phases last (1 - phi - gamma) T after front lift-off and (phi - gamma) T after rear lift-off, so
two flight phases exist only when gamma < min(phi, 1 - phi).

Time is the simulation clock, s.  A leg with offset o touches down at t = t0 + (o + k) T and lifts off
gamma T later.  Stride k starts at the reference leg's k-th touchdown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from robot.constants import LEGS


class GaitParameterError(ValueError):
    """A gait parameter outside its allowed range."""


@dataclass(frozen=True)
class PeriodicGait:
    """A periodic gait.  ``duty_factors`` and ``offsets`` per leg (FR, FL, RR, RL), fractions of T;
    ``stride_duration`` T, s.  ``control_dt`` (s), when given, requires T to be a whole number of
    control ticks, so that every stride has the same number of ticks."""

    duty_factors: tuple[float, float, float, float]
    offsets: tuple[float, float, float, float]
    stride_duration: float
    control_dt: float | None = None

    def __post_init__(self) -> None:
        if len(self.duty_factors) != 4 or len(self.offsets) != 4:
            raise GaitParameterError("duty_factors and offsets need one value per leg (FR, FL, RR, RL)")
        for leg, d in zip(LEGS, self.duty_factors, strict=True):
            if not (math.isfinite(d) and 0.0 < d < 1.0):
                raise GaitParameterError(f"duty factor of {leg} must be in (0, 1), got {d}")
        for leg, o in zip(LEGS, self.offsets, strict=True):
            if not (math.isfinite(o) and 0.0 <= o < 1.0):
                raise GaitParameterError(f"phase offset of {leg} must be in [0, 1), got {o}")
        T = self.stride_duration
        if not (math.isfinite(T) and T > 0.0):
            raise GaitParameterError(f"stride_duration must be > 0 s, got {T}")
        if self.control_dt is not None:
            ticks = T / self.control_dt
            if abs(ticks - round(ticks)) > 1e-6:
                raise GaitParameterError(
                    f"stride_duration {T} s is not a whole number of control ticks of "
                    f"{self.control_dt} s (nearest: {round(ticks) * self.control_dt:.4g} s)"
                )

    @property
    def stance_durations(self) -> tuple[float, ...]:
        """Stance duration of each leg, s."""
        return tuple(d * self.stride_duration for d in self.duty_factors)

    @property
    def swing_durations(self) -> tuple[float, ...]:
        """Swing duration of each leg, s."""
        return tuple((1.0 - d) * self.stride_duration for d in self.duty_factors)

    def leg_state(self, leg: int, t: float) -> tuple[bool, float]:
        """(scheduled contact, phase in [0, 1) within the current stance or swing) of ``leg`` at gait
        time ``t`` (s since the gait started)."""
        u = (t / self.stride_duration - self.offsets[leg]) % 1.0
        d = self.duty_factors[leg]
        if u < d:
            return True, u / d
        return False, (u - d) / (1.0 - d)

    def time_in_stance(self, leg: int, t: float) -> float:
        """Time since ``leg``'s last scheduled touchdown, s (meaningful while in stance)."""
        u = (t / self.stride_duration - self.offsets[leg]) % 1.0
        return u * self.stride_duration

    def stride_index(self, t: float) -> int:
        """Index of the stride containing gait time ``t`` (stride k starts at the k-th touchdown of the
        reference leg, leg 0)."""
        return math.floor((t / self.stride_duration - self.offsets[0]) + 1e-9)

    def stride_phase(self, t: float) -> float:
        """Fraction of the current stride elapsed since the reference leg's touchdown, in [0, 1)."""
        return (t / self.stride_duration - self.offsets[0] + 1e-9) % 1.0

    def flight_phases(self) -> list[tuple[float, float]]:
        """Intervals of one stride (fractions of T from the reference touchdown) with all feet off the
        ground, in time order."""
        events = []
        for leg in range(4):
            start = (self.offsets[leg] - self.offsets[0]) % 1.0
            events.append((start, start + self.duty_factors[leg]))
        covered = []
        for a, b in events:
            covered.append((a, min(b, 1.0)))
            if b > 1.0:
                covered.append((0.0, b - 1.0))
        covered.sort()
        flights, cursor = [], 0.0
        for a, b in covered:
            if a > cursor + 1e-12:
                flights.append((cursor, a))
            cursor = max(cursor, b)
        if cursor < 1.0 - 1e-12:
            flights.append((cursor, 1.0))
        return flights


@dataclass(frozen=True)
class BoundingGait:
    """The paper's bound: duty factor gamma, phase shift phi (rear touchdown to next front touchdown,
    fraction of T) and stride duration T (s)."""

    duty_factor: float
    phase_shift: float
    stride_duration: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.duty_factor) and 0.0 < self.duty_factor < 1.0):
            raise GaitParameterError(f"duty_factor must be in (0, 1), got {self.duty_factor}")
        if not (math.isfinite(self.phase_shift) and 0.0 < self.phase_shift < 1.0):
            raise GaitParameterError(f"phase_shift must be in (0, 1), got {self.phase_shift}")
        if not (math.isfinite(self.stride_duration) and self.stride_duration > 0.0):
            raise GaitParameterError(f"stride_duration must be > 0 s, got {self.stride_duration}")

    def periodic(self, control_dt: float | None = None) -> PeriodicGait:
        rear = 1.0 - self.phase_shift
        return PeriodicGait(
            duty_factors=(self.duty_factor,) * 4,
            offsets=(0.0, 0.0, rear, rear),
            stride_duration=self.stride_duration,
            control_dt=control_dt,
        )

    def transition_to(self, other: BoundingGait, strides: int, control_dt: float) -> list[PeriodicGait]:
        """Gaits for a gradual change from this gait to ``other`` over ``strides`` strides: duty factor,
        phase shift and stride duration interpolated linearly, T rounded to whole control ticks; the
        last one is ``other``."""
        if strides < 1:
            raise GaitParameterError(f"a transition needs at least 1 stride, got {strides}")
        out = []
        for k in range(1, strides + 1):
            w = k / strides
            T = (1 - w) * self.stride_duration + w * other.stride_duration
            T = max(round(T / control_dt), 1) * control_dt
            g = BoundingGait(
                (1 - w) * self.duty_factor + w * other.duty_factor,
                (1 - w) * self.phase_shift + w * other.phase_shift,
                T if k < strides else other.stride_duration,
            )
            out.append(g.periodic(control_dt))
        return out

    @property
    def flight_after_front(self) -> float:
        """Flight duration after the front pair lifts off, s (negative: double support instead)."""
        return (1.0 - self.phase_shift - self.duty_factor) * self.stride_duration

    @property
    def flight_after_rear(self) -> float:
        """Flight duration after the rear pair lifts off, s (negative: double support instead)."""
        return (self.phase_shift - self.duty_factor) * self.stride_duration

    @property
    def has_two_flights(self) -> bool:
        return self.duty_factor < min(self.phase_shift, 1.0 - self.phase_shift)
