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
    runs = runs.assign(param=varied(runs, defaults))
    lines = [
        "# Feasible region of the bound, one gait parameter at a time",
        "",
        "Each value was run with the protocol of conf/protocol (stand, ramp, hold, gradual change, settle, record);",
        f"the others at gamma {defaults['duty_factor']:g}, phi {defaults['phase_shift']:g}, "
        f"T {defaults['stride_duration']:g} s.  'ok' = every stride recorded without a failure",
        "criterion firing (tilt > 60 deg, trunk below 0.15 m, a body other than a foot on the ground, speed off",
        "by more than 30 %, repeated QP failure, non-finite state).",
        "",
        "| speed (m/s) | parameter | bounds steadily (ours) | paper's range | paper's note | failures (ours) |",
        "|---|---|---|---|---|---|",
    ]
    for speed in sorted(runs["speed"].unique()):
        at = runs[runs["speed"] == speed]
        default = at[at["param"] == "default"]
        for param in GAIT_PARAMETERS:
            sub = pd.concat([at[at["param"] == param], default])
            ok = sub.loc[sub["status"] == "ok", param].tolist()
            bad = sub[sub["status"] != "ok"].sort_values(param)
            reasons = (
                "; ".join(f"{r[param]:.2f}: {r['reason'].split(' at t =')[0]}" for _, r in bad.iterrows()) or "none"
            )
            lo, hi, note = PAPER_RANGES.get((round(speed, 2), param), ("?", "?", ""))
            lines.append(f"| {speed:.1f} | {SYMBOL[param]} | {contiguous(ok)} | {lo} - {hi} | {note} | {reasons} |")
    if len(strides):
        lines += [
            "",
            "## Measured gait of the steady runs (mean over the recorded strides)",
            "",
            "| speed | gamma cmd | gamma meas | phi cmd | phi meas | T cmd | T meas | strides with two flights |",
            "|---|---|---|---|---|---|---|---|",
        ]
        g = strides.groupby(["speed", "cmd_duty_factor", "cmd_phase_shift", "cmd_stride_duration"])
        for (v, gc, pc, tc), s in g:
            lines.append(
                f"| {v:.1f} | {gc:.2f} | {s['duty_factor'].mean():.3f} | {pc:.2f} | {s['phase_shift'].mean():.3f} | "
                f"{tc:.2f} | {s['stride_duration'].mean():.4f} | {(s['flight_phases'] >= 2).sum()}/{len(s)} |"
            )
    return "\n".join(lines) + "\n"
