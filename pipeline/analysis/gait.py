"""The gait as measured from contact forces: touchdowns, lift-offs, per-stride duty factor, phase shift,
stride duration and flight phases of a bound.

Input: the time column (s) and one boolean contact column per leg (FR, FL, RR, RL), e.g. MuJoCo's normal
force above a threshold.  A pair's touchdown is the first tick at which either foot of the pair is in
contact after both were off the ground.  Stride k runs from the k-th front-pair touchdown to the next.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd


def rising_edges(x: np.ndarray) -> np.ndarray:
    """Indices i where x[i] is true and x[i-1] false."""
    x = np.asarray(x, dtype=bool)
    return np.flatnonzero(x[1:] & ~x[:-1]) + 1


STRIDE_COLUMNS = [
    "stride",
    "t_start",
    "t_end",
    "stride_duration",
    "duty_FR",
    "duty_FL",
    "duty_RR",
    "duty_RL",
    "duty_factor",
    "phase_shift",
    "flight_phases",
    "flight_time",
    "rear_touchdowns",
]


@dataclass(frozen=True)
class Stride:
    start: int  # index of the front touchdown opening the stride
    end: int  # index of the next front touchdown (exclusive)


def front_touchdowns(contact: np.ndarray) -> np.ndarray:
    """Indices of the front pair's touchdowns; ``contact`` is (n, 4) bool."""
    return rising_edges(contact[:, 0] | contact[:, 1])


def strides_from_contacts(contact: np.ndarray) -> list[Stride]:
    td = front_touchdowns(contact)
    return [Stride(int(a), int(b)) for a, b in zip(td[:-1], td[1:], strict=True)]


def measure_bound(time: np.ndarray, contact: np.ndarray) -> pd.DataFrame:
    """One row per stride: start and end time, stride duration T (s), duty factor per leg and mean,
    phase shift phi (rear-pair touchdown to next front touchdown, fraction of T), number of flight
    phases (intervals with all four feet off the ground) and their total duration (s).
    A stride without a rear touchdown has phi = nan."""
    time = np.asarray(time, dtype=float)
    contact = np.asarray(contact, dtype=bool)
    dt = float(np.median(np.diff(time))) if len(time) > 1 else 0.0
    rear_td = rising_edges(contact[:, 2] | contact[:, 3])
    rows = []
    for k, st in enumerate(strides_from_contacts(contact)):
        seg = contact[st.start : st.end]
        T = time[st.end] - time[st.start]
        duty = seg.sum(axis=0) * dt / T
        rear = rear_td[(rear_td > st.start) & (rear_td < st.end)]
        phi = (time[st.end] - time[rear[0]]) / T if len(rear) else np.nan
        airborne = ~seg.any(axis=1)
        flights = len(rising_edges(np.r_[False, airborne])) if len(seg) else 0
        rows.append(
            {
                "stride": k,
                "t_start": time[st.start],
                "t_end": time[st.end],
                "stride_duration": T,
                "duty_FR": duty[0],
                "duty_FL": duty[1],
                "duty_RR": duty[2],
                "duty_RL": duty[3],
                "duty_factor": float(duty.mean()),
                "phase_shift": phi,
                "flight_phases": flights,
                "flight_time": airborne.sum() * dt,
                "rear_touchdowns": len(rear),
            }
        )
    return pd.DataFrame(rows, columns=STRIDE_COLUMNS)
