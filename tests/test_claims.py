"""The strict claim rules (pipeline/report/claims.py) on constructed tables: magnitudes, regimes, closed
bounds, resolved optima; and the replicates' intervals on a case with a known spread."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from pipeline.report.claims import Claim, across, evaluate
from pipeline.study.replicates import ReplicateDesign, interval, intervals, start_phases

DEFAULTS = {"duty_factor": 0.22, "phase_shift": 0.5, "stride_duration": 0.22}


def tables(values: dict[float, float], status: dict[float, str] | None = None, flights: int = 2, speed=0.5):
    """A gamma line at ``speed``: runs (statuses) and 30 strides each at the given median COT."""
    runs, strides = [], []
    for v, cot in values.items():
        name = f"g{v:.2f}"
        runs.append(
            {
                "run": name,
                "speed": speed,
                "duty_factor": v,
                "phase_shift": 0.5,
                "stride_duration": 0.22,
                "status": (status or {}).get(v, "faithful"),
            }
        )
        for k in range(30):
            strides.append(
                {
                    "run": name,
                    "cmd_duty_factor": v,
                    "cmd_phase_shift": 0.5,
                    "cmd_stride_duration": 0.22,
                    "valid": True,
                    "cot": cot * (1 + 0.001 * (k - 15)),
                    "flight_phases": flights,
                }
            )
    return pd.DataFrame(runs), pd.DataFrame(strides)


def test_a_trend_needs_its_magnitude():
    claim = Claim(0.5, "duty_factor", "trend", "falls sharply from 4 at 0.16 to 1.8 at 0.22", 0.16, 0.22, 4.0, 1.8)
    runs, strides = tables({0.16: 2.33, 0.18: 2.3, 0.20: 2.29, 0.22: 2.27})  # -2.6 % against the paper's -55 %
    text, verdict = evaluate(claim, runs, strides, DEFAULTS)
    assert verdict == "differs" and "r -3%" in text and "paper r -55%" in text
    runs, strides = tables({0.16: 4.4, 0.18: 3.0, 0.20: 2.3, 0.22: 2.0})  # -55 %
    assert evaluate(claim, runs, strides, DEFAULTS)[1] == "match"
    runs, strides = tables({0.16: 4.4, 0.22: 2.0}, {0.16: "failed"})  # an endpoint not faithful: not replaced
    text, verdict = evaluate(claim, runs, strides, DEFAULTS)
    assert verdict == "not tested" and "0.16 (failed)" in text


def test_significant_needs_the_regime():
    claim = Claim(
        0.5,
        "duty_factor",
        "significant",
        "beyond 0.50 (no flight) rises significantly",
        0.50,
        0.68,
        direction=+1,
        regime="no flight",
    )
    values = {0.50: 1.5, 0.58: 1.7, 0.68: 2.0}
    runs, strides = tables(values, flights=0)
    assert evaluate(claim, runs, strides, DEFAULTS)[1] == "match"
    runs, strides = tables(values, flights=2)  # the robot still flies: not the stated regime
    assert evaluate(claim, runs, strides, DEFAULTS)[1] == "differs"
    runs, strides = tables({0.50: 1.5, 0.68: 1.6}, flights=0)  # +7 %: not significant
    assert evaluate(claim, runs, strides, DEFAULTS)[1] == "differs"


def test_a_bound_at_the_grid_edge_is_not_established():
    claim = Claim(0.5, "duty_factor", "feasible_max", "fails beyond 0.68", 0.68)
    runs, strides = tables({0.60: 1.6, 0.64: 1.7, 0.68: 1.8})
    text, verdict = evaluate(claim, runs, strides, DEFAULTS)
    assert verdict == "not established" and "grid's edge" in text
    runs, strides = tables({0.60: 1.6, 0.64: 1.7, 0.68: 1.8, 0.70: 2.0}, {0.70: "failed"})
    text, verdict = evaluate(claim, runs, strides, DEFAULTS)
    assert verdict == "match" and "closed by failed at 0.70" in text
    runs, strides = tables({0.64: 1.7, 0.68: 1.8, 0.72: 2.0, 0.74: 2.0, 0.76: 2.0}, {0.76: "unfaithful"})
    assert evaluate(claim, runs, strides, DEFAULTS)[1] == "differs"  # 0.74: beyond the +-0.04


def test_an_optimum_must_be_resolved():
    claim = Claim(0.5, "duty_factor", "optimal", "0.22-0.30 optimal", 0.22, 0.30)
    runs, strides = tables({0.18: 2.0, 0.22: 1.8, 0.26: 1.6, 0.30: 1.7, 0.34: 1.62})
    assert evaluate(claim, runs, strides, DEFAULTS)[1] == "not resolved"  # no intervals
    iv = pd.DataFrame(
        [
            {
                "speed": 0.5,
                "param": "duty_factor",
                "value": v,
                "n": 5,
                "mean": m * 1.005,
                "low": m * 0.99,
                "high": m * 1.01,
            }
            for v, m in ((0.18, 2.0), (0.22, 1.8), (0.26, 1.6), (0.30, 1.7), (0.34, 1.62))
        ]
    )
    text, verdict = evaluate(claim, runs, strides, DEFAULTS, iv)
    assert verdict == "not resolved" and "0.34" in text  # 1.62 +- 1 % overlaps 1.6 +- 1 %
    # the interval is the replicates' mean's, and says so
    assert "lowest median COT 1.60 at 0.26 (its 5 replicates' mean 1.61, 95 % interval 1.58-1.62)" in text
    iv.loc[iv["value"] == 0.34, ["low", "high"]] = (1.70, 1.75)
    assert evaluate(claim, runs, strides, DEFAULTS, iv)[1] == "match"
    runs, strides = tables({0.18: 2.0, 0.26: 1.7, 0.40: 1.5})
    assert evaluate(claim, runs, strides, DEFAULTS, iv)[1] == "differs"  # lowest at 0.40


def test_nearly_constant():
    claim = Claim(0.5, "duty_factor", "constant", "nearly constant", 0.20, 0.30, 1.5, 1.5)
    assert evaluate(claim, *tables({0.20: 1.50, 0.26: 1.55, 0.30: 1.60}), DEFAULTS)[1] == "match"
    assert evaluate(claim, *tables({0.20: 1.50, 0.26: 1.55, 0.30: 1.70}), DEFAULTS)[1] == "differs"


def test_replicate_interval_on_a_known_spread():
    rng = np.random.default_rng(0)
    # many draws of 5 replicates from N(2, 0.05): the 95 % t-interval covers the mean about 95 % of the time
    hits = 0
    for _ in range(2000):
        mean, low, high = interval(rng.normal(2.0, 0.05, size=5))
        hits += low <= 2.0 <= high
    assert 0.93 <= hits / 2000 <= 0.97
    mean, low, high = interval(np.array([1.0, 1.1, 0.9, 1.0, 1.0]))
    assert mean == pytest.approx(1.0) and high - mean == pytest.approx(
        2.776 * np.std([1, 1.1, 0.9, 1, 1], ddof=1) / 5**0.5
    )
    assert np.isnan(interval(np.array([1.0]))[1])


def test_replicates_start_phases_and_intervals_table():
    assert start_phases(0.61, ReplicateDesign(count=5, phase_step=0.02)) == [0.61, 0.63, 0.59, 0.65, 0.57]
    reps = pd.DataFrame(
        [
            {
                "speed": 0.5,
                "duty_factor": 0.26,
                "phase_shift": 0.5,
                "stride_duration": 0.22,
                "status": "faithful",
                "median_cot": c,
            }
            for c in (1.60, 1.62, 1.58, 1.61, 1.59)
        ]
        + [
            {
                "speed": 0.5,
                "duty_factor": 0.26,
                "phase_shift": 0.5,
                "stride_duration": 0.22,
                "status": "failed",
                "median_cot": np.nan,
            }
        ]
    )
    iv = intervals(reps, DEFAULTS)
    assert len(iv) == 1 and iv.iloc[0]["n"] == 5 and iv.iloc[0]["param"] == "duty_factor"
    assert iv.iloc[0]["low"] < 1.60 < iv.iloc[0]["high"]


def test_the_verdict_under_every_model():
    assert across({"reference": "match", "paper's law": "match"}) == "match"
    # a flip names each model's verdict
    assert across({"reference": "match", "paper's law": "differs"}) == (
        "flips with the model: match under reference; differs under paper's law"
    )
    # a controller that could not test the claim neither confirms nor contradicts it
    assert across({"reference": "differs", "paper's law": "not tested"}) == "differs (tested under reference only)"
    assert across({"reference": "not tested", "paper's law": "not tested"}) == "not tested"
