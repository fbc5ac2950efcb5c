"""One-at-a-time sweep tables (``pipeline.study.sweep.aggregate``'s runs and strides): which gait parameter a
run varies, the median COT per value, the steady range of a parameter.  Pure functions on tables."""

from __future__ import annotations

import numpy as np
import pandas as pd

GAIT_PARAMETERS = ("duty_factor", "phase_shift", "stride_duration")
SYMBOL = {"duty_factor": "gamma", "phase_shift": "phi", "stride_duration": "T (s)"}


def varied(runs: pd.DataFrame, defaults: dict[str, float]) -> pd.Series:
    """Which gait parameter a run varies ("default" for the base gait, None for several)."""

    def one(row):
        off = [k for k, v in defaults.items() if abs(row[k] - v) > 1e-9]
        return off[0] if len(off) == 1 else ("default" if not off else None)

    return runs.apply(one, axis=1)


def _steady(runs: pd.DataFrame, speed: float, param: str, defaults: dict[str, float]) -> pd.DataFrame:
    runs = runs.assign(param=varied(runs, defaults))
    sel = np.isclose(runs["speed"], speed) & runs["param"].isin([param, "default"]) & (runs["status"] == "faithful")
    return runs[sel]


def medians(
    runs: pd.DataFrame, strides: pd.DataFrame, speed: float, param: str, defaults: dict[str, float]
) -> pd.Series:
    """Median COT per value of ``param`` over the faithful runs at ``speed`` (index: value)."""
    at = _steady(runs, speed, param, defaults)
    if not len(strides) or not len(at):
        return pd.Series(dtype=float)
    s = strides[strides["run"].isin(at["run"]) & strides["valid"].astype(bool)]
    return s.groupby(s[f"cmd_{param}"].round(3))["cot"].median().sort_index()


def feasible(runs: pd.DataFrame, speed: float, param: str, defaults: dict[str, float]) -> tuple[float, float]:
    """The smallest and largest faithful value of ``param`` at ``speed`` (NaN if none)."""
    at = _steady(runs, speed, param, defaults)
    return (float(at[param].min()), float(at[param].max())) if len(at) else (np.nan, np.nan)


def find_run(runs: pd.DataFrame, speed: float, gait: dict[str, float]) -> pd.Series | None:
    """The row of the run at ``speed`` with ``gait`` ({parameter: value}), or None."""
    sel = np.isclose(runs["speed"], speed)
    for k, v in gait.items():
        sel &= np.isclose(runs[k], v)
    hits = runs[sel]
    return hits.iloc[0] if len(hits) else None


def figure4_runs(runs: pd.DataFrame, defaults: dict[str, float], power_speed: float, power_stride_durations):
    """Fig. 4's runs: (stride duration, the run's row or None) for the default gait with each of the
    stride durations at ``power_speed``."""
    return [
        (float(T), find_run(runs, power_speed, {**defaults, "stride_duration": float(T)}))
        for T in power_stride_durations
    ]


def is_figure_run(speed: float, gait: dict[str, float], defaults: dict[str, float], sweep) -> bool:
    """Whether a run of the sweep is one Fig. 1 or Fig. 4 reads (its per-tick log is kept): the default gait
    at any speed, and Fig. 4's stride durations (``sweep.power_stride_durations``) at ``sweep.power_speed``."""
    same = all(np.isclose(gait[k], defaults[k]) for k in ("duty_factor", "phase_shift"))
    if not same:
        return False
    if np.isclose(gait["stride_duration"], defaults["stride_duration"]):
        return True
    at_speed = np.isclose(speed, sweep.power_speed)
    return bool(at_speed and np.any(np.isclose(gait["stride_duration"], sweep.power_stride_durations)))
