"""Energetics per stride, one module for simulation and hardware logs.

Input: a per-tick table with the time ``t`` (s), the base position ``x`` (m), and per joint j the applied
torque ``tau_<j>`` (N m) and velocity ``qd_<j>`` (rad/s), joints named as ``robot.constants.JOINTS``;
and the strides (``t_start``, ``t_end`` of each stride, from the front pair's measured touchdowns:
``pipeline.analysis.gait.measure_gait``).

Per stride, with the ticks k whose start time lies in [t_start, t_end) (stride boundaries come from
physics-step contacts, so they fall inside ticks) and the tick period dt (the log's median step):

* energy  E = sum_k sum_j |tau_j qd_j| dt, J               (paper eq. 3's numerator, from the samples;
  ``cot_sampled``).  A simulation log also carries ``abs_work_<j>``, the exact integral of |tau qd| over
  the physics steps of each tick: then ``energy``/``cot`` use it (the 500 Hz samples of a stiff joint PD
  overestimate it: by about 15 % in the default bound), and ``cot_sampled`` stays the hardware-comparable
  estimate.  ``energy_source`` says which.
* distance d = x(t_end) - x(t_start) + belt_speed (t_end - t_start), m   (on a treadmill the belt's travel
  plus the body's own displacement)
* cot = E / (m g d)                                       (paper eq. 3; m the model's total mass)
* positive-work COT: sum_k sum_j max(tau_j qd_j, 0) dt / (m g d)
* electrical proxy: sum_k max(sum_j [tau_j qd_j + (tau_j / K)^2], 0) dt / (m g d): mechanical power plus the
  motors' Joule heating, with no regeneration into the battery.  K (N m / sqrt(W), at the joint) is an
  assumption, not an A1 datum (no winding data is public): 1.2 by default, of the order of the MIT Mini
  Cheetah actuator (torque constant x gear ratio / sqrt(winding resistance)).

Rule for a stride without forward travel (d <= 0, e.g. a treadmill log without the belt speed): its COT
columns are NaN and ``valid`` is false with the reason in ``note``; it is never silently dropped.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from robot.schema import number, section

G = 9.81


@section
class EnergySettings:
    motor_constant: number(gt=0.0, le=100.0, unit="N m/sqrt(W)") = 1.2  # K at the joint (an assumption)
    belt_speed: number(ge=0.0, le=10.0, unit="m/s") = 0.0  # treadmill belt (0 on ground)


#: a stride must travel this far (m) for a COT (the quotient of a distance near 0 is noise, not a cost)
MIN_DISTANCE = 0.01


def joint_columns(frame: pd.DataFrame) -> list[str]:
    """Joint names j with both tau_<j> and qd_<j> columns (feed-forward columns excluded)."""
    names = [c[4:] for c in frame.columns if c.startswith("tau_") and not c.startswith("tau_ff_")]
    return [j for j in names if f"qd_{j}" in frame.columns]


def joint_power(frame: pd.DataFrame) -> pd.DataFrame:
    """Absolute mechanical power |tau qd| of every joint per tick, W (columns: the joint names)."""
    joints = joint_columns(frame)
    tau = frame[[f"tau_{j}" for j in joints]].to_numpy()
    qd = frame[[f"qd_{j}" for j in joints]].to_numpy()
    return pd.DataFrame(np.abs(tau * qd), columns=joints, index=frame.index).assign(t=frame["t"].to_numpy())


def stride_energetics(
    frame: pd.DataFrame, strides: pd.DataFrame, mass: float, settings: EnergySettings | None = None
) -> pd.DataFrame:
    """One row per stride: t_start, t_end, duration, distance, mean_speed, energy (J), cot,
    energy_positive, cot_positive, energy_electrical, cot_electrical, valid, note."""
    settings = settings or EnergySettings()
    if not mass > 0:
        raise ValueError(f"mass must be > 0 kg, got {mass}")
    joints = joint_columns(frame)
    if not joints:
        raise ValueError("the log has no joint torque and velocity columns (tau_<joint>, qd_<joint>)")
    t = frame["t"].to_numpy()
    x = frame["x"].to_numpy()
    tau = frame[[f"tau_{j}" for j in joints]].to_numpy()
    qd = frame[[f"qd_{j}" for j in joints]].to_numpy()
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    power = tau * qd
    p_sampled = np.abs(power).sum(axis=1)
    exact = all(f"abs_work_{j}" in frame.columns for j in joints)
    # exact work per tick divided by dt: the same rectangle sum below gives the exact integral
    p_abs = frame[[f"abs_work_{j}" for j in joints]].to_numpy().sum(axis=1) / dt if exact and dt > 0 else p_sampled
    p_pos = np.clip(power, 0.0, None).sum(axis=1)
    p_el = np.clip((power + (tau / settings.motor_constant) ** 2).sum(axis=1), 0.0, None)
    rows = []
    for _, s in strides.iterrows():
        i0 = int(np.searchsorted(t, s["t_start"] - 1e-9))
        i1 = int(np.searchsorted(t, s["t_end"] - 1e-9))
        duration = float(t[i1] - t[i0]) if i1 < len(t) else float(s["t_end"] - s["t_start"])
        x_end = x[i1] if i1 < len(x) else np.nan
        distance = float(x_end - x[i0]) + settings.belt_speed * duration
        e_abs, e_smp, e_pos, e_el = (float(p[i0:i1].sum() * dt) for p in (p_abs, p_sampled, p_pos, p_el))
        valid = bool(np.isfinite(distance) and distance > MIN_DISTANCE)
        weight = mass * G * distance if valid else np.nan
        rows.append(
            {
                "t_start": float(s["t_start"]),
                "t_end": float(s["t_end"]),
                "duration": duration,
                "distance": distance,
                "mean_speed": distance / duration if duration > 0 else np.nan,
                "energy": e_abs,
                "cot": e_abs / weight if valid else np.nan,
                "energy_sampled": e_smp,
                "cot_sampled": e_smp / weight if valid else np.nan,
                "energy_positive": e_pos,
                "cot_positive": e_pos / weight if valid else np.nan,
                "energy_electrical": e_el,
                "cot_electrical": e_el / weight if valid else np.nan,
                "energy_source": "physics-rate work" if exact else "samples",
                "valid": valid,
                "note": ""
                if valid
                else f"no forward travel (distance {distance:.2g} m <= {MIN_DISTANCE} m): COT undefined",
            }
        )
    return pd.DataFrame(rows, columns=STRIDE_ENERGY_COLUMNS)


STRIDE_ENERGY_COLUMNS = [
    "t_start", "t_end", "duration", "distance", "mean_speed", "energy", "cot", "energy_sampled", "cot_sampled",
    "energy_positive", "cot_positive", "energy_electrical", "cot_electrical", "energy_source", "valid", "note",
]  # fmt: skip
