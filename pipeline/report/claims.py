"""The paper's claims of section IV.A (simulation) set beside what a sweep measured.

Each claim is a small rule evaluated on the sweep's table of runs and strides; the report says the
paper's words, our number, and whether they match by the stated rule (tolerances in the table).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from pipeline.analysis.sweeps import GAIT_PARAMETERS, feasible, medians

SYMBOL = {"duty_factor": "gamma", "phase_shift": "phi", "stride_duration": "T"}


@dataclass(frozen=True)
class Claim:
    speed: float
    param: str
    kind: str  # "optimal", "feasible_max", "feasible_min", "trend", "level"
    text: str  # the paper's words, condensed
    a: float = np.nan  # range low / bound / trend start / value
    b: float = np.nan  # range high / trend end / COT level


CLAIMS = [
    Claim(0.5, "duty_factor", "trend", "COT falls sharply from ~4 at 0.16 to 1.8 at 0.22", 0.16, 0.22),
    Claim(0.5, "duty_factor", "optimal", "0.22-0.30 optimal (consistently low COT)", 0.22, 0.30),
    Claim(0.5, "duty_factor", "trend_up", "beyond 0.50 (no flight phase) COT rises significantly", 0.50, 0.68),
    Claim(0.5, "duty_factor", "feasible_max", "fails beyond 0.68", 0.68),
    Claim(0.5, "phase_shift", "feasible_min", "below 0.32 the QP fails (tilts backward)", 0.32),
    Claim(0.5, "phase_shift", "trend", "COT falls from 2.7 at 0.32 to ~1.6 at 0.44", 0.32, 0.44),
    Claim(0.5, "phase_shift", "optimal", "0.44-0.52 optimal", 0.44, 0.52),
    Claim(0.5, "stride_duration", "trend", "COT falls from 2.4 at 0.14 s to 1.6 at ~0.24 s", 0.14, 0.24),
    Claim(0.5, "stride_duration", "optimal", "0.22-0.26 s most stable and efficient", 0.22, 0.26),
    Claim(0.5, "stride_duration", "feasible_max", "above 0.34 s hard to stabilise", 0.34),
    Claim(1.5, "duty_factor", "trend", "COT falls from ~2 at 0.18 to ~1.3 at 0.22, then stabilises", 0.18, 0.22),
    Claim(1.5, "duty_factor", "feasible_max", "above 0.60 unstable (not enough swing time)", 0.60),
    Claim(1.5, "phase_shift", "trend", "COT falls from ~1.7 at 0.36 to 1.5 at ~0.44", 0.36, 0.44),
    Claim(1.5, "phase_shift", "optimal", "0.44-0.52 lowest and most consistent", 0.44, 0.52),
    Claim(1.5, "phase_shift", "feasible_min", "below 0.36 no solution (tilts backward)", 0.36),
    Claim(1.5, "stride_duration", "trend", "COT falls from 0.16 to 0.34 s, to ~1.2", 0.16, 0.34),
    Claim(1.5, "stride_duration", "feasible_max", "above 0.34 s large pitch, < 30 strides", 0.34),
    Claim(2.5, "duty_factor", "trend", "COT falls from ~5 at 0.14 to 1.6 at 0.22", 0.14, 0.22),
    Claim(2.5, "duty_factor", "feasible_max", "fewer solutions above 0.50", 0.50),
    Claim(2.5, "phase_shift", "optimal", "nearly constant ~1.5; 0.44-0.52 optimal", 0.44, 0.52),
    Claim(2.5, "stride_duration", "trend", "COT falls from ~2.2 at 0.16 s to 1.2 at 0.34 s", 0.16, 0.34),
    Claim(2.5, "stride_duration", "feasible_max", "fails above 0.34 s", 0.34),
]
TOLERANCE = 0.04  # on parameter values (two grid steps)


def evaluate(claim: Claim, runs: pd.DataFrame, strides: pd.DataFrame, defaults: dict) -> tuple[str, str]:
    """(what we measured, verdict)."""
    med = medians(runs, strides, claim.speed, claim.param, defaults)
    lo, hi = feasible(runs, claim.speed, claim.param, defaults)
    if claim.kind in ("feasible_max", "feasible_min"):
        ours = hi if claim.kind == "feasible_max" else lo
        if np.isnan(ours):
            return "no steady run", "not tested"
        ok = abs(ours - claim.a) <= TOLERANCE
        side = "largest" if claim.kind == "feasible_max" else "smallest"
        return f"{side} steady value {ours:.2f} (steady {lo:.2f}-{hi:.2f})", "match" if ok else "differs"
    if not len(med):
        return "no steady run", "not tested"
    if claim.kind == "optimal":
        best = float(med.idxmin())
        near = med[med <= med.min() * 1.05].index
        text = f"minimum median COT {med.min():.2f} at {best:.2f}; within 5 %: {near.min():.2f}-{near.max():.2f}"
        return text, "match" if claim.a - TOLERANCE <= best <= claim.b + TOLERANCE else "differs"
    if claim.kind in ("trend", "trend_up"):
        seg = med[(med.index >= claim.a - 1e-9) & (med.index <= claim.b + 1e-9)]
        if len(seg) < 2:
            return f"only {len(seg)} steady value(s) in {claim.a:.2f}-{claim.b:.2f}", "not tested"
        first, last = float(seg.iloc[0]), float(seg.iloc[-1])
        rho = float(pd.Series(seg.values).corr(pd.Series(seg.index.to_numpy()), method="spearman"))
        falling = claim.kind == "trend"
        ok = (last < first and rho < 0) if falling else (last > first and rho > 0)
        text = (
            f"median COT {first:.2f} at {seg.index[0]:.2f} -> {last:.2f} at {seg.index[-1]:.2f} (Spearman {rho:+.2f})"
        )
        return text, "match" if ok else "differs"
    return "", "not evaluated"


def report(runs: pd.DataFrame, strides: pd.DataFrame, defaults: dict, title: str = "simulation, section IV.A") -> str:
    lines = [
        f"# The paper's claims ({title}) beside this run",
        "",
        "Rules: a trend matches when the median COT at the end of the paper's interval is on the stated side of",
        "the start and the Spearman correlation has the same sign; an optimum matches when our lowest median",
        f"lies in the paper's range (+-{TOLERANCE}); a feasibility bound matches within +-{TOLERANCE}.",
        "COT levels are not compared: the paper's Gazebo model and contact differ from this MuJoCo model.",
        "",
        "| speed (m/s) | parameter | paper | this run | verdict |",
        "|---|---|---|---|---|",
    ]
    counts: dict[str, int] = {}
    for c in CLAIMS:
        ours, verdict = evaluate(c, runs, strides, defaults)
        counts[verdict] = counts.get(verdict, 0) + 1
        lines.append(f"| {c.speed:g} | {SYMBOL[c.param]} | {c.text} | {ours} | {verdict} |")
    base = ", ".join(f"{SYMBOL[k]} {v:g}" for k, v in defaults.items())
    lines += [
        "",
        "Summary: " + ", ".join(f"{v} {k}" for k, v in sorted(counts.items())),
        "",
        f"Parameters varied one at a time around {base}.",
        "",
    ]
    return "\n".join(lines)


def metrics(runs: pd.DataFrame, strides: pd.DataFrame, defaults: dict) -> dict:
    counts = runs["status"].value_counts()
    out: dict = {"runs": int(len(runs))}
    out.update({f"runs_{k}": int(counts.get(k, 0)) for k in ("faithful", "unfaithful", "failed")})
    for speed in sorted(runs["speed"].unique()):
        key = f"v{speed:g}"
        out[key] = {}
        for param in GAIT_PARAMETERS:
            med = medians(runs, strides, speed, param, defaults)
            lo, hi = feasible(runs, speed, param, defaults)
            out[key][param] = {
                "steady_min": lo,
                "steady_max": hi,
                "best_value": float(med.idxmin()) if len(med) else None,
                "best_median_cot": float(med.min()) if len(med) else None,
            }
        default = medians(runs, strides, speed, "duty_factor", defaults)
        out[key]["default_median_cot"] = (
            float(default.get(round(defaults["duty_factor"], 3), np.nan)) if len(default) else None
        )
    return out


HARDWARE_CLAIMS = [
    Claim(0.5, "duty_factor", "optimal", "optimal duty factor about 0.30", 0.26, 0.34),
    Claim(0.5, "phase_shift", "trend", "smaller phase shifts cost more; COT falls as phi grows", 0.30, 0.62),
    Claim(0.5, "phase_shift", "optimal", "optimal phase shift about 0.64 (simulation: 0.50)", 0.60, 0.68),
    Claim(0.5, "stride_duration", "trend", "longer strides cost less", 0.14, 0.34),
    Claim(0.5, "stride_duration", "optimal", "0.36 s the most efficient", 0.34, 0.38),
]


def hardware_report(
    runs: pd.DataFrame,
    strides: pd.DataFrame,
    ground_runs: pd.DataFrame,
    ground_strides: pd.DataFrame,
    defaults: dict,
) -> str:
    """The paper's hardware claims (section IV.C) on the treadmill runs, and treadmill against ground
    simulation at the same gait parameters (0.5 m/s)."""
    sources = ", ".join(sorted(runs["source"].dropna().unique())) if len(runs) else "none"
    lines = ["", f"# Hardware claims (section IV.C) beside the treadmill runs (source: {sources})", ""]
    if "invalid" in set(runs.get("status", [])):
        bad = runs[runs["status"] == "invalid"]
        lines += [f"{len(bad)} log(s) did not validate and are left out: " + "; ".join(bad["reason"].str[:120]), ""]
    lines += ["| parameter | paper | this data | verdict |", "|---|---|---|---|"]
    for c in HARDWARE_CLAIMS:
        ours, verdict = evaluate(c, runs, strides, defaults)
        lines.append(f"| {SYMBOL[c.param]} | {c.text} | {ours} | {verdict} |")
    two = strides[(strides["cmd_duty_factor"] < 0.5) & strides["valid"].astype(bool)]["cot"] if len(strides) else []
    none = strides[(strides["cmd_duty_factor"] > 0.5) & strides["valid"].astype(bool)]["cot"] if len(strides) else []
    if len(two) and len(none):
        verdict = "match" if np.median(two) < np.median(none) else "differs"
        lines.append(
            f"| gamma | two flight phases (gamma < 0.5) cheaper than none (gamma > 0.5) | median COT "
            f"{np.median(two):.2f} against {np.median(none):.2f} | {verdict} |"
        )
    lines += [
        "",
        "## Treadmill (actuator model) against ground simulation (ideal torques), 0.5 m/s",
        "",
        "| parameter | value | ground median COT | treadmill median COT | ratio |",
        "|---|---|---|---|---|",
    ]
    spreads = {}
    for param in GAIT_PARAMETERS:
        g = medians(ground_runs, ground_strides, 0.5, param, defaults)
        t = medians(runs, strides, 0.5, param, defaults)
        common = [v for v in t.index if any(abs(v - u) < 1e-6 for u in g.index)]
        for v in common:
            gv = float(g[[u for u in g.index if abs(u - v) < 1e-6][0]])
            lines.append(f"| {SYMBOL[param]} | {v:.2f} | {gv:.2f} | {t[v]:.2f} | {t[v] / gv:.2f} |")
        if len(g) > 1 and len(t) > 1:
            spreads[param] = (float(g.max() / g.min()), float(t.max() / t.min()), float(g.idxmin()), float(t.idxmin()))
    lines += ["", "Direction of the sim-to-hardware differences the paper reports, in this model:", ""]
    for param, (gs, ts, gb, tb) in spreads.items():
        lines.append(
            f"* {SYMBOL[param]}: COT max/min {gs:.2f} on ground, {ts:.2f} on the treadmill; "
            f"best value {gb:.2f} on ground, {tb:.2f} on the treadmill"
        )
    return "\n".join(lines) + "\n"
