"""Feasible region of one-at-a-time gait changes (paper section IV.A), set beside the paper's statements:
per speed and parameter, which values bound steadily and which failed and why, with the gait measured
from contacts.  Written by the claims stage (``pipeline.stages.claims``).
"""

from __future__ import annotations

import pandas as pd

from pipeline.analysis.sweeps import GAIT_PARAMETERS, SYMBOL, varied

#: The paper's feasible ranges as its text states them (section IV.A); None where it gives no bound.
PAPER_RANGES = {
    (0.5, "duty_factor"): ("0.16", "0.68", "fails beyond 0.68 (no time to swing)"),
    (0.5, "phase_shift"): ("0.32", "0.68", "below 0.32 tilts backward, QP fails"),
    (0.5, "stride_duration"): ("0.14", "0.34", "above 0.34 height and rotation hard to stabilise"),
    (1.5, "duty_factor"): ("0.18", "0.60", "above 0.60 not enough swing time"),
    (1.5, "phase_shift"): ("0.36", "~0.68", "below 0.36 tilts backward; above 0.60 unpredictable"),
    (1.5, "stride_duration"): ("0.16", "0.34", "above 0.34 large pitch, fewer than 30 strides"),
    (2.5, "duty_factor"): ("0.14", "0.50", "few solutions above 0.50"),
    (2.5, "phase_shift"): ("~0.44", "~0.52", "very few solutions; small changes tilt the trunk"),
    (2.5, "stride_duration"): ("0.16", "0.34", "same failure pattern above 0.34"),
}


def contiguous(values: list[float]) -> str:
    if not values:
        return "none"
    values = sorted(values)
    spans, start, prev = [], values[0], values[0]
    for v in values[1:]:
        if v - prev > 0.021:
            spans.append((start, prev))
            start = v
        prev = v
    spans.append((start, prev))
    return ", ".join(f"{a:.2f}" if a == b else f"{a:.2f}-{b:.2f}" for a, b in spans)


def report(runs: pd.DataFrame, strides: pd.DataFrame, defaults: dict[str, float]) -> str:
    """Per speed and parameter: the values the robot executed faithfully, those it ran but not as
    commanded (and the check it missed most often), those that failed (and why), beside the paper's range."""
    runs = runs.assign(param=varied(runs, defaults))
    lines = [
        "# Feasible region of the bound, one gait parameter at a time",
        "",
        "Each value was run with the protocol of conf/ (stand, ramp, hold, gradual change, settle, record), the",
        f"others at gamma {defaults['duty_factor']:g}, phi {defaults['phase_shift']:g}, "
        f"T {defaults['stride_duration']:g} s.",
        "**faithful**: the robot executed the commanded gait (pipeline/analysis/faithful.py: duty factor,",
        "phases, stride, flights, speed, eq. 2 posture, torque and speed limits, measured from physics-step",
        "contacts); **unfaithful**: it ran but did not; **failed**: a failure criterion stopped it.",
        "",
        "| speed (m/s) | parameter | faithful (ours) | paper's range | unfaithful: values (first missed check) "
        "| failed: values (reason) |",
        "|---|---|---|---|---|---|",
    ]
    for speed in sorted(runs["speed"].unique()):
        at = runs[runs["speed"] == speed]
        default = at[at["param"] == "default"]
        for param in GAIT_PARAMETERS:
            sub = pd.concat([at[at["param"] == param], default]).sort_values(param)
            ok = sub.loc[sub["status"] == "faithful", param].tolist()
            unf = sub[sub["status"] == "unfaithful"]
            bad = sub[sub["status"] == "failed"]
            lo, hi, note = PAPER_RANGES.get((round(speed, 2), param), ("?", "?", ""))
            lines.append(
                f"| {speed:.1f} | {SYMBOL[param]} | {contiguous(ok)} | {lo} - {hi} ({note}) | "
                f"{_grouped(unf, param, _first_check)} | {_grouped(bad, param, _failure)} |"
            )
    return "\n".join(lines) + "\n"


def _first_check(reason: str) -> str:
    return str(reason).split(";")[0].split("(")[0].strip()


def _failure(reason: str) -> str:
    return str(reason).split(" at t =")[0]


def _grouped(rows: pd.DataFrame, param: str, why) -> str:
    """'0.14-0.18, 0.30 (speed 1.2 m/s for 1.5)' style: runs of values with the same reason kind."""
    if not len(rows):
        return "none"
    kinds: dict[str, list[float]] = {}
    for _, r in rows.iterrows():
        key = why(r["reason"])
        key = key.split(" for ")[0] if key.startswith(("speed", "duty", "stride", "phase")) else key
        kinds.setdefault(key.split(" ")[0] if len(key) > 40 else key, []).append(r[param])
    return "; ".join(f"{contiguous(v)} ({k})" for k, v in kinds.items())
