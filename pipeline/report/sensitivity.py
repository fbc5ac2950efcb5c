"""The sensitivity report and figure (``pipeline.study.sensitivity``): per factor level, the default
gait's median COT at each speed against the baseline's, the 0.5 m/s optimum of each parameter (the lowest
median over the faithful runs of its coarse line) and how far it moved, and how many runs were faithful;
for eq. 3 and for the electrical energy; and the gait map's ranking at its least-apart speeds under every
level."""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.analysis.sweeps import medians

SYMBOL = {"duty_factor": "gamma", "phase_shift": "phi", "stride_duration": "T"}


def summarise(
    levels: dict[str, tuple[pd.DataFrame, pd.DataFrame]],
    defaults: dict[str, float],
    speeds=(0.5, 1.5, 2.5),
    line_speed: float = 0.5,
    measure: str = "cot",
) -> pd.DataFrame:
    """One row per level: faithful runs, the default's median COT (``measure``'s column) per speed, the
    optimum per parameter."""
    rows = []
    for level, (runs, strides) in levels.items():
        strides = strides.assign(cot=strides[measure]) if len(strides) else strides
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


def measure_row(
    runs: pd.DataFrame, strides: pd.DataFrame, defaults: dict[str, float], name: str, column: str, measure: str
) -> dict:
    """A level without runs: the baseline's strides with ``column`` as their COT (another energy estimator
    or measure), a row of ``summarise``'s table.  In the table of the electrical energy the eq. 3 levels
    (positive work, the 500 Hz estimate) are not its measure and stay empty."""
    if measure != "cot" and column in ("cot_sampled", "cot_positive"):
        return {"level": name, "runs": len(runs), "faithful": int((runs["status"] == "faithful").sum())}
    return (
        summarise({name: (runs, strides.assign(**{measure: strides[column]}))}, defaults, measure=measure)
        .iloc[0]
        .to_dict()
    )


def ranking(picks: pd.DataFrame, results: dict[str, tuple[pd.DataFrame, pd.DataFrame]]) -> pd.DataFrame:
    """Per level and speed of ``picks`` (``pipeline.study.sensitivity.ranking_picks``): each of the two
    gaits' median COT over its faithful run's strides under eq. 3 and the electrical energy (NaN where the
    run was not faithful), and which gait is cheaper under each."""
    rows = []
    for level, (runs, strides) in results.items():
        for speed, pair in picks.groupby("speed"):
            row = {"level": level, "speed": float(speed)}
            for _, p in pair.iterrows():
                hit = runs[
                    np.isclose(runs["speed"], speed)
                    & (runs["pattern"] == p["gait"])
                    & np.isclose(runs["duty_factor"], p["duty_factor"])
                    & np.isclose(runs["stride_duration"], p["stride_duration"])
                ]
                key = f"rank{int(p['rank'])}"
                row[key] = p["gait"]
                ok = hit[hit["status"] == "faithful"]
                s = (
                    strides[strides["run"].isin(ok["run"]) & strides["valid"].astype(bool)]
                    if len(ok)
                    else strides.iloc[:0]
                )
                row[f"{key}_status"] = hit["status"].iloc[0] if len(hit) else "not run"
                for m in ("cot", "cot_electrical"):
                    row[f"{key}_{m}"] = float(s[m].median()) if len(s) else np.nan
            for m in ("cot", "cot_electrical"):
                a, b = row.get(f"rank1_{m}", np.nan), row.get(f"rank2_{m}", np.nan)
                row[f"cheaper_{m}"] = (
                    (row["rank1"] if a < b else row["rank2"]) if np.isfinite(a) and np.isfinite(b) else None
                )
            rows.append(row)
    return pd.DataFrame(rows)


def _ranking_lines(table: pd.DataFrame) -> list[str]:
    lines = [
        "",
        "## The gait map's ranking under each level",
        "",
        "At the speeds where the gait map's cheapest gait (reports/gait_map.csv: its optima, found on ideal torque",
        "sources under eq. 3) is least apart from its runner-up, both optima re-run once under the plant's and the",
        "actuator's levels; the",
        "cheaper of the two under eq. 3 and under the electrical energy (a single run each: the map's replicate",
        "intervals are for its own plant).  '—': the run was not faithful.",
        "",
    ]
    for speed, t in table.groupby("speed"):
        first, second = t["rank1"].iloc[0], t["rank2"].iloc[0]
        lines += [
            f"**{speed:g} m/s: the map's {first} (first) and {second}**",
            "",
            f"| level | {first} eq. 3 | {second} eq. 3 | cheaper, eq. 3 | {first} electrical | "
            f"{second} electrical | cheaper, electrical |",
            "|---|---|---|---|---|---|---|",
        ]
        for _, r in t.iterrows():
            cells = [
                _num(r["rank1_cot"]),
                _num(r["rank2_cot"]),
                _name(r["cheaper_cot"]),
                _num(r["rank1_cot_electrical"]),
                _num(r["rank2_cot_electrical"]),
                _name(r["cheaper_cot_electrical"]),
            ]
            lines.append(f"| {r['level']} | " + " | ".join(cells) + " |")
        flips = {
            m: t[t[f"cheaper_{m}"].notna() & (t[f"cheaper_{m}"] != first)]["level"].tolist()
            for m in ("cot", "cot_electrical")
        }
        words = []
        for m, name in (("cot", "eq. 3"), ("cot_electrical", "the electrical energy")):
            both = int(t[f"cheaper_{m}"].notna().sum())
            which = f" ({', '.join(flips[m])})" if flips[m] else ""
            words.append(
                f"under {name} the {second} is cheaper at {len(flips[m])} of {both} levels with both runs "
                f"faithful{which}"
            )
        lines += ["", "In words: " + "; ".join(words) + ".", ""]
    return lines


def _name(x) -> str:
    """A gait's name, or "—" where none (a table's missing value is NaN, not None)."""
    return x if isinstance(x, str) else "—"


def _num(x) -> str:
    return f"{x:.3f}" if np.isfinite(x) else "—"


def _lines() -> str:
    """The coarse lines' ranges, from ``pipeline.study.sensitivity.LINES``."""
    from pipeline.study.sensitivity import LINES

    g, p, t = (LINES[k] for k in ("duty_factor", "phase_shift", "stride_duration"))
    return f"gamma {g[0]:.2f}-{g[-1]:.2f}, phi {p[0]:.2f}-{p[-1]:.2f}, T {t[0]:.2f}-{t[-1]:.2f} s"


def _level_table(table: pd.DataFrame) -> list[str]:
    base = table[table["level"] == "baseline"].iloc[0]
    lines = [
        "| level | faithful | COT 0.5 m/s | COT 1.5 m/s | COT 2.5 m/s | best gamma | best phi | best T (s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for _, r in table.iterrows():
        cells = []
        for v in ("0.5", "1.5", "2.5"):
            c, b = r.get(f"cot_v{v}", np.nan), base[f"cot_v{v}"]
            cells.append("-" if not np.isfinite(c) else f"{c:.2f} ({c / b - 1:+.0%})" if np.isfinite(b) else f"{c:.2f}")
        for p in SYMBOL:
            x, b = r.get(f"best_{p}", np.nan), base[f"best_{p}"]
            cells.append("-" if not np.isfinite(x) else f"{x:.2f} ({x - b:+.2f})" if np.isfinite(b) else f"{x:.2f}")
        lines.append(f"| {r['level']} | {r['faithful']}/{r['runs']} | " + " | ".join(cells) + " |")
    return lines


def report(tables: dict[str, pd.DataFrame], ranking_table: pd.DataFrame | None = None) -> str:
    """The markdown report: the levels' table under eq. 3 and under the electrical energy, the ranking."""
    lines = [
        "# Sensitivity of the COT and of the optimum to the study's assumptions",
        "",
        "One factor at a time (pipeline/study/sensitivity.py), the study's configuration otherwise (the reference",
        "controller on the A1's actuator): the default gait's median COT at each speed (change against the",
        "baseline), and at 0.5 m/s the lowest-COT value of each parameter on a coarse line",
        f"({_lines()}) among its faithful runs, with its shift from the baseline's.  Faithful: of the level's",
        "runs.  The levels named 'measure:' and the 500 Hz estimate have no runs of their own: the baseline's",
        "strides with that energy as their COT.",
        "",
        "## eq. 3: absolute mechanical work",
        "",
        *_level_table(tables["cot"]),
        "",
        "## The electrical energy the battery pays (copper loss included; shared bus unless the level says)",
        "",
        *_level_table(tables["cot_electrical"]),
    ]
    if ranking_table is not None and len(ranking_table):
        lines += _ranking_lines(ranking_table)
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
