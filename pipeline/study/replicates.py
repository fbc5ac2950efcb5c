"""Replicates: the uncertainty of a configuration's COT beyond the stride-to-stride spread.

COT per stride of a faithful run is a limit cycle's (the spread over its 30 strides is under 0.5 % in
most runs), so the boxes say nothing about how much a configuration's COT would move if the same gait
were reached differently, or by a robot a little different.  A replicate is the same configuration run
again with small physical and controller perturbations (``replicate_spec``), each of which a real robot
has and a single simulated run fixes:

* the moment within the stride at which the standing robot starts to bound (``protocol.start_phase``,
  the study's 0.61 shifted by multiples of ``ReplicateDesign.phase_step``), which changes the whole
  transient (ramp, hold, gait change, settling) the recorded strides follow;
* the phase of the stride at which the MPC replans (``controller.mpc.solve_offset``, spread over its
  period): the plans, and the forces they ask for, change with it;
* the robot's mass and inertia, every body's scaled by 1 +- ``mass_step`` (``sim.mass_scale``; the
  controller keeps its nominal model, as a robot carrying a little more or less than its model does);
* a sideways push on the trunk at the start of the settle phase (``protocol.push``, +-``push`` N s).

Replicate 0 is the configuration itself.  From replicate 1 on, the signs of the start-phase shift, the
mass change and the push follow the rows of a two-level factorial design (+-, +-, +-; ``SIGNS``), so that
over four replicates no perturbation is confounded with another.  Each replicate's COT is its median over
its recorded strides; a configuration's 95 % interval is the t-interval of the replicates' mean
(``interval``), and ``prediction`` the 95 % interval in which one more replicate would fall.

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
    solve_offsets: bool = True  # the MPC's replanning phase spread over the replicates
    mass_step: number(ge=0.0, le=0.1) = 0.02  # every body's mass and inertia scaled by 1 +- this
    push: number(ge=0.0, le=20.0, unit="N s") = 2.0  # the sideways push at the settle phase's start


#: replicate k >= 1: the signs of (start-phase shift, mass change, push), row (k - 1) % 4; the start
#: phase's shift grows by a step every two replicates (``start_phases``)
SIGNS = ((1, 1, 1), (-1, -1, 1), (1, -1, -1), (-1, 1, -1))


def replicate_spec(spec, k: int, design: ReplicateDesign):
    """The RunSpec of replicate ``k`` of ``spec`` (module docstring; 0: ``spec`` itself)."""
    if k == 0:
        return spec
    _, mass_sign, push_sign = SIGNS[(k - 1) % 4]
    phase = start_phases(spec.protocol.start_phase, dataclasses.replace(design, count=k + 1))[k]
    protocol = dataclasses.replace(spec.protocol, start_phase=phase, push=(0.0, push_sign * design.push))
    sim = dataclasses.replace(spec.sim, mass_scale=round(spec.sim.mass_scale * (1.0 + mass_sign * design.mass_step), 6))
    controller = spec.controller
    if design.solve_offsets and controller.stance_law == "mpc":
        period = controller.mpc.period_ticks
        mpc = dataclasses.replace(controller.mpc, solve_offset=(k * period // max(design.count, 2)) % period)
        controller = dataclasses.replace(controller, mpc=mpc)
    return dataclasses.replace(spec, protocol=protocol, sim=sim, controller=controller)


def replicate_runs(spec, design: ReplicateDesign) -> list:
    """The RunSpecs of all ``design.count`` replicates of ``spec``, itself first."""
    return [replicate_spec(spec, k, design) for k in range(design.count)]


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


def prediction(values: np.ndarray) -> tuple[float, float]:
    """(low, high): the 95 % prediction interval of one more value like ``values`` (mean +- t s
    sqrt(1 + 1/n); NaN if fewer than two)."""
    x = np.sort(np.asarray(values, dtype=float))  # summed in one order, whatever the runs' order
    x = x[np.isfinite(x)]
    if len(x) < 2:
        return np.nan, np.nan
    half = T95.get(len(x) - 1, 1.96) * x.std(ddof=1) * np.sqrt(1.0 + 1.0 / len(x))
    return float(x.mean() - half), float(x.mean() + half)


def interval(values: np.ndarray) -> tuple[float, float, float]:
    """(mean, low, high): the 95 % t-interval of the mean of ``values`` (NaN if fewer than two)."""
    x = np.sort(np.asarray(values, dtype=float))  # summed in one order, whatever the runs' order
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
        specs += replicate_runs(dataclasses.replace(base, speed=speed, gait=g), design_)[1:]
    return specs
