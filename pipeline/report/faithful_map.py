"""The faithful / unfaithful / failed map of the paper's grid for the study's controller and the paper's
stance law, the default gait measured at each speed, other gaits, and the paper's law diagnosed: where
it fails, the mechanism measured from its runs, and what each documented change does on its own.
Written by the faithful stage (``pipeline.stages.faithful``).

Map rows: one character per grid value in order, ``F`` faithful (``f`` outside the paper's feasible
range, ``pipeline.study.design.PAPER_RANGES``), ``u`` unfaithful, ``x`` failed; the range between bars.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from controller.gait import Gait
from pipeline.analysis.sweeps import GAIT_PARAMETERS, SYMBOL, varied
from pipeline.study.design import in_paper_range
from robot.constants import GRAVITY

MARK = {"faithful": "F", "unfaithful": "u", "failed": "x"}


def _line(runs: pd.DataFrame, speed: float, param: str, defaults: dict[str, float]) -> pd.DataFrame:
    at = runs[np.isclose(runs["speed"], speed)]
    at = at.assign(param=varied(at, defaults))
    return at[at["param"].isin([param, "default"])].sort_values(param)


def map_row(line: pd.DataFrame, speed: float, param: str) -> str:
    """``xx|FFFFuF|uu``: the statuses along ``param``, the paper's range between the bars."""
    out, state = [], None
    for _, r in line.iterrows():
        inside = bool(in_paper_range(speed, param, r[param]))
        if state is not None and inside != state:
            out.append("|")
        state = inside
        out.append(MARK[r["status"]] if inside or r["status"] != "faithful" else "f")
    return "".join(out)


def inside_counts(runs: pd.DataFrame, defaults: dict[str, float]) -> pd.DataFrame:
    """Per speed: grid points (one-at-a-time lines, the default counted once) inside the paper's ranges,
    how many faithful; and over the whole grid faithful / unfaithful / failed."""
    rows = []
    for speed in sorted(runs["speed"].unique()):
        at = runs[np.isclose(runs["speed"], speed)].assign(param=lambda d: varied(d, defaults))
        inside = []
        for _, r in at.iterrows():
            if r["param"] == "default":
                inside.append(True)
            elif r["param"] in GAIT_PARAMETERS:
                inside.append(bool(in_paper_range(speed, r["param"], r[r["param"]])))
            else:
                inside.append(False)
        inside = np.array(inside)
        faithful = (at["status"] == "faithful").to_numpy()
        counts = at["status"].value_counts()
        rows.append(
            {
                "speed": speed,
                "inside": int(inside.sum()),
                "inside_faithful": int((inside & faithful).sum()),
                "faithful": int(counts.get("faithful", 0)),
                "unfaithful": int(counts.get("unfaithful", 0)),
                "failed": int(counts.get("failed", 0)),
            }
        )
    return pd.DataFrame(rows)


def _counts_table(title: str, counts: pd.DataFrame) -> list[str]:
    header = "| speed (m/s) | faithful inside the paper's ranges | whole grid: faithful / unfaithful / failed |"
    lines = [f"**{title}**", "", header, "|---|---|---|"]
    for c in counts.to_dict("records"):
        share = c["inside_faithful"] / c["inside"] if c["inside"] else math.nan
        lines.append(
            f"| {c['speed']:.1f} | {c['inside_faithful']}/{c['inside']} ({share:.0%}) | "
            f"{c['faithful']} / {c['unfaithful']} / {c['failed']} |"
        )
    tot_in, tot_f = counts["inside"].sum(), counts["inside_faithful"].sum()
    lines.append(
        f"| all | {tot_f}/{tot_in} ({tot_f / max(tot_in, 1):.0%}) | {counts['faithful'].sum()} / "
        f"{counts['unfaithful'].sum()} / {counts['failed'].sum()} |"
    )
    return lines + [""]


def _map_table(runs: pd.DataFrame, defaults: dict[str, float]) -> list[str]:
    lines = ["| speed (m/s) | parameter | grid | map (paper's range between the bars) |", "|---|---|---|---|"]
    for speed in sorted(runs["speed"].unique()):
        for param in GAIT_PARAMETERS:
            line = _line(runs, speed, param, defaults)
            if not len(line):
                continue
            grid = f"{line[param].min():.2f}-{line[param].max():.2f}"
            lines.append(f"| {speed:.1f} | {SYMBOL[param]} | {grid} | `{map_row(line, speed, param)}` |")
    return lines + [""]


def measured_table(runs: pd.DataFrame) -> list[str]:
    """The measured gait of each run (rows of ``runs``)."""
    lines = [
        "| run | status | gamma | phase error | T (s) | flights as commanded | speed (m/s) | hip RMS vs eq. 2 (cm) "
        "| max joint speed (rad/s) | max torque asked (N m) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in runs.iterrows():
        name = (
            f"{r.get('pattern', 'bound')} {r['speed']:.1f} m/s, gamma {r['duty_factor']:.2f} "
            f"phi {r['phase_shift']:.2f} T {r['stride_duration']:.2f}"
            + (f" lead {r['lead']:.2f}" if r.get("pattern") in ("gallop", "walk") else "")
        )
        lines.append(
            f"| {name} | {r['status']} | {_f(r, 'measured_duty_factor', 3)} | {_f(r, 'measured_phase_error', 3)} | "
            f"{_f(r, 'measured_stride_duration', 4)} | {_pct(r, 'measured_flight_share')} | "
            f"{_f(r, 'measured_speed', 3)} | "
            f"{_f(r, 'measured_hip_height_rms', 2, 100)} | {_f(r, 'measured_joint_speed', 1)} | "
            f"{_f(r, 'measured_torque_demand', 1)} |"
        )
    return lines + [""]


def _f(r, key: str, digits: int, scale: float = 1.0) -> str:
    v = r.get(key)
    return "-" if v is None or not np.isfinite(v) else f"{v * scale:.{digits}f}"


def _pct(r, key: str) -> str:
    v = r.get(key)
    return "-" if v is None or not np.isfinite(v) else f"{v:.0%}"


def support_fraction(row) -> float:
    gait = Gait(row["duty_factor"], row["phase_shift"], row["stride_duration"]).periodic()
    return 1.0 - sum(b - a for a, b in gait.flight_phases())


def weight_mechanism(runs: pd.DataFrame, defaults: dict[str, float], kp_z: float) -> list[str]:
    """The paper's law along gamma at each speed: the extra stance acceleration its PD must make from an
    error, g (1/s - 1) with s the support fraction (= g (1 - 2 gamma) / (2 gamma) for the bound with two
    flights), the hip sag that predicts at the height gain ``kp_z``, and the sag measured (stance hip
    below eq. 2, mean over recorded strides), with the measured speed."""
    lines = [
        "| speed (m/s) | gamma | status | extra acceleration g(1/s - 1) (m/s^2) | predicted sag (cm) "
        "| measured mean hip error (cm) | speed (m/s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for speed in sorted(runs["speed"].unique()):
        line = _line(runs, speed, "duty_factor", defaults)
        for _, r in line.iterrows():
            s = support_fraction(r)
            extra = GRAVITY * (1.0 / s - 1.0)
            lines.append(
                f"| {speed:.1f} | {r['duty_factor']:.2f} | {r['status']} | {extra:.1f} | {-100 * extra / kp_z:.1f} | "
                f"{_f(r, 'measured_hip_height_mean', 1, 100)} | {_f(r, 'measured_speed', 2)} |"
            )
    return lines + [""]


def missed_inside(runs: pd.DataFrame, defaults: dict[str, float]) -> list[str]:
    """Per speed, the grid points inside the paper's ranges that are not faithful: the value, the status
    and its reason (the failure, or the checks it missed), so a share under the target says why."""
    at = runs.assign(param=varied(runs, defaults))

    def inside(r) -> bool:
        if r["param"] == "default":
            return True
        return r["param"] in GAIT_PARAMETERS and bool(in_paper_range(r["speed"], r["param"], r[r["param"]]))

    def point(r) -> str:
        where = "the default gait" if r["param"] == "default" else f"{SYMBOL[r['param']]} {r[r['param']]:g}"
        return f"{where} {r['status']} ({str(r['reason']).split(' at t =')[0]})"

    lines = []
    for speed in sorted(at["speed"].unique()):
        missed = [
            r for _, r in at[np.isclose(at["speed"], speed) & (at["status"] != "faithful")].iterrows() if inside(r)
        ]
        lines.append(
            f"- {speed:g} m/s: " + ("none" if not missed else f"{len(missed)}: " + "; ".join(map(point, missed)))
        )
    return lines + [""]


def failure_reasons(runs: pd.DataFrame) -> list[str]:
    """The failure reasons (the part before the time) and the first missed checks, counted."""
    failed = runs[runs["status"] == "failed"]["reason"].astype(str).str.split(" at t =").str[0]
    failed = failed.str.replace(r"\(.*?\)", "", regex=True).str.replace(r"[A-Z]{2}_\w+", "a leg", regex=True)
    unfaithful = runs[runs["status"] == "unfaithful"]["reason"].astype(str).str.split(";").str[0]
    unfaithful = unfaithful.str.replace(r"[-+]?\d+(\.\d+)?%?", "#", regex=True)
    lines = ["| outcome | count |", "|---|---|"]
    for label, series in (("failed", failed), ("unfaithful, first check", unfaithful)):
        for text, n in series.str.strip().value_counts().items():
            lines.append(f"| {label}: {text} | {n} |")
    return lines + [""]


def change_table(baseline: pd.DataFrame, changes: dict[str, tuple[str, pd.DataFrame]]) -> list[str]:
    """Each change's runs against the paper's law at the same grid points."""
    lines = [
        "| change | what | grid points | faithful | unfaithful | failed | ran (not failed): mean speed error "
        "| mean hip error (cm) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    keys = ["speed", "duty_factor", "phase_shift", "stride_duration"]
    for name, (what, runs) in {"none (as published)": ("", None), **changes}.items():
        if runs is None:
            if not len(changes):
                break
            first = next(iter(changes.values()))[1]
            runs = baseline.merge(first[keys], on=keys)
        counts = runs["status"].value_counts()
        ran = runs[runs["status"] != "failed"]
        err = (ran["measured_speed"] / ran["speed"] - 1.0).abs().mean() if len(ran) else math.nan
        sag = 100 * ran["measured_hip_height_mean"].mean() if len(ran) else math.nan
        lines.append(
            f"| {name} | {what} | {len(runs)} | {counts.get('faithful', 0)} | {counts.get('unfaithful', 0)} | "
            f"{counts.get('failed', 0)} | {err:.0%} | {sag:.1f} |"
        )
    return lines + [""]


def report(
    main: pd.DataFrame,
    ideal: pd.DataFrame,
    paper_law: pd.DataFrame,
    changes: dict[str, tuple[str, pd.DataFrame]],
    gaits: pd.DataFrame,
    defaults: dict[str, float],
    kp_z: float,
) -> str:
    """The markdown report (module docstring); ``main``, ``ideal``, ``paper_law``: the runs tables of the
    study's controller on the A1's actuator and on ideal torque sources, and of the paper's law (ideal)."""
    lines = [
        "# Does the robot do the gait it is told? The faithful map",
        "",
        "A run is **faithful** when over its 30 recorded strides the robot executed the commanded gait, measured",
        "from physics-step contacts (pipeline/analysis/faithful.py): mean duty factor and every leg's phase within",
        "0.02, stride duration within 1 %, the commanded flights in 95 % of the strides, speed within 3 %, the",
        "stance hip within 1.5 cm RMS of eq. 2, no joint asked for more than 33.5 N m nor moved faster than",
        "21 rad/s at any physics step.  **unfaithful**: it ran but missed a check; **failed**: stopped (reason).",
        "Only faithful runs enter the figures and claims.",
        "",
        "Two plants: the **A1's actuator** (the study's default: reflected rotor inertia, joint friction, the",
        "motor's torque-speed envelope at the battery voltage; conf/actuator/a1.yaml) and **ideal torque",
        "sources** within 33.5 N m (the paper's Gazebo plant; conf/actuator/ideal.yaml).  The paper's law runs",
        "on the ideal plant, as the paper ran it.",
        "",
        "## Counts",
        "",
        *_counts_table(
            "The study's controller (the reference controller: docs/reference_controller.md), A1 actuator",
            inside_counts(main, defaults),
        ),
        *_counts_table("The study's controller, ideal torque sources", inside_counts(ideal, defaults)),
        "Not faithful inside the paper's ranges, the study's controller on the A1's actuator (the status and its",
        "reason: the failure, or the checks the run missed):",
        "",
        *missed_inside(main, defaults),
        "The same on ideal torque sources:",
        "",
        *missed_inside(ideal, defaults),
        *_counts_table(
            "The paper's stance law (conf/controller/paper.yaml), ideal torque sources",
            inside_counts(paper_law, defaults),
        ),
        "## Maps",
        "",
        "One character per grid value (`F` faithful, `u` unfaithful, `x` failed; `f` faithful outside the",
        "paper's range); the paper's feasible range at that speed between the bars.",
        "",
        "**The study's controller, A1 actuator**",
        "",
        *_map_table(main, defaults),
        "**The study's controller, ideal torque sources**",
        "",
        *_map_table(ideal, defaults),
        "**The paper's stance law**",
        "",
        *_map_table(paper_law, defaults),
        "## The default gait at each speed (the study's controller, A1 actuator)",
        "",
        *measured_table(main.assign(param=varied(main, defaults)).query("param == 'default'").sort_values("speed")),
        "## The default gait at each speed (the study's controller, ideal torque sources)",
        "",
        *measured_table(ideal.assign(param=varied(ideal, defaults)).query("param == 'default'").sort_values("speed")),
        "## Other gaits (the study's controller, A1 actuator, 30 strides each)",
        "",
        *measured_table(gaits),
        "## The paper's stance law: why it fails",
        "",
        "Outcomes over its grid:",
        "",
        *failure_reasons(paper_law),
        "**The weight it cannot carry.**  The law compensates gravity as if a foot were always down (b_d's",
        "m (a - g)), so over the stance it must make the weight of the flights, an extra mean acceleration",
        "g (1/s - 1) with s the fraction of the stride with a foot down, from its PD's error: a sag of that over",
        f"its height gain (kp_z = {kp_z:g} s^-2, the early-stance and rear gain).  Along gamma:",
        "",
        *weight_mechanism(paper_law, defaults, kp_z),
        "**The smallest changes, each on its own** (the paper's feasible ranges, coarser grid):",
        "",
        *change_table(paper_law, changes),
    ]
    return "\n".join(lines) + "\n"


def map_figure(studies: dict[str, pd.DataFrame], defaults: dict[str, float], out) -> None:
    """The faithful map as a chart: per speed (columns) and parameter (rows), one strip per controller
    (``studies``: name -> runs), each grid value marked faithful / unfaithful / failed, the paper's
    feasible range shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pipeline.study.design import PAPER_RANGES

    style = {"faithful": ("s", "tab:green"), "unfaithful": ("o", "tab:orange"), "failed": ("x", "crimson")}
    names = list(studies)
    speeds = sorted(next(iter(studies.values()))["speed"].unique())
    fig, axes = plt.subplots(3, len(speeds), figsize=(4.4 * len(speeds), 6.0), squeeze=False)
    for c, speed in enumerate(speeds):
        for r, param in enumerate(GAIT_PARAMETERS):
            ax = axes[r][c]
            lo, hi = PAPER_RANGES.get(round(speed, 6), {}).get(param, (np.nan, np.nan))
            if np.isfinite(lo):
                ax.axvspan(lo, hi, color="0.9", zorder=0)
            for k, name in enumerate(names):
                line = _line(studies[name], speed, param, defaults)
                for status, (marker, color) in style.items():
                    sel = line[line["status"] == status]
                    ax.plot(
                        sel[param],
                        np.full(len(sel), len(names) - 1 - k),
                        marker,
                        color=color,
                        ms=4,
                        ls="",
                        mfc=color if marker == "s" else "none",
                    )
            ax.set_yticks(range(len(names)))
            ax.set_yticklabels(list(reversed(names)) if c == 0 else [], fontsize=7)
            ax.set_ylim(-0.6, len(names) - 0.4)
            ax.set_xlabel(SYMBOL[param], fontsize=8)
            if r == 0:
                ax.set_title(f"{speed:g} m/s")
    handles = [
        plt.Line2D([], [], marker=m, color=col, ls="", mfc=col if m == "s" else "none", label=s)
        for s, (m, col) in style.items()
    ]
    handles.append(plt.Rectangle((0, 0), 1, 1, color="0.9", label="the paper's feasible range"))
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8, frameon=False)
    fig.suptitle("Does the robot do the gait it is told? Faithful, unfaithful and failed runs of the paper's grid")
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.savefig(out, dpi=110)
    plt.close(fig)
