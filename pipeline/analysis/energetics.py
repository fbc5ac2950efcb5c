"""Energetics per stride, one module for simulation and hardware logs.

Input: a per-tick table with the time ``t`` (s), the base position ``x`` (m), and per joint j the applied
torque ``tau_<j>`` (N m) and velocity ``qd_<j>`` (rad/s), joints named as ``robot.constants.JOINTS``;
and the strides (``t_start``, ``t_end`` of each stride, from the front pair's measured touchdowns:
``pipeline.analysis.gait.measure_gait``).

Per stride, with the ticks k whose start time lies in [t_start, t_end) (stride boundaries come from
physics-step contacts, so they fall inside ticks) and the tick period dt (the log's median step), every
COT is an energy over m g d (m the model's total mass, g 9.81 m/s^2, d the distance) and names its
measure (``MEASURES``):

* ``cot`` (paper eq. 3, absolute mechanical work): E = sum_k sum_j |tau_j qd_j| dt, J.  Negative work
  costs as much as positive work;
* ``cot_positive`` (positive mechanical work): sum_k sum_j max(tau_j qd_j, 0) dt, negative work free;
* ``cot_electrical`` (the energy the battery pays): the motors' electrical power, mechanical power plus
  copper loss R (tau_j / (K_t N))^2 (``robot.actuator``), under the regeneration policy of
  ``EnergySettings.regeneration``; ``cot_electrical_none`` and ``cot_electrical_bus`` give both policies;
  ``energy_copper`` is the copper loss alone.

A simulation log carries each of these integrated exactly over the physics steps of every tick
(``abs_work_<j>``, ``positive_work_<j>``, ``copper_loss_<j>``, ``electrical_none``, ``electrical_bus``):
then they are used (the 500 Hz samples of a stiff joint PD overestimate |tau qd| by about 15 % in the
default bound), and ``cot_sampled`` stays the hardware-comparable eq. 3 estimate from the samples.  A
hardware log has only the samples, from which every measure is computed by the same laws.
``energy_source`` says which.  The distance d = x(t_end) - x(t_start) + belt_speed (t_end - t_start), m
(on a treadmill the belt's travel plus the body's own displacement).

Rule for a stride without forward travel (d <= 0, e.g. a treadmill log without the belt speed): its COT
columns are NaN and ``valid`` is false with the reason in ``note``; it is never silently dropped.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import pandas as pd

from robot.actuator import electrical_samples
from robot.constants import GRAVITY
from robot.schema import number, section


@section
class EnergySettings:
    # where the motors' negative electrical power goes (robot.actuator): "none" lost at each joint, "bus"
    # shared by the joints within a physics step
    regeneration: Literal["none", "bus"] = "bus"
    belt_speed: number(ge=0.0, le=10.0, unit="m/s") = 0.0  # treadmill belt (0 on ground)


#: the COT columns and what each counts (reports name a COT by these words)
MEASURES: dict[str, str] = {
    "cot": "eq. 3: absolute mechanical work |tau qd|",
    "cot_positive": "positive mechanical work max(tau qd, 0)",
    "cot_electrical": "electrical energy: mechanical power + copper loss, the battery's",
}
SHORT: dict[str, str] = {"cot": "eq. 3", "cot_positive": "positive work", "cot_electrical": "electrical"}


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
    frame: pd.DataFrame, strides: pd.DataFrame, mass: float, copper: float, settings: EnergySettings | None = None
) -> pd.DataFrame:
    """One row per stride (``STRIDE_ENERGY_COLUMNS``): t_start, t_end, duration, distance, mean_speed, and
    per measure (module docstring) its energy (J) and COT; ``copper``: the motors' copper loss per squared
    joint torque, W/(N m)^2 (``robot.actuator.ActuatorSettings.copper_coefficient``)."""
    settings = settings or EnergySettings()
    if not mass > 0:
        raise ValueError(f"mass must be > 0 kg, got {mass}")
    if not copper >= 0:
        raise ValueError(f"copper must be >= 0 W/(N m)^2, got {copper}")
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
    exact = (
        dt > 0
        and all(f"{k}_{j}" in frame.columns for k in ("abs_work", "positive_work", "copper_loss") for j in joints)
        and {"electrical_none", "electrical_bus"} <= set(frame.columns)
    )
    if exact:
        # exact energy per tick divided by dt: the same rectangle sum below gives the exact integral
        def per_tick(prefix: str) -> np.ndarray:
            return frame[[f"{prefix}_{j}" for j in joints]].to_numpy().sum(axis=1) / dt

        p_abs, p_pos, p_copper = per_tick("abs_work"), per_tick("positive_work"), per_tick("copper_loss")
        p_none, p_bus = frame["electrical_none"].to_numpy() / dt, frame["electrical_bus"].to_numpy() / dt
    else:
        p_abs, p_pos = p_sampled, np.clip(power, 0.0, None).sum(axis=1)
        el = electrical_samples(np.ascontiguousarray(tau), np.ascontiguousarray(qd), float(copper))
        p_none, p_bus, p_copper = el[:, 0], el[:, 1], el[:, 2]
    rows = []
    for _, s in strides.iterrows():
        i0 = int(np.searchsorted(t, s["t_start"] - 1e-9))
        i1 = int(np.searchsorted(t, s["t_end"] - 1e-9))
        duration = float(t[i1] - t[i0]) if i1 < len(t) else float(s["t_end"] - s["t_start"])
        x_end = x[i1] if i1 < len(x) else np.nan
        distance = float(x_end - x[i0]) + settings.belt_speed * duration
        energies = {
            name: float(p[i0:i1].sum() * dt)
            for name, p in (("energy", p_abs), ("energy_sampled", p_sampled), ("energy_positive", p_pos),
                            ("energy_electrical_none", p_none), ("energy_electrical_bus", p_bus),
                            ("energy_copper", p_copper))
        }  # fmt: skip
        energies["energy_electrical"] = energies[f"energy_electrical_{settings.regeneration}"]
        valid = bool(np.isfinite(distance) and distance > MIN_DISTANCE)
        weight = mass * GRAVITY * distance if valid else np.nan
        row = {
            "t_start": float(s["t_start"]),
            "t_end": float(s["t_end"]),
            "duration": duration,
            "distance": distance,
            "mean_speed": distance / duration if duration > 0 else np.nan,
        }
        for name, e in energies.items():
            row[name] = e
            row["cot" + name[len("energy") :]] = e / weight if valid else np.nan
        row.update(
            energy_source="physics-rate work" if exact else "samples",
            valid=valid,
            note="" if valid else f"no forward travel (distance {distance:.2g} m <= {MIN_DISTANCE} m): COT undefined",
        )
        rows.append(row)
    return pd.DataFrame(rows, columns=STRIDE_ENERGY_COLUMNS)


STRIDE_ENERGY_COLUMNS = [
    "t_start", "t_end", "duration", "distance", "mean_speed", "energy", "cot", "energy_sampled", "cot_sampled",
    "energy_positive", "cot_positive", "energy_electrical", "cot_electrical", "energy_electrical_none",
    "cot_electrical_none", "energy_electrical_bus", "cot_electrical_bus", "energy_copper", "cot_copper",
    "energy_source", "valid", "note",
]  # fmt: skip
