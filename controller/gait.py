"""Periodic gait scheduler: per-leg duty factor and phase offset plus the stride duration T.

The general form (paper section II.B) needs 8 + 1 numbers.  The bound the paper studies is a special case:
legs of a pair move together, one duty factor gamma for all legs and one phase shift phi, defined as the
time from the rear pair's touchdown to the front pair's next touchdown, as a fraction of T (the paper's
Fig. 2).  With the front pair as the reference (offset 0), the rear pair's offset is b = 1 - phi; the
flight phases last (1 - phi - gamma) T after front lift-off and (phi - gamma) T after rear lift-off, so
two flight phases exist only when gamma < min(phi, 1 - phi).

Time is the simulation clock, s.  A leg with offset o touches down at t = t0 + (o + k) T and lifts off
gamma T later.  Stride k starts at the reference leg's k-th touchdown.

The schedule is one compiled law (``leg_phase``, ``stride_index``, ``stride_phase``), evaluated per
tick by ``gait_phase`` into the controller's tick record and by the methods of ``PeriodicGait``.
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import Literal

import numpy as np
from numba import njit

from robot.constants import LEGS
from robot.schema import Fraction, number, section

_jit = njit(cache=True)

#: the per-tick form of a gait: stride duration (s), per-leg phase offsets and duty factors (fractions)
#: a periodic gait as the compiled tick reads it; ``support``: the fraction of the stride with a foot down
GAIT = np.dtype([("stride_duration", "f8"), ("offsets", "f8", 4), ("duty", "f8", 4), ("support", "f8")])

Offset = number(ge=0.0, lt=1.0)
StrideDuration = number(ge=0.05, le=2.0, unit="s")


class GaitParameterError(ValueError):
    """A gait parameter outside its allowed range."""


# --- the law ---------------------------------------------------------------------------------------------


@_jit
def leg_phase(t: float, stride_duration: float, offset: float, duty: float) -> tuple[bool, float]:
    """(scheduled contact, phase in [0, 1) within the current stance or swing) of a leg with phase
    ``offset`` and duty factor ``duty`` at gait time ``t`` (s)."""
    u = (t / stride_duration - offset) % 1.0
    if u < duty:
        return True, u / duty
    return False, (u - duty) / (1.0 - duty)


@_jit
def time_in_stance(t: float, stride_duration: float, offset: float) -> float:
    """Time since the leg's last scheduled touchdown, s (meaningful while in stance)."""
    return ((t / stride_duration - offset) % 1.0) * stride_duration


@_jit
def stride_index(t: float, stride_duration: float, offset0: float) -> int:
    """Index of the stride containing gait time ``t`` (stride k starts at the k-th touchdown of the
    reference leg, offset ``offset0``)."""
    return math.floor((t / stride_duration - offset0) + 1e-9)


@_jit
def stride_phase(t: float, stride_duration: float, offset0: float) -> float:
    """Fraction of the current stride elapsed since the reference leg's touchdown, in [0, 1)."""
    return (t / stride_duration - offset0 + 1e-9) % 1.0


@_jit
def gait_phase(gait: np.ndarray, t: float, tick: np.ndarray) -> int:
    """Step 1 of a control tick: the scheduled contact and phase of every leg at gait time ``t`` into
    ``tick`` (its ``contact``, ``leg_phase`` and ``stride_phase``).  ``gait``: a ``GAIT`` record.
    Returns the contacts as bits (1 << leg set: in stance)."""
    g, out = gait[0], tick[0]
    mask = 0
    for leg in range(4):
        c, ph = leg_phase(t, g.stride_duration, g.offsets[leg], g.duty[leg])
        out.contact[leg] = 1 if c else 0
        out.leg_phase[leg] = ph
        if c:
            mask |= 1 << leg
    out.stride_phase = stride_phase(t, g.stride_duration, g.offsets[0])
    return mask


# --- the gaits -------------------------------------------------------------------------------------------


@section
class PeriodicGait:
    """A periodic gait.  ``duty_factors`` and ``offsets`` per leg (FR, FL, RR, RL), fractions of T;
    ``stride_duration`` T, s.  ``control_dt`` (s), when given, requires T to be a whole number of
    control ticks, so that every stride has the same number of ticks."""

    duty_factors: tuple[Fraction, Fraction, Fraction, Fraction]
    offsets: tuple[Offset, Offset, Offset, Offset]
    stride_duration: StrideDuration
    control_dt: number(gt=0.0, unit="s") | None = None

    def __post_init__(self) -> None:
        if self.control_dt is not None:
            T = self.stride_duration
            ticks = T / self.control_dt
            if abs(ticks - round(ticks)) > 1e-6:
                raise GaitParameterError(
                    f"stride_duration {T} s is not a whole number of control ticks of "
                    f"{self.control_dt} s (nearest: {round(ticks) * self.control_dt:.4g} s)"
                )

    @cached_property
    def record(self) -> np.ndarray:
        """The ``GAIT`` record the compiled tick reads."""
        rec = np.zeros(1, GAIT)
        rec[0]["stride_duration"] = self.stride_duration
        rec[0]["offsets"] = self.offsets
        rec[0]["duty"] = self.duty_factors
        rec[0]["support"] = 1.0 - sum(b - a for a, b in self.flight_phases())
        return rec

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
        c, ph = leg_phase(t, self.stride_duration, self.offsets[leg], self.duty_factors[leg])
        return bool(c), float(ph)

    def time_in_stance(self, leg: int, t: float) -> float:
        """Time since ``leg``'s last scheduled touchdown, s (meaningful while in stance)."""
        return time_in_stance(t, self.stride_duration, self.offsets[leg])

    def stride_index(self, t: float) -> int:
        """Index of the stride containing gait time ``t``."""
        return stride_index(t, self.stride_duration, self.offsets[0])

    def stride_phase(self, t: float) -> float:
        """Fraction of the current stride elapsed since the reference leg's touchdown, in [0, 1)."""
        return stride_phase(t, self.stride_duration, self.offsets[0])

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

    def describe(self) -> str:
        legs = ", ".join(
            f"{leg} {d:.2f}@{o:.2f}" for leg, d, o in zip(LEGS, self.duty_factors, self.offsets, strict=True)
        )
        return f"T {self.stride_duration:g} s; duty@offset {legs}"


#: the gaits of two leg pairs, per leg (FR, FL, RR, RL): (1 for a leg of the pair that lands (1 - phi) T
#: after FR's, 1 for a leg that lands ``lead`` T after the first foot of its pair)
PATTERNS = {
    "bound": ((0, 0, 1, 1), (0, 0, 0, 0)),  # front pair, then rear pair
    "trot": ((0, 1, 1, 0), (0, 0, 0, 0)),  # FR + RL, then FL + RR
    "pace": ((0, 1, 0, 1), (0, 0, 0, 0)),  # right pair, then left pair
    "pronk": ((0, 0, 0, 0), (0, 0, 0, 0)),  # all four together (phi unused)
    # a transverse gallop: the bound with each pair's feet landing apart, the left one ``lead`` T after
    # the right one, front and rear (the left legs lead)
    "gallop": ((0, 0, 1, 1), (0, 1, 0, 1)),
    # a lateral-sequence walk: the trot's diagonals with each rear foot landing ``lead`` T after its
    # diagonal front foot, so the feet land in the order FR, RL, FL, RR (phi 0.5, lead 0.25: a beat
    # every quarter stride); duty factor above 0.5, so three feet carry the trunk part of the stride
    "walk": ((0, 1, 1, 0), (0, 0, 1, 1)),
}


#: the patterns with a lead, and its range (a fraction of T, the low end excluded)
LEAD_LIMITS = {"gallop": (0.0, 0.3), "walk": (0.0, 0.49)}


@section
class Gait:
    """A gait of two leg pairs; by default the paper's bound: duty factor gamma, phase shift phi (rear
    touchdown to next front touchdown, fraction of T) and stride duration T (s).  The defaults are the
    paper's (section IV).

    ``pattern`` names other gaits of two leg pairs with the same parameters (``PATTERNS``): the second
    pair lands (1 - phi) T after the first (FR's) pair, every leg with duty factor gamma; a trot pairs the
    diagonals, a pace the sides, a pronk lands all four together, a gallop is a bound whose left feet land
    ``lead`` T after the right ones (phi: RR's touchdown to FR's next), a walk a trot whose rear feet land
    ``lead`` T after their diagonal front feet (four beats; phi 0.5 spaces the two diagonals evenly).  The
    study is of the bound."""

    duty_factor: Fraction = 0.22
    phase_shift: Fraction = 0.50
    stride_duration: StrideDuration = 0.22
    pattern: Literal["bound", "trot", "pace", "pronk", "gallop", "walk"] = "bound"
    # the lag of a leg behind the first foot of its pair, a fraction of T: the gallop's left feet (at most
    # 0.3) and the walk's rear feet (below 0.5, where the walk would become a pace); other patterns: 0
    lead: number(ge=0.0, lt=0.5) = 0.0

    def __post_init__(self) -> None:
        if self.pattern not in LEAD_LIMITS and self.lead != 0.0:
            raise GaitParameterError(
                f"gait.lead {self.lead} is the gallop's and the walk's; a {self.pattern} needs lead 0"
            )
        if self.pattern in LEAD_LIMITS:
            low, high = LEAD_LIMITS[self.pattern]
            if self.lead == 0.0:
                other = "bound" if self.pattern == "gallop" else "trot"
                raise GaitParameterError(
                    f"gait.lead 0 makes the {self.pattern} a {other}; a {self.pattern} needs a lead in "
                    f"({low:g}, {high:g}]"
                )
            if not low < self.lead <= high:
                raise GaitParameterError(f"gait.lead {self.lead} is outside the {self.pattern}'s ({low:g}, {high:g}]")
        if self.pattern == "walk" and not self.duty_factor > 0.5:
            raise GaitParameterError(
                f"gait.duty_factor {self.duty_factor} is no walk's: a walk keeps three feet down part of the "
                "stride, duty factor above 0.5"
            )

    def _offsets(self) -> tuple[float, ...]:
        """Each leg's touchdown after FR's, a fraction of T, not yet wrapped to [0, 1)."""
        second = 1.0 - self.phase_shift
        pairs, leads = PATTERNS[self.pattern]
        return tuple(second * k + self.lead * j for k, j in zip(pairs, leads, strict=True))

    def periodic(self, control_dt: float | None = None) -> PeriodicGait:
        return PeriodicGait(
            duty_factors=(self.duty_factor,) * 4,
            offsets=tuple(o % 1.0 for o in self._offsets()),
            stride_duration=self.stride_duration,
            control_dt=control_dt,
        )

    def transition_to(self, other: Gait, strides: int, control_dt: float) -> list[PeriodicGait]:
        """Gaits for a gradual change from this gait to ``other`` over ``strides`` strides: duty factor,
        each leg's phase offset and stride duration interpolated linearly, T rounded to whole control
        ticks; the last one is ``other``'s."""
        if strides < 1:
            raise GaitParameterError(f"a transition needs at least 1 stride, got {strides}")
        out = []
        for k in range(1, strides + 1):
            w = k / strides
            T = (1 - w) * self.stride_duration + w * other.stride_duration
            T = max(round(T / control_dt), 1) * control_dt
            duty = (1 - w) * self.duty_factor + w * other.duty_factor
            start, end = self._offsets(), other._offsets()
            # each leg's phase offset moves linearly (a bound to a trot: FL's from 0 to 1 - phi)
            offsets = tuple(((1 - w) * a + w * b) % 1.0 for a, b in zip(start, end, strict=True))
            T = T if k < strides else other.stride_duration
            out.append(PeriodicGait((duty,) * 4, offsets, T, control_dt))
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
