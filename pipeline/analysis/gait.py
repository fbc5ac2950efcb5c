"""The gait as the robot measurably did it: touchdowns, lift-offs, per-stride duty factor, phase offsets,
stride duration and flight phases, from contacts sampled at the physics rate; and per stride the checks
the faithful-run test reads (stance-hip height against paper eq. 2, the joints' torque demand and speed).

Contacts: one boolean column per leg (FR, FL, RR, RL) at uniform samples ``dt`` s apart (physics steps;
for hardware logs, control ticks).  A foot's touchdown is its first sample with contact; its lift-off is
its last sample before it stays off the ground for at least ``chatter_gap`` s: a shorter gap inside a
stance (the stiff contact chattering as the force fades) is not a lift-off.  A pair's touchdown is the
first touchdown of either of its feet after both were off.  Stride k runs from the k-th touchdown of
the front pair (the reference pair, legs 0 and 1) to the next.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from robot.constants import HIP_X, LEGS

STRIDE_COLUMNS = [
    "stride", "t_start", "t_end", "stride_duration",
    *(f"duty_{leg}" for leg in LEGS), "duty_factor",
    *(f"offset_{leg}" for leg in LEGS), "phase_shift",
    "flight_phases", "flight_time", "front_touchdowns", "rear_touchdowns",
]  # fmt: skip
CHECK_COLUMNS = ["hip_height_rms", "hip_height_mean", "hip_height_samples", "torque_demand_max", "joint_speed_max",
                 "tau_ff_max"]  # fmt: skip


def rising_edges(x: np.ndarray) -> np.ndarray:
    """Indices i where x[i] is true and x[i-1] false."""
    x = np.asarray(x, dtype=bool)
    return np.flatnonzero(x[1:] & ~x[:-1]) + 1


def debounce(contact: np.ndarray, gap: int) -> np.ndarray:
    """``contact`` (n, legs) with every run of off-samples shorter than ``gap`` that lies between two
    contacts filled in (chatter inside a stance)."""
    out = np.array(contact, dtype=bool, copy=True)
    if gap <= 1 or not len(out):
        return out
    for leg in range(out.shape[1]):
        c = out[:, leg]
        on = np.flatnonzero(c)
        if len(on) < 2:
            continue
        jumps = np.flatnonzero(np.diff(on) > 1)
        for j in jumps:
            a, b = on[j], on[j + 1]
            if b - a - 1 < gap:
                c[a + 1 : b] = True
    return out


def step_contacts(log: pd.DataFrame, steps_per_tick: int, timestep: float) -> tuple[np.ndarray, np.ndarray]:
    """(times (n k,), contact (n k, 4)) at the physics rate from a simulation log's ``contact_steps_<leg>``
    bits (bit k of a tick starting at t: in contact during the physics step starting at t + k timestep)."""
    bits = log[[f"contact_steps_{leg}" for leg in LEGS]].to_numpy().astype(np.int64)
    k = np.arange(steps_per_tick)
    times = (log["t"].to_numpy()[:, None] + k[None, :] * timestep).ravel()
    contact = ((bits[:, None, :] >> k[None, :, None]) & 1).astype(bool).reshape(-1, 4)
    return times, contact


def measure_gait(
    times: np.ndarray, contact: np.ndarray, chatter_gap: float = 0.010, reference: str = "front"
) -> pd.DataFrame:
    """One row per stride (``STRIDE_COLUMNS``), a stride from one touchdown of the ``reference`` to the
    next ("front": the front pair, the first of its feet to land, as in the bound; "FR": that foot, for
    gaits whose front feet land apart): start and end time, stride duration T (s); per leg the
    duty factor (its contact time in the stride / T) and the phase offset of its first touchdown from the
    stride's start (fraction of T, from -0.1: a foot may land just before the reference; NaN if it did not
    land); their mean; the bound's phase
    shift phi (rear-pair touchdown to the next front touchdown, / T; NaN without a rear touchdown); the
    flight phases (intervals with all feet off the ground) and their total time; how often each pair
    touched down in the stride."""
    times = np.asarray(times, dtype=float)
    dt = float(np.median(np.diff(times))) if len(times) > 1 else 0.0
    gap = max(1, int(math.ceil(chatter_gap / dt))) if dt > 0 else 1
    c = debounce(np.asarray(contact, dtype=bool), gap)
    front, rear = c[:, 0] | c[:, 1], c[:, 2] | c[:, 3]
    front_td, rear_td = rising_edges(front), rising_edges(rear)
    leg_td = [rising_edges(c[:, leg]) for leg in range(4)]
    if reference == "FR":
        front_td = leg_td[0]
    elif reference != "front":
        raise ValueError(f"reference must be 'front' or 'FR', got {reference!r}")
    airborne_start = rising_edges(np.r_[False, ~c.any(axis=1)]) - 1
    rows = []
    for k, (a, b) in enumerate(zip(front_td[:-1], front_td[1:], strict=True)):
        T = times[b] - times[a]
        duty = c[a:b].sum(axis=0) * dt / T
        offsets = []
        early = (b - a) // 10  # a foot that lands up to a tenth of the stride before its start: < 0
        for leg in range(4):
            td = leg_td[leg][(leg_td[leg] >= a - early) & (leg_td[leg] < b - early)]
            offsets.append((times[td[0]] - times[a]) / T if len(td) else np.nan)
        rear_in = rear_td[(rear_td > a) & (rear_td < b)]
        flights = airborne_start[(airborne_start >= a) & (airborne_start < b)]
        rows.append(
            {
                "stride": k,
                "t_start": times[a],
                "t_end": times[b],
                "stride_duration": T,
                **{f"duty_{leg}": duty[i] for i, leg in enumerate(LEGS)},
                "duty_factor": float(duty.mean()),
                **{f"offset_{leg}": offsets[i] for i, leg in enumerate(LEGS)},
                "phase_shift": (times[b] - times[rear_in[0]]) / T if len(rear_in) else np.nan,
                "flight_phases": len(flights),
                "flight_time": (~c[a:b].any(axis=1)).sum() * dt,
                "front_touchdowns": int(((front_td >= a) & (front_td < b)).sum()),
                "rear_touchdowns": len(rear_in),
            }
        )
    return pd.DataFrame(rows, columns=STRIDE_COLUMNS)


def stride_checks(log: pd.DataFrame, strides: pd.DataFrame, foot_plane_height: float) -> pd.DataFrame:
    """Per stride of ``strides`` (``CHECK_COLUMNS``), from the log rows in it: the RMS and mean error (m) of the
    stance pair's hip height above the foot-centre plane against the reference of paper eq. 2 the
    controller logged (``hip_height_ref``), over the ticks that have one, and how many; the largest torque
    any joint's actuators asked for (N m, before the clamp), joint speed (rad/s) and commanded feed-forward
    torque (N m)."""
    t = log["t"].to_numpy()
    pair = log["stance_pair"].to_numpy()
    ref = log["hip_height_ref"].to_numpy()
    qw, qx, qy, qz = (log[c].to_numpy() for c in ("qw", "qx", "qy", "qz"))
    r20 = 2.0 * (qx * qz - qw * qy)  # R[2, 0]: the trunk x axis's height per metre along it
    sign = np.where(pair == 2, -1.0, 1.0)
    hip = log["z"].to_numpy() + sign * HIP_X * r20 - foot_plane_height
    err = np.where(np.isfinite(ref) & (pair > 0), hip - ref, np.nan)
    demand = log[[c for c in log.columns if c.startswith("tau_demand_")]].to_numpy().max(axis=1)
    speed = log[[c for c in log.columns if c.startswith("qd_max_")]].to_numpy().max(axis=1)
    ff = np.abs(log[[c for c in log.columns if c.startswith("tau_ff_")]].to_numpy()).max(axis=1)
    rows = []
    for _, s in strides.iterrows():
        sel = (t >= s["t_start"]) & (t < s["t_end"])
        e = err[sel][np.isfinite(err[sel])]
        rows.append(
            {
                "hip_height_rms": float(np.sqrt(np.mean(e**2))) if len(e) else np.nan,
                "hip_height_mean": float(np.mean(e)) if len(e) else np.nan,
                "hip_height_samples": len(e),
                "torque_demand_max": float(np.nanmax(demand[sel])) if sel.any() else np.nan,
                "joint_speed_max": float(np.nanmax(speed[sel])) if sel.any() else np.nan,
                "tau_ff_max": float(np.nanmax(ff[sel])) if sel.any() else np.nan,
            }
        )
    return pd.DataFrame(rows, columns=CHECK_COLUMNS)
