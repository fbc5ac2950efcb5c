"""Replicates: the uncertainty of a configuration's COT beyond the stride-to-stride spread.

COT per stride of a faithful run is a limit cycle's (the spread over its 30 strides is under 0.5 % in
most runs), so the boxes say nothing about how much a configuration's COT would move if the same gait
were reached differently.  A replicate is the same configuration run again with one physical
perturbation: the moment within the stride at which the standing robot starts to bound
(``protocol.start_phase``, the study's 0.61 shifted by multiples of ``ReplicateDesign.phase_step``),
which changes the whole transient (ramp, hold, gait change, settling) the recorded strides follow.  Each
replicate's COT is its median over its recorded strides; a configuration's 95 % interval is the
t-interval of the replicates' mean (``interval``).

Which configurations (``design``): those the claims' verdicts read: every value of a claimed optimum's
line whose median COT in the sweep lies within ``near`` of the line's lowest, and every trend's two
endpoints, where faithful in the sweep.  (Values further above the lowest median are not replicated:
the replicate spreads measured are a few per cent at most, see reports/claims.md.)
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from pipeline.analysis.sweeps import medians
from robot.schema import integer, number, section

# Student t quantiles (two-sided 95 %) by degrees of freedom
T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262, 10: 2.228}


@section
class ReplicateDesign:
    count: integer(ge=2, le=10) = 5  # replicates per configuration, the sweep's run counted as the first
    phase_step: number(gt=0.0, le=0.2) = 0.02  # start-phase shift between replicates (fraction of a stride)
    near: number(ge=0.0, le=1.0) = 0.10  # values of an optimum's line within this of its lowest median


def start_phases(base: float, design: ReplicateDesign) -> list[float]:
    """The replicates' start phases: the base first, then base + step, base - step, base + 2 step, ..."""
    out = [base]
    k = 1
    while len(out) < design.count:
        for sign in (1, -1):
            if len(out) < design.count:
                out.append(round((base + sign * k * design.phase_step) % 1.0, 6))
        k += 1
    return out


def interval(values: np.ndarray) -> tuple[float, float, float]:
    """(mean, low, high): the 95 % t-interval of the mean of ``values`` (NaN if fewer than two)."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if len(x) < 2:
        return (float(x.mean()) if len(x) else np.nan, np.nan, np.nan)
    half = T95.get(len(x) - 1, 1.96) * x.std(ddof=1) / np.sqrt(len(x))
    return float(x.mean()), float(x.mean() - half), float(x.mean() + half)


def design(claims, runs: pd.DataFrame, strides: pd.DataFrame, defaults: dict, near: float) -> list[tuple[float, dict]]:
    """(speed, gait {parameter: value}) of the configurations to replicate (module docstring)."""
    picks: dict[tuple, tuple[float, dict]] = {}
    for c in claims:
        med = medians(runs, strides, c.speed, c.param, defaults)
        if not len(med):
            continue
        if c.kind == "optimal":
            values = med[med <= med.min() * (1.0 + near)].index
        elif c.kind in ("trend", "significant"):
            values = [v for v in med.index if min(abs(v - c.a), abs(v - c.b)) < 1e-6]
        else:
            continue
        for v in values:
            gait = {**defaults, c.param: float(v)}
            picks[(round(c.speed, 6), *(round(gait[k], 6) for k in sorted(gait)))] = (c.speed, gait)
    return list(picks.values())


def intervals(replicates: pd.DataFrame, defaults: dict) -> pd.DataFrame:
    """Per replicated configuration and parameter line through it: speed, param, value, n, mean, low,
    high (the 95 % interval of the replicates' median COT), from the replicate runs' table (one row per
    run with speed, the gait, median_cot, status: only faithful replicates count)."""
    from pipeline.analysis.sweeps import varied

    rows = []
    ok = replicates[replicates["status"] == "faithful"]
    keys = ["speed", "duty_factor", "phase_shift", "stride_duration"]
    for key, group in ok.groupby(keys):
        mean, low, high = interval(group["median_cot"].to_numpy())
        conf = dict(zip(keys, key, strict=True))
        which = varied(pd.DataFrame([conf]), defaults).iloc[0]
        params = list(defaults) if which == "default" else [which]
        for p in params:
            spread = float(group["median_cot"].max() / group["median_cot"].min() - 1)
            rows.append(
                {
                    "speed": conf["speed"],
                    "param": p,
                    "value": conf[p],
                    "n": len(group),
                    "mean": mean,
                    "low": low,
                    "high": high,
                    "spread": spread,
                }
            )
    return pd.DataFrame(rows, columns=["speed", "param", "value", "n", "mean", "low", "high", "spread"])


def replicate_specs(study, picks: list[tuple[float, dict]], design_: ReplicateDesign) -> list:
    """The RunSpecs of the replicates beyond the first (the sweep's own run)."""
    specs = []
    base = study.run_spec()
    for speed, gait in picks:
        g = dataclasses.replace(base.gait, **{k: v for k, v in gait.items()})
        for phase in start_phases(base.protocol.start_phase, design_)[1:]:
            protocol = dataclasses.replace(base.protocol, start_phase=phase)
            specs.append(dataclasses.replace(base, speed=speed, gait=g, protocol=protocol))
    return specs
