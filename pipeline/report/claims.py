"""The paper's claims (section IV.A, simulation; IV.C, hardware) scored strictly against a sweep, on
faithful runs only (``pipeline.analysis.faithful``), each verdict with its numbers.

The rules (``RULES``, printed at the top of the report):

* **trend with numbers** ("COT falls from 2.7 at 0.32 to 1.6 at 0.44"): both endpoints faithful, the sign
  of our relative change r = (end - start) / start that of the paper's, and 0.5 <= r_ours / r_paper <= 2;
* **trend without numbers** ("longer strides cost less"): both endpoints faithful and the sign agrees;
* **significant** ("beyond 0.50 (no flight phase) COT rises significantly"): both endpoints faithful,
  |r| >= 20 % in the stated direction and the stated regime present in the measured strides (no flight
  phase in every recorded stride of the runs beyond the threshold);
* **optimum** ("0.22-0.30 optimal"): our lowest median lies in the paper's range +- 0.02, and is resolved
  by the uncertainty (``uncertainty``: its 95 % interval below the interval of every faithful value
  outside that window); without intervals, or with overlapping ones, "not resolved";
* **feasibility bound** ("fails beyond 0.68"): our last faithful value within +- 0.04 of the paper's, and
  closed by an observed failure or unfaithful run next to it on the grid; at the grid's edge, "not
  established";
* **nearly constant**: max / min of the medians over the paper's range <= 1.10;
* **levels** (the paper's COT numbers) are reported beside ours (+- 30 % marked), not scored.

Verdicts: match, differs, not resolved, not established, not tested (an endpoint or every value not
faithful).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from pipeline.analysis.sweeps import GAIT_PARAMETERS, feasible, medians, varied

SYMBOL = {"duty_factor": "gamma", "phase_shift": "phi", "stride_duration": "T"}
OPTIMUM_WINDOW = 0.02
BOUND_TOLERANCE = 0.04
TREND_FACTOR = 2.0
SIGNIFICANT = 0.20
CONSTANT = 1.10
LEVEL = 0.30

RULES = [
    "* trend with numbers: both endpoints faithful, the same sign of the relative change r = (end - start) /",
    f"  start as the paper's, and 1/{TREND_FACTOR:g} <= r_ours / r_paper <= {TREND_FACTOR:g};",
    "* trend without numbers: both endpoints faithful and the sign agrees;",
    f"* significant: |r| >= {SIGNIFICANT:.0%} in the stated direction, and the stated regime in the measured strides;",
    f"* optimum: the lowest median in the paper's range +- {OPTIMUM_WINDOW}, its 95 % interval below that of every",
    "  faithful value outside the window (else 'not resolved');",
    f"* feasibility bound: within +- {BOUND_TOLERANCE}, closed by an observed failure or unfaithful run next to it",
    "  (at the grid's edge: 'not established');",
    f"* nearly constant: max / min of the medians over the paper's range <= {CONSTANT:.2f};",
    f"* levels: the paper's COT beside ours (within +- {LEVEL:.0%} marked), not scored.",
]


@dataclass(frozen=True)
class Claim:
    speed: float
    param: str
    kind: str  # "trend", "significant", "optimal", "feasible_max", "feasible_min", "constant"
    text: str  # the paper's words, condensed
    a: float = np.nan  # range low / bound / trend start
    b: float = np.nan  # range high / trend end
    cot_a: float = np.nan  # the paper's COT at a (trends with numbers), NaN if not given
    cot_b: float = np.nan
    direction: int = -1  # trends: -1 falls, +1 rises
    regime: str = ""  # "no flight": the strides beyond a must have no flight phase


CLAIMS = [
    Claim(0.5, "duty_factor", "trend", "COT falls sharply from ~4 at 0.16 to 1.8 at 0.22", 0.16, 0.22, 4.0, 1.8),
    Claim(0.5, "duty_factor", "optimal", "0.22-0.30 optimal (consistently low COT)", 0.22, 0.30),
    Claim(
        0.5,
        "duty_factor",
        "significant",
        "beyond 0.50 (no flight phase) COT rises significantly",
        0.50,
        0.68,
        direction=+1,
        regime="no flight",
    ),
    Claim(0.5, "duty_factor", "feasible_max", "fails beyond 0.68", 0.68),
    Claim(0.5, "phase_shift", "feasible_min", "below 0.32 the QP fails (tilts backward)", 0.32),
    Claim(0.5, "phase_shift", "trend", "COT falls from 2.7 at 0.32 to ~1.6 at 0.44", 0.32, 0.44, 2.7, 1.6),
    Claim(0.5, "phase_shift", "optimal", "0.44-0.52 optimal", 0.44, 0.52),
    Claim(0.5, "stride_duration", "trend", "COT falls from 2.4 at 0.14 s to 1.6 at ~0.24 s", 0.14, 0.24, 2.4, 1.6),
    Claim(0.5, "stride_duration", "optimal", "0.22-0.26 s most stable and efficient", 0.22, 0.26),
    Claim(0.5, "stride_duration", "feasible_max", "above 0.34 s hard to stabilise", 0.34),
    Claim(
        1.5, "duty_factor", "trend", "COT falls from ~2 at 0.18 to ~1.3 at 0.22, then stabilises", 0.18, 0.22, 2.0, 1.3
    ),
    Claim(1.5, "duty_factor", "feasible_max", "above 0.60 unstable (not enough swing time)", 0.60),
    Claim(1.5, "phase_shift", "trend", "COT falls from ~1.7 at 0.36 to 1.5 at ~0.44", 0.36, 0.44, 1.7, 1.5),
    Claim(1.5, "phase_shift", "optimal", "0.44-0.52 lowest and most consistent", 0.44, 0.52),
    Claim(1.5, "phase_shift", "feasible_min", "below 0.36 no solution (tilts backward)", 0.36),
    Claim(1.5, "stride_duration", "trend", "COT falls from 0.16 to 0.34 s, to ~1.2", 0.16, 0.34, np.nan, 1.2),
    Claim(1.5, "stride_duration", "feasible_max", "above 0.34 s large pitch, < 30 strides", 0.34),
    Claim(2.5, "duty_factor", "trend", "COT falls from ~5 at 0.14 to 1.6 at 0.22", 0.14, 0.22, 5.0, 1.6),
    Claim(2.5, "duty_factor", "feasible_max", "fewer solutions above 0.50", 0.50),
    Claim(2.5, "phase_shift", "constant", "nearly constant ~1.5 over 0.44-0.52", 0.44, 0.52, 1.5, 1.5),
    Claim(2.5, "phase_shift", "optimal", "0.44-0.52 optimal", 0.44, 0.52),
    Claim(2.5, "stride_duration", "trend", "COT falls from ~2.2 at 0.16 s to 1.2 at 0.34 s", 0.16, 0.34, 2.2, 1.2),
    Claim(2.5, "stride_duration", "feasible_max", "fails above 0.34 s", 0.34),
]

HARDWARE_CLAIMS = [
    Claim(0.5, "duty_factor", "optimal", "optimal duty factor about 0.30", 0.30, 0.30),
    Claim(0.5, "phase_shift", "trend", "smaller phase shifts cost more; COT falls as phi grows", 0.30, 0.62),
    Claim(0.5, "phase_shift", "optimal", "optimal phase shift about 0.64 (simulation: 0.50)", 0.64, 0.64),
    Claim(0.5, "stride_duration", "trend", "longer strides cost less", 0.14, 0.34),
    Claim(0.5, "stride_duration", "optimal", "0.36 s the most efficient", 0.36, 0.36),
]


def paper_values() -> list[tuple[float, str, float, float]]:
    """The COT values the paper reports (speed, parameter, value, COT): its trends' endpoints."""
    out = []
    for c in CLAIMS:
        for x, cot in ((c.a, c.cot_a), (c.b, c.cot_b)):
            if c.kind in ("trend", "constant") and np.isfinite(cot):
                out.append((c.speed, c.param, x, cot))
    return out


def _at(values: pd.Index, x: float) -> float | None:
    hits = [v for v in values if abs(v - x) < 1e-6]
    return hits[0] if hits else None


def _line(runs: pd.DataFrame, speed: float, param: str, defaults: dict) -> pd.DataFrame:
    at = runs[np.isclose(runs["speed"], speed)]
    at = at.assign(param=varied(at, defaults))
    return at[at["param"].isin([param, "default"])].sort_values(param)


def evaluate(
    claim: Claim, runs: pd.DataFrame, strides: pd.DataFrame, defaults: dict, intervals: pd.DataFrame | None = None
) -> tuple[str, str]:
    """(what we measured, verdict) of one claim; ``intervals``: per (speed, parameter, value) the 95 %
    interval of the COT (columns speed, param, value, low, high), or None."""
    line = _line(runs, claim.speed, claim.param, defaults)
    if not len(line):
        return "not in the sweep", "not tested"
    med = medians(runs, strides, claim.speed, claim.param, defaults)
    status = {round(float(r[claim.param]), 6): r["status"] for _, r in line.iterrows()}
    if claim.kind in ("feasible_max", "feasible_min"):
        return _bound(claim, line)
    if claim.kind == "optimal":
        return _optimum(claim, med, intervals)
    if claim.kind == "constant":
        seg = med[(med.index >= claim.a - 1e-9) & (med.index <= claim.b + 1e-9)]
        if len(seg) < 2:
            return f"{len(seg)} faithful value(s) in {claim.a:.2f}-{claim.b:.2f}", "not tested"
        ratio = float(seg.max() / seg.min())
        return (
            f"median COT {seg.min():.2f}-{seg.max():.2f} over {claim.a:.2f}-{claim.b:.2f}: max/min {ratio:.3f}"
            + _level(claim, float(seg.median())),
            "match" if ratio <= CONSTANT else "differs",
        )
    # trends
    a, b = _at(med.index, claim.a), _at(med.index, claim.b)
    missing = [f"{x:.2f} ({status.get(round(x, 6), 'not run')})" for x, k in ((claim.a, a), (claim.b, b)) if k is None]
    if missing:
        return "endpoint not faithful: " + ", ".join(missing), "not tested"
    first, last = float(med[a]), float(med[b])
    r = (last - first) / first
    text = f"median COT {first:.2f} at {claim.a:.2f} -> {last:.2f} at {claim.b:.2f} (r {r:+.0%})"
    if claim.kind == "significant":
        beyond = line[(line[claim.param] > claim.a + 1e-9) & (line[claim.param] <= claim.b + 1e-9)]
        regime = True
        if claim.regime == "no flight" and len(strides):
            s = strides[strides["run"].isin(beyond["run"])]
            regime = bool(len(s)) and bool((s["flight_phases"] == 0).all())
            text += f"; strides without flight beyond {claim.a:.2f}: {(s['flight_phases'] == 0).mean():.0%}"
        ok = regime and np.sign(r) == claim.direction and abs(r) >= SIGNIFICANT
        return text, "match" if ok else "differs"
    if np.isfinite(claim.cot_a) and np.isfinite(claim.cot_b):
        r_paper = (claim.cot_b - claim.cot_a) / claim.cot_a
        ratio = r / r_paper
        text += f"; paper r {r_paper:+.0%}, ratio {ratio:.2f}" + _level(claim, first, last)
        ok = np.sign(r) == np.sign(r_paper) and 1 / TREND_FACTOR <= ratio <= TREND_FACTOR
        return text, "match" if ok else "differs"
    if np.isfinite(claim.cot_b):
        text += _level(claim, None, last)
    return text, "match" if np.sign(r) == claim.direction else "differs"


def _level(claim: Claim, first: float | None, last: float | None = None) -> str:
    parts = []
    for ours, paper, x in ((first, claim.cot_a, claim.a), (last, claim.cot_b, claim.b)):
        if ours is None or not np.isfinite(paper):
            continue
        mark = "within 30 %" if abs(ours / paper - 1) <= LEVEL else "outside 30 %"
        parts.append(f"level at {x:.2f}: ours {ours:.2f}, paper {paper:g} ({mark})")
    return ("; " + "; ".join(parts)) if parts else ""


def _bound(claim: Claim, line: pd.DataFrame) -> tuple[str, str]:
    values = line[claim.param].to_numpy()
    faithful = (line["status"] == "faithful").to_numpy()
    if not faithful.any():
        return "no faithful value", "not tested"
    upper = claim.kind == "feasible_max"
    # the contiguous faithful region around the default gait's value, in grid order
    idx = np.where(faithful)[0]
    last = idx.max() if upper else idx.min()
    ours = float(values[last])
    nxt = last + 1 if upper else last - 1
    side = "largest" if upper else "smallest"
    if nxt < 0 or nxt >= len(values):
        return f"{side} faithful value {ours:.2f} is the grid's edge", "not established"
    closer = line.iloc[nxt]
    closed = f"closed by {closer['status']} at {values[nxt]:.2f}"
    ok = abs(ours - claim.a) <= BOUND_TOLERANCE + 1e-9
    return f"{side} faithful value {ours:.2f}, {closed}", "match" if ok else "differs"


def _optimum(claim: Claim, med: pd.Series, intervals: pd.DataFrame | None) -> tuple[str, str]:
    if not len(med):
        return "no faithful value", "not tested"
    best = float(med.idxmin())
    low, high = claim.a - OPTIMUM_WINDOW, claim.b + OPTIMUM_WINDOW
    text = f"lowest median COT {med.min():.2f} at {best:.2f}"
    if not low - 1e-9 <= best <= high + 1e-9:
        return text, "differs"
    if intervals is None or not len(intervals):
        return text + "; no replicate intervals", "not resolved"
    iv = intervals[np.isclose(intervals["speed"], claim.speed) & (intervals["param"] == claim.param)]
    iv = iv.set_index(iv["value"].round(6))
    if round(best, 6) not in iv.index:
        return text + "; no interval at the optimum", "not resolved"
    top = float(iv.loc[round(best, 6), "high"])
    outside = iv[(iv.index < low - 1e-9) | (iv.index > high + 1e-9)]
    overlapping = outside[outside["low"] <= top]
    row = iv.loc[round(best, 6)]
    # the interval is of the replicates' mean (the sweep's run one of them), so the sweep's own median
    # may lie outside it
    text += f" (its {int(row['n'])} replicates' mean {row['mean']:.2f}, 95 % interval {row['low']:.2f}-{top:.2f})"
    if len(overlapping):
        vals = ", ".join(f"{v:.2f}" for v in overlapping.index)
        return text + f"; overlaps values outside the window: {vals}", "not resolved"
    return text + f"; below every faithful value outside {low:.2f}-{high:.2f}", "match"


def score(
    claims: list[Claim], runs: pd.DataFrame, strides: pd.DataFrame, defaults: dict, intervals: pd.DataFrame | None
) -> list[tuple[Claim, str, str]]:
    return [(c, *evaluate(c, runs, strides, defaults, intervals)) for c in claims]


def across(verdicts: dict[str, str]) -> str:
    """The verdict under every model (controller and plant; name -> verdict): the common one; where a
    model could not test the claim, the tested ones' common verdict said to rest on them alone; else the
    verdicts that differ, by model, in words."""
    tested = {n: v for n, v in verdicts.items() if v != "not tested"}
    if len(set(verdicts.values())) == 1:
        return next(iter(verdicts.values()))
    if tested and len(set(tested.values())) == 1:
        return f"{next(iter(tested.values()))} (tested under {', '.join(tested)} only)"
    return "flips with the model: " + "; ".join(f"{v} under {n}" for n, v in tested.items())


def report(
    studies: dict[str, tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame | None]],
    defaults: dict,
    title: str = "simulation, section IV.A",
) -> str:
    """The claims scored under each study (name -> (runs, strides, intervals): a controller on a plant),
    with a column saying which verdicts hold under every one (robust to controller and plant) and which
    flip with the model."""
    names = list(studies)
    scored = {n: score(CLAIMS, studies[n][0], studies[n][1], defaults, studies[n][2]) for n in names}
    head = " | ".join(f"{n}: measured | {n}: verdict" for n in names)
    lines = [
        f"# The paper's claims ({title}), scored strictly under {len(names)} model(s)",
        "",
        "A model is a controller on a plant: the reference controller on the A1's actuator (rotor inertia, joint",
        "friction, the motor's torque-speed envelope: conf/actuator/a1.yaml) and on ideal torque sources (the",
        "paper's Gazebo plant), the paper's stance law on ideal torque sources.  Every COT here is the paper's",
        "eq. 3: absolute mechanical work |tau qd| over m g d (negative work costs in full; no motor heat).",
        "",
        "Rules (faithful runs only; pipeline/report/claims.py):",
        "",
        *RULES,
        "",
        f"| speed (m/s) | parameter | paper | {head} | under every model |",
        "|---|---|---|" + "---|---|" * len(names) + "---|",
    ]
    for i, claim in enumerate(CLAIMS):
        verdicts = [scored[n][i][2] for n in names]
        cells = " | ".join(f"{scored[n][i][1]} | {scored[n][i][2]}" for n in names)
        robust = across(dict(zip(names, verdicts, strict=True)))
        lines.append(f"| {claim.speed:g} | {SYMBOL[claim.param]} | {claim.text} | {cells} | {robust} |")
    lines.append("")
    for n in names:
        counts = pd.Series([v for _, _, v in scored[n]]).value_counts()
        lines.append(f"* {n}: " + ", ".join(f"{k} {v}" for k, v in counts.items()) + f" (of {len(CLAIMS)})")
    base = ", ".join(f"{SYMBOL[k]} {v:g}" for k, v in defaults.items())
    lines += ["", f"Parameters varied one at a time around {base}.", ""]
    return "\n".join(lines)


def faithful_inside(runs: pd.DataFrame, speed: float, defaults: dict) -> float:
    """The share of the grid's points inside the paper's ranges at ``speed`` whose run is faithful."""
    from pipeline.study.design import in_paper_range

    at = runs[np.isclose(runs["speed"], speed)]
    at = at.assign(param=varied(at, defaults))
    inside = np.array(
        [
            r["param"] == "default"
            or (r["param"] in GAIT_PARAMETERS and bool(in_paper_range(speed, r["param"], r[r["param"]])))
            for _, r in at.iterrows()
        ],
        dtype=bool,
    )
    faithful = (at["status"] == "faithful").to_numpy()
    return round(float((inside & faithful).sum() / max(inside.sum(), 1)), 3)


def headline(runs: pd.DataFrame, strides: pd.DataFrame, defaults: dict, intervals: pd.DataFrame | None) -> dict:
    """A few numbers a person compares between experiments, few enough for ``dvc metrics show`` in 120
    columns: the faithful runs and all runs, the default gait's median COT (eq. 3) at each speed, and the
    claims that match the paper; ``reports/metrics.json`` has the rest."""
    out: dict = {"faithful": int((runs["status"] == "faithful").sum()), "runs": int(len(runs))}
    for speed in sorted(runs["speed"].unique()):
        med = medians(runs, strides, speed, "duty_factor", defaults)
        key = round(defaults["duty_factor"], 3)
        out[f"cot_{speed:g}"] = round(float(med[key]), 4) if key in med.index else None
    verdicts = pd.Series([v for _, _, v in score(CLAIMS, runs, strides, defaults, intervals)]).value_counts()
    out["claims_match"] = int(verdicts.get("match", 0))
    return out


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
        out[key]["faithful_inside"] = faithful_inside(runs, speed, defaults)
    return out


def hardware_report(
    runs: pd.DataFrame,
    strides: pd.DataFrame,
    ground_runs: pd.DataFrame,
    ground_strides: pd.DataFrame,
    defaults: dict,
) -> str:
    """The paper's hardware claims (section IV.C) on the treadmill runs, and treadmill against ground
    simulation at the same gait parameters (0.5 m/s)."""
    # real logs alone when there are any, never pooled with the simulated ones
    if len(runs) and (runs.get("source") == "hardware").any():
        runs = runs[runs["source"] == "hardware"]
        strides = strides[strides["run"].isin(runs["run"])] if len(strides) else strides
    sources = ", ".join(sorted(runs["source"].dropna().unique())) if len(runs) else "none"
    lines = ["", f"# Hardware claims (section IV.C) beside the treadmill runs (source: {sources})", ""]
    if not len(runs) or not (runs["status"].isin(["faithful", "unfaithful"])).any():
        return "\n".join(lines + ["No valid treadmill run: nothing to score.", ""])
    if "invalid" in set(runs.get("status", [])):
        bad = runs[runs["status"] == "invalid"]
        lines += [f"{len(bad)} log(s) did not validate and are left out: " + "; ".join(bad["reason"].str[:120]), ""]
    lines += ["| parameter | paper | this data | verdict |", "|---|---|---|---|"]
    for c in HARDWARE_CLAIMS:
        ours, verdict = evaluate(c, runs, strides, defaults, None)
        lines.append(f"| {SYMBOL[c.param]} | {c.text} | {ours} | {verdict} |")
    # faithful runs only, and strides in the stated regime (two flights, none)
    ok = strides[strides["run"].isin(runs.loc[runs["status"] == "faithful", "run"])] if len(strides) else strides
    valid = ok["valid"].astype(bool) if len(ok) else []
    two = ok[(ok["cmd_duty_factor"] < 0.5) & valid & (ok["flight_phases"] == 2)]["cot"] if len(ok) else []
    none = ok[(ok["cmd_duty_factor"] > 0.5) & valid & (ok["flight_phases"] == 0)]["cot"] if len(ok) else []
    if not (len(two) and len(none)):
        lines.append(
            "| gamma | two flight phases (gamma < 0.5) cheaper than none (gamma > 0.5) | not both regimes "
            "among the faithful runs' strides | not tested |"
        )
    else:
        r = np.median(none) / np.median(two) - 1.0
        verdict = "match" if r >= SIGNIFICANT else "differs"
        lines.append(
            f"| gamma | two flight phases (gamma < 0.5) cheaper than none (gamma > 0.5) | median COT "
            f"{np.median(two):.2f} against {np.median(none):.2f} (no flight {r:+.0%}; the claim needs "
            f">= +{SIGNIFICANT:.0%}) | {verdict} |"
        )
    lines += [
        "",
        "## Treadmill against ground simulation, both on the A1's actuator, 0.5 m/s (eq. 3 COT)",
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
