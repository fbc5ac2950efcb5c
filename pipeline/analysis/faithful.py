"""The faithful-run test: a run is a result when the robot did what it was told, measured from what it
did (physics-step contacts, the joints' torques and speeds at every physics step).

A run that finished its recording is **faithful** when, over its recorded strides (``FaithfulCriteria``):

* it recorded the commanded number of strides;
* the mean measured duty factor is within ``duty_tolerance`` of the command, every leg's mean phase offset
  within ``phase_tolerance`` (for the bound: phi), the mean stride duration within ``stride_tolerance``
  (relative);
* the commanded number of flight phases (all four feet off the ground) occurs in at least
  ``flight_share`` of the strides (``flight_counts``: a commanded flight, or overlap of two stances,
  shorter than ``flight_margin`` of T may be measured either way, as at gamma = 0.5, phi = 0.5, where the
  bound's flights have no length);
* the mean speed is within ``speed_tolerance`` (relative) of the command;
* the stance hip's height follows paper eq. 2 to ``hip_height_rms`` m RMS (where the log has the reference:
  simulation);
* no joint's actuators asked for more than ``torque_limit`` N m, and no joint moved faster than
  ``speed_limit`` rad/s, at any physics step (a run that needs more is *limit-bound*: the controller must
  respect the limits, not lean on the clamp).

Otherwise it is **unfaithful**, with every check it missed and by how much; a run that stopped is
**failed** with its reason.  Statistics, figures and claims use faithful runs.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from controller.gait import PeriodicGait
from robot.constants import LEGS, TORQUE_LIMIT, VELOCITY_LIMIT
from robot.schema import integer, number, section

STATUSES = ("faithful", "unfaithful", "failed")


@section
class FaithfulCriteria:
    duty_tolerance: number(gt=0.0, le=0.5) = 0.02  # on the mean duty factor
    phase_tolerance: number(gt=0.0, le=0.5) = 0.02  # on each leg's mean phase offset (fraction of T)
    stride_tolerance: number(gt=0.0, le=0.5) = 0.01  # relative, on the mean stride duration
    flight_share: number(ge=0.0, le=1.0) = 0.95  # of the strides with the commanded number of flights
    flight_margin: number(ge=0.0, le=0.1) = 0.01  # fraction of T (``flight_counts``)
    speed_tolerance: number(gt=0.0, le=1.0) = 0.03  # relative, on the mean speed
    hip_height_rms: number(gt=0.0, le=1.0, unit="m") = 0.015  # stance hip height against paper eq. 2
    torque_limit: number(gt=0.0, unit="N m") = TORQUE_LIMIT
    speed_limit: number(gt=0.0, unit="rad/s") = VELOCITY_LIMIT
    min_strides: integer(ge=1) = 30  # recorded strides (the protocol's record_strides if fewer)


def circular_error(measured: float, commanded: float) -> float:
    """measured - commanded, both fractions of a stride, wrapped into [-0.5, 0.5)."""
    return float((measured - commanded + 0.5) % 1.0 - 0.5)


def circular_mean(fractions: np.ndarray) -> float:
    """The mean of phase offsets (fractions of a stride) on the circle, in [0, 1) (NaN: none finite): a
    foot landing just before the stride's reference and one just after average to the reference, not
    to half a stride."""
    x = fractions[np.isfinite(fractions)]
    if not len(x):
        return float("nan")
    z = np.exp(2j * np.pi * x).mean()
    return float((np.angle(z) / (2 * np.pi)) % 1.0)


def flight_counts(gait: PeriodicGait, margin: float) -> tuple[int, int]:
    """The fewest and most flight phases a stride of ``gait`` may show when each stance may begin and end
    ``margin`` (fraction of T) either way: its flights with every stance lengthened by ``2 margin`` and
    shortened by as much."""
    counts = []
    for change in (2.0 * margin, -2.0 * margin):
        duty = tuple(min(max(d + change, 0.0), 1.0) for d in gait.duty_factors)
        offsets = tuple((o - (change / 2.0)) % 1.0 for o in gait.offsets)
        counts.append(len(PeriodicGait(duty, offsets, gait.stride_duration).flight_phases()))
    return counts[0], counts[1]


def judge(
    status: str,
    strides: pd.DataFrame,
    gait: PeriodicGait,
    speed: float,
    mean_speed: float | None,
    criteria: FaithfulCriteria,
    record_strides: int,
) -> dict:
    """The verdict of one run: ``status`` (faithful, unfaithful or failed), ``checks`` (the missed checks,
    "; "-joined, each with its numbers) and the measured means (``measured_*``).  ``status`` in: the run's
    own ("ok" or "failed"); ``strides``: its recorded strides with the measured gait and checks
    (``pipeline.analysis.gait``); ``gait``: the commanded gait."""
    c = criteria
    out: dict = {"status": "failed" if status != "ok" else "faithful", "checks": ""}
    n = len(strides)
    out["measured_strides"] = n
    if not n:
        if status == "ok":
            out.update(status="unfaithful", checks="no stride recorded")
        return out
    duty = float(strides["duty_factor"].mean())
    T = float(strides["stride_duration"].mean())
    offsets = [circular_mean(strides[f"offset_{leg}"].to_numpy(dtype=float)) for leg in LEGS]
    phase_errors = [
        circular_error(o - offsets[0], (gait.offsets[i] - gait.offsets[0]) % 1.0) if np.isfinite(o) else np.inf
        for i, o in enumerate(offsets)
    ]
    flights = len(gait.flight_phases())
    fewest, most = flight_counts(gait, c.flight_margin)
    fewest, most = min(fewest, flights), max(most, flights)
    measured_flights = strides["flight_phases"]
    flight_share = float(((measured_flights >= fewest) & (measured_flights <= most)).mean())
    hip = strides["hip_height_rms"].to_numpy() if "hip_height_rms" in strides else np.full(n, np.nan)
    weights = strides["hip_height_samples"].to_numpy() if "hip_height_samples" in strides else np.ones(n)
    ok = np.isfinite(hip) & (weights > 0)
    hip_rms = float(np.sqrt(np.sum(hip[ok] ** 2 * weights[ok]) / np.sum(weights[ok]))) if ok.any() else np.nan
    sag = strides["hip_height_mean"].to_numpy() if "hip_height_mean" in strides else np.full(n, np.nan)
    ok_mean = ok & np.isfinite(sag)
    hip_mean = float(np.sum(sag[ok_mean] * weights[ok_mean]) / np.sum(weights[ok_mean])) if ok_mean.any() else np.nan
    demand = float(strides["torque_demand_max"].max()) if "torque_demand_max" in strides else np.nan
    joint_speed = float(strides["joint_speed_max"].max()) if "joint_speed_max" in strides else np.nan
    commanded_duty = float(np.mean(gait.duty_factors))
    out.update(
        measured_duty_factor=duty,
        measured_stride_duration=T,
        measured_phase_error=float(np.max(np.abs(phase_errors))),
        measured_flight_share=flight_share,
        measured_speed=mean_speed,
        measured_hip_height_rms=hip_rms,
        measured_hip_height_mean=hip_mean,
        measured_torque_demand=demand,
        measured_joint_speed=joint_speed,
        **{f"measured_offset_{leg}": o for leg, o in zip(LEGS, offsets, strict=True)},
    )
    if status != "ok":
        return out
    missed = []
    need = min(c.min_strides, record_strides)
    if n < need:
        missed.append(f"{n} strides recorded, {need} commanded")
    if abs(duty - commanded_duty) > c.duty_tolerance:
        missed.append(f"duty factor {duty:.3f} for {commanded_duty:.3f} (tolerance {c.duty_tolerance})")
    worst = int(np.argmax(np.abs(phase_errors)))
    if abs(phase_errors[worst]) > c.phase_tolerance:
        missed.append(f"phase of {LEGS[worst]} off by {phase_errors[worst]:+.3f} (tolerance {c.phase_tolerance})")
    if abs(T / gait.stride_duration - 1.0) > c.stride_tolerance:
        missed.append(f"stride {T:.4f} s for {gait.stride_duration:.4f} s (tolerance {c.stride_tolerance:.0%})")
    if flight_share < c.flight_share:
        expected = f"{flights}" if fewest == most else f"{fewest}-{most}"
        missed.append(
            f"{expected} flight phase(s) in {flight_share:.0%} of the strides (at least {c.flight_share:.0%})"
        )
    if mean_speed is None or not np.isfinite(mean_speed):
        missed.append(f"no speed measured (no stride with a valid distance; commanded {speed})")
    elif abs(mean_speed / speed - 1.0) > c.speed_tolerance:
        missed.append(f"speed {mean_speed:.3f} m/s for {speed} (tolerance {c.speed_tolerance:.0%})")
    # (hardware logs carry no hip reference nor the torque asked: those checks are not made for them)
    if np.isfinite(hip_rms) and hip_rms > c.hip_height_rms:
        missed.append(f"stance hip {hip_rms * 100:.1f} cm RMS from eq. 2 (at most {c.hip_height_rms * 100:.1f})")
    if demand > c.torque_limit + 1e-6 or joint_speed > c.speed_limit:
        missed.append(
            f"limit-bound: torque asked {demand:.1f} N m (limit {c.torque_limit}), joint speed {joint_speed:.1f} "
            f"rad/s (limit {c.speed_limit})"
        )
    if missed:
        out.update(status="unfaithful", checks="; ".join(missed))
    return out
