"""The sensitivity report and figure (``pipeline.study.sensitivity``): per factor level, the default
gait's median COT at each speed against the baseline's, the 0.5 m/s optimum of each parameter (the lowest
median over the faithful runs of its coarse line) and how far it moved, and how many runs were faithful."""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.analysis.sweeps import medians

SYMBOL = {"duty_factor": "gamma", "phase_shift": "phi", "stride_duration": "T"}


def summarise(levels: dict[str, tuple[pd.DataFrame, pd.DataFrame]], defaults: dict[str, float],
              speeds=(0.5, 1.5, 2.5), line_speed: float = 0.5) -> pd.DataFrame:  # fmt: skip
    """One row per level: faithful runs, the default's median COT per speed, the optimum per parameter."""
    rows = []
    for level, (runs, strides) in levels.items():
        row = {"level": level, "runs": len(runs), "faithful": int((runs["status"] == "faithful").sum())}
        for v in speeds:
            med = medians(runs, strides, v, "duty_factor", defaults)
            key = round(defaults["duty_factor"], 3)
            row[f"cot_v{v:g}"] = float(med[key]) if key in med.index else np.nan
        for p in SYMBOL:
            med = medians(runs, strides, line_speed, p, defaults)
            row[f"best_{p}"] = float(med.idxmin()) if len(med) else np.nan
            row[f"best_cot_{p}"] = float(med.min()) if len(med) else np.nan
        rows.append(row)
    return pd.DataFrame(rows)


def estimator_row(runs: pd.DataFrame, strides: pd.DataFrame, defaults: dict[str, float]) -> dict:
    """The baseline's strides with the COT from 500 Hz samples of |tau qd| instead of the physics-rate
    work: the same table row as ``summarise``'s."""
    s = strides.assign(cot=strides["cot_sampled"])
    return summarise({"energy from 500 Hz samples": (runs, s)}, defaults).iloc[0].to_dict()


def _lines() -> str:
    """The coarse lines' ranges, from ``pipeline.study.sensitivity.LINES``."""
    from pipeline.study.sensitivity import LINES

    g, p, t = (LINES[k] for k in ("duty_factor", "phase_shift", "stride_duration"))
    return f"gamma {g[0]:.2f}-{g[-1]:.2f}, phi {p[0]:.2f}-{p[-1]:.2f}, T {t[0]:.2f}-{t[-1]:.2f} s"


def report(table: pd.DataFrame) -> str:
    base = table[table["level"] == "baseline"].iloc[0]
    lines = [
        "# Sensitivity of the COT and of the optimum to the study's assumptions",
        "",
        "One factor at a time (pipeline/study/sensitivity.py), the study's configuration otherwise: the default",
        "gait's median COT at each speed (change against the baseline), and at 0.5 m/s the lowest-COT value of",
        f"each parameter on a coarse line ({_lines()}) among its faithful",
        "runs, with its shift from the baseline's.  Faithful: of the level's runs.",
        "",
        "| level | faithful | COT 0.5 m/s | COT 1.5 m/s | COT 2.5 m/s | best gamma | best phi | best T (s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for _, r in table.iterrows():
        cells = []
        for v in ("0.5", "1.5", "2.5"):
            c, b = r[f"cot_v{v}"], base[f"cot_v{v}"]
            cells.append("-" if not np.isfinite(c) else f"{c:.2f} ({c / b - 1:+.0%})" if np.isfinite(b) else f"{c:.2f}")
        for p in SYMBOL:
            x, b = r[f"best_{p}"], base[f"best_{p}"]
            cells.append("-" if not np.isfinite(x) else f"{x:.2f} ({x - b:+.2f})" if np.isfinite(b) else f"{x:.2f}")
        lines.append(f"| {r['level']} | {r['faithful']}/{r['runs']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def figure(table: pd.DataFrame, out) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    base = table[table["level"] == "baseline"].iloc[0]
    others = table[table["level"] != "baseline"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 0.45 * len(others) + 1.8), sharey=True)
    y = np.arange(len(others))
    for k, (v, color) in enumerate((("0.5", "tab:blue"), ("1.5", "tab:orange"), ("2.5", "tab:green"))):
        change = 100 * (others[f"cot_v{v}"] / base[f"cot_v{v}"] - 1)
        a1.barh(y + (k - 1) * 0.27, change.fillna(0), height=0.27, color=color, label=f"{v} m/s")
        for yy, c in zip(y, change, strict=True):
            if not np.isfinite(c):
                a1.text(0, yy + (k - 1) * 0.27, " not faithful", va="center", fontsize=6, color=color)
    a1.axvline(0, color="black", lw=0.8)
    a1.set_yticks(y)
    a1.set_yticklabels(others["level"], fontsize=8)
    a1.set_xlabel("default gait's median COT against the baseline (%)")
    a1.legend(fontsize=7)
    for k, (p, marker) in enumerate((("duty_factor", "o"), ("phase_shift", "s"), ("stride_duration", "^"))):
        shift = others[f"best_{p}"] - base[f"best_{p}"]
        a2.plot(shift, y + (k - 1) * 0.2, marker, ls="", label=f"best {SYMBOL[p]}")
    a2.axvline(0, color="black", lw=0.8)
    a2.set_xlabel("shift of the 0.5 m/s optimum against the baseline (parameter units)")
    a2.legend(fontsize=7)
    fig.suptitle("Sensitivity of the COT and of the optimum, one factor at a time")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
