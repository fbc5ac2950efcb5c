"""The paper's simulation figures from an aggregated sweep (pipeline/study/sweep.py: runs and strides tables).

* Fig. 3: COT (eq. 3) against duty factor, phase shift and stride duration (rows) at each speed
  (columns), one box per faithful run over its recorded strides (median, quartiles, whiskers to the
  farthest point within 1.5 IQR, outliers beyond: the paper's caption); unfaithful and failed runs apart.
* Fig. 4: absolute power of every joint over one stride at the chosen stride durations and speed.
* Fig. 1: footfall pattern of the default bound, from the measured contacts.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

from pathlib import Path  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import seaborn as sns  # noqa: E402

sns.set_theme(style="ticks", context="paper")

from pipeline.analysis.energetics import joint_power  # noqa: E402
from pipeline.analysis.sweeps import figure4_runs, find_run, varied  # noqa: E402
from pipeline.study.runs import read_log, run_folder  # noqa: E402
from robot.constants import LEGS  # noqa: E402

PARAMS = {
    "duty_factor": ("duty factor $\\gamma$", "tab:red"),
    "phase_shift": ("phase shift $\\phi$", "tab:blue"),
    "stride_duration": ("stride duration $T$ (s)", "tab:green"),
}


def figure3(
    runs: pd.DataFrame,
    strides: pd.DataFrame,
    out: Path,
    defaults: dict[str, float],
    title: str = "Cost of transport against the gait parameters",
    measured: bool = False,
    intervals: pd.DataFrame | None = None,
    paper: list[tuple[float, str, float, float]] | None = None,
) -> list:
    """COT against duty factor, phase shift and stride duration (rows) at each speed (columns).  A box per
    faithful run over its recorded strides (median line, quartiles, whiskers to the farthest stride within
    1.5 IQR, outliers beyond), its width a fixed share of the grid step; an unfaithful run's median COT as
    a hollow circle (the robot did not do that gait: not a result); a failed run as an x in the strip below
    the axis.  ``measured``: place each box at the run's measured value of the parameter instead of the
    commanded one.  ``intervals``: the replicates' 95 % intervals of the COT (speed, param, value, low,
    high), drawn as a black bar beside the box; ``paper``: the paper's reported COT values (speed,
    parameter, value, COT), drawn as diamonds.  Returns the boxes drawn (matplotlib artists, for tests)."""
    runs = runs.assign(param=varied(runs, defaults))
    speeds = sorted(runs["speed"].unique())
    fig, axes = plt.subplots(3, len(speeds), figsize=(4.4 * len(speeds), 10.0), squeeze=False)
    boxes = []
    measured_col = {"duty_factor": "measured_duty_factor", "stride_duration": "measured_stride_duration"}
    for c, speed in enumerate(speeds):
        for r, (param, (label, color)) in enumerate(PARAMS.items()):
            ax = axes[r][c]
            at = runs[np.isclose(runs["speed"], speed) & runs["param"].isin([param, "default"])].sort_values(param)
            values = np.sort(at[param].unique())
            step = float(np.min(np.diff(values))) if len(values) > 1 else 0.02
            ok = at[at["status"] == "faithful"]
            groups, positions = [], []
            for _, row in ok.iterrows():
                cot = (
                    strides.loc[(strides["run"] == row["run"]) & strides["valid"].astype(bool), "cot"]
                    if len(strides)
                    else []
                )
                if len(cot):
                    x = row[param]
                    if measured and param in measured_col and np.isfinite(row.get(measured_col[param], np.nan)):
                        x = row[measured_col[param]]
                    groups.append(np.asarray(cot, dtype=float))
                    positions.append(float(x))
            if groups:
                bp = ax.boxplot(
                    groups,
                    positions=positions,
                    widths=0.6 * step,
                    whis=1.5,
                    patch_artist=True,
                    manage_ticks=False,
                    flierprops=dict(markersize=2, alpha=0.6),
                    medianprops=dict(color="black", linewidth=1.2),
                )
                for patch in bp["boxes"]:
                    patch.set(facecolor=color, alpha=0.75, linewidth=0.7)
                boxes += bp["boxes"]
            if intervals is not None and len(intervals):
                iv = intervals[np.isclose(intervals["speed"], speed) & (intervals["param"] == param)]
                iv = iv[np.isfinite(iv["low"])]
                if len(iv):
                    x = iv["value"].to_numpy() + 0.4 * step
                    yerr = [iv["mean"] - iv["low"], iv["high"] - iv["mean"]]
                    ax.errorbar(x, iv["mean"], yerr=yerr, fmt="none", ecolor="black", elinewidth=0.9, capsize=1.5)
            if paper:
                pts = [(v, c) for sp, p_, v, c in paper if np.isclose(sp, speed) and p_ == param and np.isfinite(c)]
                if pts:
                    ax.plot(
                        *zip(*pts, strict=True),
                        "D",
                        color="darkorange",
                        ms=4,
                        mec="black",
                        mew=0.5,
                        label="paper (reported)",
                    )
            unf = at[at["status"] == "unfaithful"]
            if len(unf) and "median_cot" in unf:
                ax.plot(unf[param], unf["median_cot"], "o", mfc="none", mec="0.4", ms=4, label="unfaithful (median)")
            failed = at[at["status"] == "failed"]
            if len(failed):
                strip = ax.get_xaxis_transform()
                ax.plot(
                    failed[param],
                    np.full(len(failed), -0.06),
                    "x",
                    color="crimson",
                    ms=5,
                    clip_on=False,
                    transform=strip,
                    label="failed",
                )
            if len(values):
                ax.set_xlim(values.min() - step, values.max() + step)
            ax.set_xlabel(label + (" (measured)" if measured and param in measured_col else ""))
            ax.set_ylabel("COT (eq. 3: absolute mechanical work)" if c == 0 else "")
            ax.set_ylim(bottom=0)
            ax.grid(axis="y", alpha=0.3)
            if r == 0:
                ax.set_title(f"{speed:g} m/s")
    handles = [
        plt.Rectangle((0, 0), 1, 1, facecolor="0.6", alpha=0.75, label="faithful run: COT over its strides"),
        plt.Line2D([], [], marker="o", mfc="none", mec="0.4", ls="", label="unfaithful run (median; not a result)"),
        plt.Line2D([], [], marker="x", color="crimson", ls="", label="failed run (below the axis)"),
    ]
    if intervals is not None and len(intervals):
        handles.append(plt.Line2D([], [], color="black", lw=0.9, label="95 % interval over replicates"))
    if paper:
        handles.append(plt.Line2D([], [], marker="D", color="darkorange", mec="black", ls="", label="paper (reported)"))
    # one legend row under three or more columns of panels, one entry per row under fewer (it must fit)
    ncol = len(handles) if len(speeds) >= 3 else 1
    rows = -(-len(handles) // ncol)
    fig.legend(handles=handles, loc="lower center", ncol=ncol, fontsize=8, frameon=False)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, (0.12 + 0.19 * rows) / fig.get_figheight(), 1, 1))
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return boxes


def one_stride(log: pd.DataFrame, strides: pd.DataFrame, which: int | None = None) -> pd.DataFrame:
    """The log rows of one recorded stride (the middle one by default)."""
    k = len(strides) // 2 if which is None else which
    s = strides.iloc[k]
    return log[(log["t"] >= s["t_start"]) & (log["t"] < s["t_end"])]


def figure4(cases: list[tuple[float, pd.DataFrame | None, pd.DataFrame | None, str]], speed: float, out: Path) -> None:
    """``cases``: (stride duration, log, strides, status text) per panel."""
    fig, axes = plt.subplots(1, len(cases), figsize=(4.5 * len(cases), 3.6), squeeze=False)
    for ax, (T, log, strides, status) in zip(axes[0], cases, strict=True):
        ax.set_title(
            f"T = {T:.2f} s" + ("" if status == "faithful" else "\n" + status),
            fontsize=8 if status != "faithful" else None,
        )
        if log is None or strides is None or not len(strides):
            ax.text(
                0.5,
                0.5,
                f"no steady bound:\n{status}",
                ha="center",
                va="center",
                transform=ax.transAxes,
                fontsize=8,
                wrap=True,
            )
            ax.set_xticks([])
            ax.set_yticks([])
            continue
        seg = one_stride(log, strides)
        power = joint_power(seg)
        t = power["t"] - power["t"].iloc[0]
        for leg, style in zip(LEGS, ("-", "--", "-", "--"), strict=True):
            for j, color in zip(("hip", "thigh", "calf"), ("tab:orange", "tab:blue", "tab:green"), strict=True):
                ax.plot(
                    t,
                    power[f"{leg}_{j}"],
                    style,
                    color=color,
                    lw=0.9,
                    alpha=1.0 if leg.startswith("F") else 0.55,
                    label=f"{leg} {j}",
                )
        ax.set_xlabel("time in stride (s)")
        ax.set_ylabel("|power| (W)")
    # one legend under the panels (inside a panel it hid the rear calves' peaks)
    # the joints' entries from the first panel that drew any (a panel without a steady run draws none)
    handles, labels = next((h for h in (ax.get_legend_handles_labels() for ax in axes.flat) if h[0]), ([], []))
    fig.legend(handles, labels, loc="lower center", ncol=6, fontsize=8, frameon=False)
    fig.suptitle(f"Absolute power of every joint over one stride at {speed:g} m/s (front: opaque, rear: faded)")
    fig.tight_layout(rect=(0, 0.55 / fig.get_figheight(), 1, 1))
    fig.savefig(out, dpi=110)
    plt.close(fig)


def figure1(
    log: pd.DataFrame | None, strides: pd.DataFrame | None, out: Path, n_strides: int = 3, status: str = ""
) -> None:
    """Footfall pattern: stance bars per leg over a few strides, from the measured contacts.  Without a
    steady run (``log`` None) the figure says why."""
    if log is None or strides is None or not len(strides):
        fig, ax = plt.subplots(figsize=(8, 2.6))
        ax.text(0.5, 0.5, f"no steady default bound: {status}", ha="center", va="center", transform=ax.transAxes)
        ax.set_axis_off()
        fig.savefig(out, dpi=110)
        plt.close(fig)
        return
    k = min(len(strides) - n_strides, len(strides) // 2) if len(strides) > n_strides else 0
    t0, t1 = strides["t_start"].iloc[k], strides["t_end"].iloc[min(k + n_strides, len(strides)) - 1]
    seg = log[(log["t"] >= t0) & (log["t"] < t1)]
    fig, ax = plt.subplots(figsize=(8, 2.6))
    dt = float(np.median(np.diff(seg["t"])))
    for i, leg in enumerate(LEGS):
        on = seg[f"contact_{leg}"].to_numpy() > 0.5
        edges = np.flatnonzero(np.diff(np.r_[0, on.astype(int), 0]))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            start = seg["t"].iloc[a] - t0
            ax.broken_barh([(start, (b - a) * dt)], (3 - i - 0.35, 0.7), color="gold", edgecolor="k", lw=0.5)
    for s in strides["t_start"].iloc[k : k + n_strides + 1]:
        ax.axvline(s - t0, color="0.5", lw=0.6, ls=":")
    ax.set_yticks([3, 2, 1, 0], LEGS)
    ax.set_xlabel("time (s); dotted: front touchdowns")
    ax.set_title("Footfall pattern of the default bound, measured from MuJoCo's contact forces")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def study_figures(
    runs: pd.DataFrame,
    strides: pd.DataFrame,
    sweep_dir: Path,
    defaults: dict[str, float],
    power_speed: float,
    power_stride_durations,
    out: Path,
    intervals: pd.DataFrame | None = None,
    plots: Path | None = None,
) -> None:
    """Figs. 3, 4 and 1 of a sweep into ``out`` (the run logs Figs. 1 and 4 read from the sweep's folders);
    Fig. 3 with the replicates' ``intervals`` and the paper's reported values; the COT series of Fig. 3
    as CSV files for DVC plots into ``plots`` (one per speed and parameter)."""
    from pipeline.report.claims import paper_values

    out.mkdir(parents=True, exist_ok=True)
    title = "Cost of transport (eq. 3) against the gait parameters, on the A1's actuator"
    figure3(runs, strides, out / "fig3_cot.png", defaults, title=title, intervals=intervals, paper=paper_values())
    if plots is not None:
        write_plot_series(runs, strides, defaults, intervals, plots)

    def case(row: pd.Series | None) -> tuple[pd.DataFrame | None, pd.DataFrame | None, str]:
        if row is None:
            return None, None, "not in the sweep"
        path = run_folder(sweep_dir, row)
        if row["status"] != "faithful" or not (path / "log.parquet").exists():
            return None, None, f"{row['status']}: {str(row['reason'])[:70]}"
        return read_log(path), strides[strides["run"] == row["run"]].reset_index(drop=True), "faithful"

    cases = []
    for T, row in figure4_runs(runs, defaults, power_speed, power_stride_durations):
        log, s, status = case(row)
        if log is None:
            # the longest faithful stride at most T instead, labelled
            line = runs[np.isclose(runs["speed"], power_speed) & (runs["status"] == "faithful")]
            line = line.assign(param=varied(line, defaults))
            line = line[line["param"].isin(["stride_duration", "default"]) & (line["stride_duration"] <= T + 1e-9)]
            if len(line):
                sub = line.sort_values("stride_duration").iloc[-1]
                log, s, _ = case(sub)
                if log is not None:
                    status = (
                        f"T {T:.2f} s not faithful ({status}); the longest faithful: {sub['stride_duration']:.2f} s"
                    )
                    T = float(sub["stride_duration"])
        cases.append((T, log, s, status))
    figure4(cases, power_speed, out / "fig4_power.png")
    log, default_strides, status = case(find_run(runs, power_speed, defaults))
    figure1(log, default_strides, out / "fig1_footfall.png", status=status)


def ideal_figure(
    runs: pd.DataFrame,
    strides: pd.DataFrame,
    defaults: dict[str, float],
    out: Path,
    intervals: pd.DataFrame | None = None,
) -> None:
    """Fig. 3 of the sweep on ideal torque sources (the paper's plant) into ``out``."""
    from pipeline.report.claims import paper_values

    title = "Cost of transport (eq. 3) against the gait parameters, on ideal torque sources (the paper's plant)"
    figure3(runs, strides, out, defaults, title=title, intervals=intervals, paper=paper_values())


def write_plot_series(
    runs: pd.DataFrame, strides: pd.DataFrame, defaults: dict[str, float], intervals: pd.DataFrame | None, out: Path
) -> None:
    """Fig. 3's series as CSV for ``dvc plots``: per speed and parameter, ``out/cot_v<speed>_<param>.csv``
    with the value, the median COT of the faithful run and the replicates' interval (empty if none)."""
    from pipeline.analysis.sweeps import GAIT_PARAMETERS, medians

    out.mkdir(parents=True, exist_ok=True)
    for speed in sorted(runs["speed"].unique()):
        for param in GAIT_PARAMETERS:
            med = medians(runs, strides, speed, param, defaults)
            table = pd.DataFrame({"value": med.index, "median_cot": med.to_numpy()})
            if intervals is not None and len(intervals):
                iv = intervals[np.isclose(intervals["speed"], speed) & (intervals["param"] == param)]
                table = table.merge(iv[["value", "low", "high"]].round({"value": 3}), on="value", how="left")
            else:
                table = table.assign(low=np.nan, high=np.nan)
            table.round(6).to_csv(out / f"cot_v{speed:g}_{param}.csv", index=False)


def message_figure(out: Path, title: str, runs: pd.DataFrame) -> None:
    """A figure that says why there is nothing to plot, with the runs' reasons (e.g. every log invalid)."""
    fig, ax = plt.subplots(figsize=(8, 3))
    reasons = runs["reason"].astype(str).str[:110].tolist()[:8] if len(runs) and "reason" in runs else []
    ax.text(0.02, 0.95, "\n".join([title, ""] + reasons), va="top", ha="left", fontsize=8, transform=ax.transAxes)
    ax.axis("off")
    fig.savefig(out, dpi=110)
    plt.close(fig)
