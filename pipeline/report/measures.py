"""The study's answers under each energy measure and each plant: the default gait's COT, the cheapest value
of each swept parameter, and the paper's claims, with every place where an answer flips said in words.

Measures (``pipeline.analysis.energetics.MEASURES``): eq. 3 (absolute mechanical work, the paper's),
positive mechanical work, and the electrical energy the battery pays (mechanical power plus the motors'
copper loss, under the study's regeneration policy; the other policy beside it).  Plants: the A1's actuator
and ideal torque sources (``pipeline.study.config.PLANTS``).  Faithful runs only; a stride's COT under a
measure is that measure's energy over m g d, the median over a run's recorded strides.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.analysis.energetics import MEASURES, SHORT
from pipeline.analysis.sweeps import GAIT_PARAMETERS, SYMBOL, medians, varied
from pipeline.report.anchor import ANCHOR_MASS, TRAJECTORY_OPTIMISATION
from pipeline.report.claims import CLAIMS, score

Study = tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame | None]  # runs, strides, eq. 3 replicate intervals


def on_measure(strides: pd.DataFrame, measure: str) -> pd.DataFrame:
    """The strides with ``measure``'s COT in the ``cot`` column that every sweep table reads."""
    return strides.assign(cot=strides[measure]) if len(strides) else strides


def default_gait(plants: dict[str, Study], defaults: dict[str, float]) -> pd.DataFrame:
    """The default gait at each speed of each plant: its median COT under every measure, both regeneration
    policies, and the copper loss's share of the electrical energy."""
    rows = []
    for plant, (runs, strides, _) in plants.items():
        at = runs.assign(param=varied(runs, defaults))
        for _, run in at[at["param"] == "default"].sort_values("speed").iterrows():
            s = strides[(strides["run"] == run["run"]) & strides["valid"].astype(bool)] if len(strides) else strides
            row = {"plant": plant, "speed": float(run["speed"]), "status": run["status"], "strides": len(s)}
            if len(s):
                for m in (*MEASURES, "cot_electrical_none", "cot_electrical_bus"):
                    row[m] = float(s[m].median())
                row["copper_share"] = float(s["energy_copper"].sum() / s["energy_electrical"].sum())
            rows.append(row)
    return pd.DataFrame(rows)


def optima(plants: dict[str, Study], defaults: dict[str, float], speeds) -> pd.DataFrame:
    """Per plant, measure, speed and parameter: the value with the lowest median COT among the faithful
    runs of the one-at-a-time sweep, and that median."""
    rows = []
    for plant, (runs, strides, _) in plants.items():
        for m in MEASURES:
            s = on_measure(strides, m)
            for v in speeds:
                for p in GAIT_PARAMETERS:
                    med = medians(runs, s, v, p, defaults)
                    best = (float(med.idxmin()), float(med.min())) if len(med) else (np.nan, np.nan)
                    rows.append(
                        {
                            "plant": plant,
                            "measure": m,
                            "speed": v,
                            "param": p,
                            "best": best[0],
                            "best_cot": best[1],
                            "values": len(med),
                        }
                    )
    return pd.DataFrame(rows)


def _f(x, digits: int = 2) -> str:
    return "—" if x is None or not np.isfinite(x) else f"{x:.{digits}f}"


def _flips(best: pd.DataFrame, speed: float, param: str) -> str:
    """Words for where the cheapest value of ``param`` at ``speed`` moves with the measure or the plant."""
    t = best[np.isclose(best["speed"], speed) & (best["param"] == param)].dropna(subset=["best"])
    if t["best"].nunique() <= 1:
        return "the same under every measure and plant" if len(t) else "no faithful value"
    parts = []
    for plant, g in t.groupby("plant", sort=False):
        by = dict(zip(g["measure"], g["best"], strict=True))
        if len(set(by.values())) > 1:
            parts.append(f"on {plant} " + ", ".join(f"{SHORT[m]} {by[m]:g}" for m in MEASURES if m in by))
    for m, g in t.groupby("measure", sort=False):
        by = dict(zip(g["plant"], g["best"], strict=True))
        if len(set(by.values())) > 1:
            parts.append(f"{SHORT[m]}: " + ", ".join(f"{by[p]:g} on {p}" for p in by))
    return "moves: " + "; ".join(parts)


def claim_verdicts(plants: dict[str, Study], defaults: dict[str, float]) -> pd.DataFrame:
    """Each claim's verdict under every plant and measure.  Only eq. 3 has replicate intervals, so under
    the other measures an optimum that lies in the paper's window is 'not resolved'."""
    rows = []
    for plant, (runs, strides, intervals) in plants.items():
        for m in MEASURES:
            scored = score(CLAIMS, runs, on_measure(strides, m), defaults, intervals if m == "cot" else None)
            for i, (_, _, verdict) in enumerate(scored):
                rows.append({"claim": i, "plant": plant, "measure": m, "verdict": verdict})
    return pd.DataFrame(rows)


def anchor_lines(plants: dict[str, Study]) -> list[str]:
    """The trajectory-optimisation anchor on its own measure (eq. 3) beside, on each plant, the cheapest
    faithful two-flight bound of the paper's sweep (a run whose recorded strides all have two flight
    phases)."""
    lines = [
        "## The trajectory-optimisation anchor on its own measure",
        "",
        "The same group's optimised two-flight bound of the A1 (DLARlab/EnergyOptimalGaitSelection) costs eq. 3:",
        f"absolute mechanical work over M g d with M = {ANCHOR_MASS} kg, on ideal actuators, with no controller.",
        "Beside it, per plant: the cheapest faithful run of the paper's sweep whose recorded strides all have two",
        "flight phases (one parameter varied at a time, eq. 3).  The gait map's bound optimum against the anchor:",
        "reports/gait_map.md.",
        "",
        "| speed (m/s) | anchor (eq. 3) | "
        + " | ".join(f"{p}: cheapest two-flight bound | / anchor" for p in plants)
        + " |",
        "|---|---|" + "---|---|" * len(plants),
    ]
    for v, anchor in TRAJECTORY_OPTIMISATION.items():
        cells = []
        for runs, strides, _ in plants.values():
            ok = runs[np.isclose(runs["speed"], v) & (runs["status"] == "faithful")]
            s = strides[strides["run"].isin(ok["run"]) & strides["valid"].astype(bool)] if len(strides) else strides
            two = s.groupby("run").filter(lambda g: bool((g["flight_phases"] == 2).all())) if len(s) else s
            if not len(two):
                cells += ["—", "—"]
                continue
            per_run = two.groupby("run")["cot"].median()
            r = ok[ok["run"] == per_run.idxmin()].iloc[0]
            timing = f"gamma {r['duty_factor']:g}, phi {r['phase_shift']:g}, T {r['stride_duration']:g} s"
            cells += [f"{per_run.min():.2f} ({timing})", f"{per_run.min() / anchor:.2f}"]
        lines.append(f"| {v:g} | {anchor:.2f} | " + " | ".join(cells) + " |")
    return lines + [""]


def report(plants: dict[str, Study], defaults: dict[str, float], speeds, regeneration: str) -> str:
    """The markdown report (module docstring)."""
    table = default_gait(plants, defaults)
    lines = [
        "# The study under each energy measure and plant",
        "",
        "What a COT counts (each an energy per stride over m g d, m = 12.777 kg the simulated A1, the median over",
        "a run's recorded strides; faithful runs only):",
        "",
        "* **eq. 3**: the paper's, absolute mechanical work sum |tau qd| dt: negative work costs in full, motor",
        "  heat not at all;",
        "* **positive work**: sum max(tau qd, 0) dt: negative work free;",
        "* **electrical**: the energy the battery pays, mechanical power plus each motor's copper loss",
        f"  R (tau / (K_t N))^2 ({regeneration} regeneration: "
        + (
            "the joints share one bus within a physics step, and what the bus cannot use is lost);"
            if regeneration == "bus"
            else "each joint's negative electrical power is lost);"
        ),
        "  'no regeneration' is the other policy, each joint's negative power lost.",
        "",
        "Plants: **the A1's actuator** (the study's default: rotor inertia reflected through the 9.1:1 gearbox,",
        "joint friction, the motor's torque-speed envelope at the battery voltage; conf/actuator/a1.yaml) and",
        "**ideal torque sources** within 33.5 N m (the paper's plant; the electrical energy still counted with",
        "the A1 motor's constants).  docs/actuator.md gives every constant's source.",
        "",
        "## The default gait (gamma {duty_factor:g}, phi {phase_shift:g}, T {stride_duration:g} s)".format(**defaults),
        "",
        "| plant | speed (m/s) | run | eq. 3 | positive work | electrical | electrical, no regeneration | "
        "copper loss share of the electrical energy |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for _, r in table.iterrows():
        lines.append(
            f"| {r['plant']} | {r['speed']:g} | {r['status']} | {_f(r.get('cot'))} | {_f(r.get('cot_positive'))} | "
            f"{_f(r.get('cot_electrical'))} | {_f(r.get('cot_electrical_none'))} | "
            f"{_f(100 * r.get('copper_share', np.nan), 0)} % |"
        )
    lines += [""]
    if len(plants) == 2 and len(table):
        a, b = list(plants)
        for v in sorted(table["speed"].unique()):
            x = table[(table["plant"] == a) & np.isclose(table["speed"], v)]
            y = table[(table["plant"] == b) & np.isclose(table["speed"], v)]
            if len(x) and len(y) and np.isfinite(x["cot"].iloc[0]) and np.isfinite(y["cot"].iloc[0]):
                ratios = ", ".join(f"{SHORT[m]} {x[m].iloc[0] / y[m].iloc[0]:.2f}x" for m in MEASURES)
                lines.append(f"* {v:g} m/s: {a} against {b}: {ratios}")
        lines.append("")
    best = optima(plants, defaults, speeds)
    lines += [
        "## The cheapest value of each swept parameter",
        "",
        "The value with the lowest median COT among the faithful runs of the one-at-a-time sweep (single runs; the",
        "replicate intervals that resolve an optimum are in reports/claims.md, for eq. 3).",
        "",
        "| speed | parameter | " + " | ".join(f"{p}: {SHORT[m]}" for p in plants for m in MEASURES) + " | in words |",
        "|---|---|" + "---|" * (len(plants) * len(MEASURES)) + "---|",
    ]
    for v in speeds:
        for p in GAIT_PARAMETERS:
            cells = []
            for plant in plants:
                for m in MEASURES:
                    r = best[
                        (best["plant"] == plant)
                        & (best["measure"] == m)
                        & np.isclose(best["speed"], v)
                        & (best["param"] == p)
                    ].iloc[0]
                    cells.append(f"{_f(r['best'])} ({_f(r['best_cot'])})")
            lines.append(f"| {v:g} | {SYMBOL[p]} | " + " | ".join(cells) + f" | {_flips(best, v, p)} |")
    verdicts = claim_verdicts(plants, defaults)
    lines += [
        "",
        "## The paper's claims under each measure and plant",
        "",
        "Scored by the rules of reports/claims.md with each measure's COT in place of eq. 3's (the paper's COT",
        "levels are eq. 3's, so a trend's size is compared with the paper's on every measure alike; under the",
        "measures other than eq. 3 an optimum has no replicate intervals and is at best 'not resolved').",
        "",
        "| speed | parameter | paper | " + " | ".join(f"{p}: {SHORT[m]}" for p in plants for m in MEASURES) + " |",
        "|---|---|---|" + "---|" * (len(plants) * len(MEASURES)),
    ]
    flips = []
    for i, c in enumerate(CLAIMS):
        v = verdicts[verdicts["claim"] == i]
        cells = [v[(v["plant"] == p) & (v["measure"] == m)]["verdict"].iloc[0] for p in plants for m in MEASURES]
        lines.append(f"| {c.speed:g} | {SYMBOL[c.param]} | {c.text} | " + " | ".join(cells) + " |")
        eq3 = v[v["measure"] == "cot"].set_index("plant")["verdict"]
        changed = v[
            (v["verdict"] != v["plant"].map(eq3))
            & (v["verdict"] != "not tested")
            & (v["plant"].map(eq3) != "not tested")
        ]
        # a flip of a verdict that eq. 3 resolved, or of a trend: not the optimum's 'not resolved' of a measure
        # without intervals
        changed = changed[~((changed["verdict"] == "not resolved") & (c.kind == "optimal"))]
        if len(changed):
            where = "; ".join(
                f"{r['verdict']} under {SHORT[r['measure']]} on {r['plant']} (eq. 3: {eq3[r['plant']]})"
                for _, r in changed.iterrows()
            )
            flips.append(f"* {c.speed:g} m/s, {SYMBOL[c.param]} ('{c.text}'): {where}")
        on_eq3 = v[v["measure"] == "cot"]
        if on_eq3.loc[on_eq3["verdict"] != "not tested", "verdict"].nunique() > 1:
            by_plant = "; ".join(f"{r['verdict']} on {r['plant']}" for _, r in on_eq3.iterrows())
            flips.append(f"* {c.speed:g} m/s, {SYMBOL[c.param]} ('{c.text}'), eq. 3: {by_plant}")
    lines += ["", "Where a verdict flips with the measure or the plant:", ""]
    lines += flips or ["* nowhere: every tested verdict is the same under every measure and plant"]
    lines += ["", "Counts per plant and measure:", ""]
    for (plant, m), g in verdicts.groupby(["plant", "measure"], sort=False):
        counts = g["verdict"].value_counts()
        lines.append(f"* {plant}, {SHORT[m]}: " + ", ".join(f"{k} {n}" for k, n in counts.items()))
    lines += ["", *anchor_lines(plants)]
    return "\n".join(lines) + "\n"
