"""The trajectory library's report (reports/trajectory_optimum.md) and figure: per speed and gait the
energy-optimal stride's COT (what the robot could do), beside the gait map's controller optimum (what the
controller does), and the comparison with the same group's trajectory optimisation."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from pipeline.report.anchor import ANCHOR_COT, ANCHOR_MASS  # noqa: E402
from pipeline.study.trajectory import TrajectoryDesign  # noqa: E402

MEASURE_NAMES = {"cot": "eq. 3", "cot_electrical": "electrical", "cot_positive": "positive work"}
#: the study's gaits (``controller.gait``) that the library's gaits are closest to in the gait map
MAP_GAIT = {
    "bound": "bound",
    "pronk": "pronk",
    "trot": "trot",
    "trot_no_flight": "trot",  # the map's trot is either: its duty factor spans 0.14-0.8
    "pace": "pace",
    "pace_no_flight": "pace",
    "gallop": "gallop",
    "walk": "walk",
}


def _swing(design: TrajectoryDesign) -> str:
    """The swing's clearance as the programme imposes it (``TrajectoryDesign.swing_profile``)."""
    step = f"{design.clearance * 100:g} cm"
    if design.swing_profile:
        return f"every swing node at least {step} × (1 − cos 2πx)/2 high, x its time fraction of the swing"
    return f"every swing {step} clear at its middle node"


def _fmt(x: float, digits: int = 3) -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def map_column(gait_map: pd.DataFrame, measure: str) -> tuple[str | None, str]:
    """The gait map's column of ``measure`` on the A1's actuator where it has one, and its words."""
    realistic = f"{measure}_realistic"
    if realistic in gait_map.columns:
        return realistic, f"{MEASURE_NAMES[measure]}, the A1's actuator"
    if measure == "cot" and "cot" in gait_map.columns:
        return "cot", "eq. 3 on the map's own plant (its `cot` column)"
    return None, ""


def _map_value(gait_map: pd.DataFrame | None, gait: str, speed: float, column: str | None) -> float:
    if gait_map is None or column is None or gait not in MAP_GAIT:
        return math.nan
    row = gait_map[(gait_map["gait"] == MAP_GAIT[gait]) & ((gait_map["speed"] - speed).abs() < 1e-9)]
    return float(row.iloc[0][column]) if len(row) and pd.notna(row.iloc[0][column]) else math.nan


def report(
    library: pd.DataFrame,
    smoothing: pd.DataFrame,
    design: TrajectoryDesign,
    gait_map: pd.DataFrame | None,
    tracking: pd.DataFrame | None = None,
) -> str:
    own = library[library["plant"] == "realistic"]
    lines = [
        "# The energy-optimal stride of each gait: what the A1 could do",
        "",
        "Each number is one periodic stride of the whole A1 (robot/a1.urdf, 12.777 kg) solved by direct "
        "collocation (pipeline/trajopt/, docs/trajectory_optimum.md) on the A1's actuator: reflected rotor "
        "inertia, joint friction, |τ| ≤ 33.5 N m, |q̇| ≤ 21 rad/s and the motor's voltage limit; ground "
        f"friction {design.friction:g}; plastic landings; {_swing(design)}; the stride starting at zero "
        "yaw (heading the way it travels); the trunk origin "
        f"{design.trunk_margin * 100:g} cm above the fall test's height and every body but the feet "
        f"{design.body_clearance * 1e3:g} mm off the ground at every node; phases of "
        f"{design.nodes} nodes at most {design.max_step * 1e3:g} ms apart, flights of at least "
        f"{design.flight_min * 1e3:g} ms. COT: energy per stride over m g d, exact (no smoothing) at the "
        "solved nodes. "
        "*Eq. 3*: Σ|τ q̇|; *electrical*: the battery's, the joints on one bus. Each row's stride is the "
        "cheapest accepted one of the library's solves at its speed (the cold guesses, and warm starts up "
        "and down the speeds); *accepted*: IPOPT "
        "converged and Pinocchio's independent integration of every phase stays within "
        f"{design.check_position * 1e3:g} mm and {design.check_angle:g} rad of the solved nodes.",
        "",
        "These are local optima of a non-convex programme: a cheaper stride of the same contact sequence may "
        "exist, so each COT is an upper bound on the robot's optimum for that sequence.",
        "",
    ]
    for measure in design.measures:
        rows = own[own["measure"] == measure]
        if rows.empty:
            continue
        col, words = map_column(gait_map, measure) if gait_map is not None else (None, "")
        lines += [f"## Optimised for {MEASURE_NAMES[measure]}", ""]
        if col:
            lines += [f"*map*: the gait map's controller optimum ({words}); *map / optimum*: the controller's "
                      "cost over the robot's, so 1 less that is the controller's share.", ""]  # fmt: skip
        header = (
            "| speed m/s | gait | COT | eq. 3 | electrical | T s | duty FR/FL/RR/RL | map | map / optimum | status |"
        )
        lines += [header, "|---" * 10 + "|"]
        for speed, group in rows.groupby("speed", sort=True):
            group = group.sort_values(measure)
            for _, r in group.iterrows():
                duties = "/".join(f"{r[f'duty_{leg}']:.2f}" for leg in ("FR", "FL", "RR", "RL"))
                mapped = _map_value(gait_map, r["gait"], speed, col)
                ratio = mapped / r[measure] if r["accepted"] and not math.isnan(mapped) else math.nan
                status = "accepted" if r["accepted"] else f"rejected: {r['reason']}"
                cot = _fmt(r[measure]) if r["accepted"] else f"({_fmt(r[measure])})"
                lines.append(
                    f"| {speed:g} | {r['gait']} | {cot} | {_fmt(r['cot'])} | {_fmt(r['cot_electrical'])} | "
                    f"{r['stride_duration']:.3f} | {duties} | {_fmt(mapped)} | {_fmt(ratio, 2)} | {status} |"
                )
        lines += ["", "**Cheapest per speed** (accepted strides): " + _winners(rows, measure), ""]
    lines += _tracking(tracking, gait_map, design)
    lines += _anchor(library, design)
    lines += _smoothing(smoothing, design)
    lines += _checks(library)
    return "\n".join(lines) + "\n"


def _tracking(tracking: pd.DataFrame | None, gait_map: pd.DataFrame | None, design: TrajectoryDesign) -> list[str]:
    if tracking is None or tracking.empty:
        return []
    t = design.tracking
    measure = t.measure
    col, words = map_column(gait_map, measure) if gait_map is not None else (None, "")
    name = MEASURE_NAMES[measure]
    lines = [
        "## The optimum tracked in MuJoCo",
        "",
        f"Each kept {name} stride run closed loop on the study's plant (pipeline/trajopt/track.py): MuJoCo, "
        "the A1's actuator with its envelope, the joint PD at the physics rate and one tick of latency; the "
        "stride's joint angles, rates and torques as the reference, with whole-body feedback through the feet "
        "down and foot placement in swing. It starts on the trajectory and runs "
        f"{t.settle_strides} strides before {t.record_strides} recorded ones, judged by the study's faithful "
        "test against the stride's own contact schedule (the test's contact debounce is 10 ms, so a "
        "flight or a stance of 10 ms or less may not be seen) and costed by the study's energetics "
        "(median over the recorded strides; on the A1's actuator, from the physics steps' exact power).",
        "",
        f"*trajectory*: the stride's own {name} COT; *tracked*: the closed loop's; *tracked / trajectory*: "
        "what tracking it costs on top of the optimum"
        + (f"; *map*: the gait map's controller optimum ({words})." if col else "."),
        "",
        "| speed m/s | gait | trajectory | tracked | tracked / trajectory | tracked eq. 3 | map | map / tracked "
        "| verdict |",
        "|---" * 9 + "|",
    ]
    for _, r in tracking.sort_values(["speed", "gait"]).iterrows():
        mapped = _map_value(gait_map, r["gait"], r["speed"], col)
        tracked = r[f"tracked_{measure}"]
        verdict = r["status"] + (f": {r['reason']}" if isinstance(r["reason"], str) and r["reason"] else "")
        lines.append(
            f"| {r['speed']:g} | {r['gait']} | {_fmt(r[f'trajectory_{measure}'])} | {_fmt(tracked)} | "
            f"{_fmt(r['ratio'], 2)} | {_fmt(r['tracked_cot'])} | {_fmt(mapped)} | {_fmt(mapped / tracked, 2)} | "
            f"{verdict} |"
        )
    faithful = tracking[tracking["status"] == "faithful"]
    lines += ["", f"{len(faithful)} of {len(tracking)} tracked strides faithful.", ""]
    return lines


def _winners(rows: pd.DataFrame, measure: str) -> str:
    parts = []
    for speed, group in rows[rows["accepted"]].groupby("speed", sort=True):
        best = group.sort_values(measure).iloc[0]
        parts.append(f"{speed:g} m/s {best['gait']} {best[measure]:.3f}")
    return "; ".join(parts) if parts else "none"


def _anchor(library: pd.DataFrame, design: TrajectoryDesign) -> list[str]:
    rows = library[library["plant"] == "anchor"]
    if rows.empty:
        return []
    a = design.anchor
    lines = [
        "## Against the same group's trajectory optimisation",
        "",
        "The anchor (Alqaham, Cheng, Gan, RA-L 2024; DLARlab/EnergyOptimalGaitSelection, `+AllCosts/COT.m`) "
        f"minimises Σ|u q̇| dt / (M g Δx), M = {ANCHOR_MASS} kg, on ideal actuators. For the comparison this "
        "library's strides are solved again on its model where the two differ and it can be matched "
        "(`trajopt.anchor`): ideal torque sources (no rotor inertia, friction or voltage limit); a planar "
        "stride (lateral position, yaw, roll and hip abduction at zero); "
        f"|pitch| ≤ {math.degrees(a.pitch):.0f}°; every phase at least {a.phase_min * 1e3:.0f} ms; each swing's "
        f"middle {a.clearance_share:.0%} of nodes {a.clearance * 100:.0f} cm above the ground; a foot down's "
        f"calf joint within {math.degrees(a.stance_calf[0]):.0f}° to {math.degrees(a.stance_calf[1]):.0f}°; a "
        f"landing foot's centre moving at most {a.landing_horizontal:g} m/s horizontally and "
        f"{-a.landing_vertical[1]:g} to {-a.landing_vertical[0]:g} m/s down just before touchdown. What still "
        "differs: this model's 12.777 kg and its mass distribution (robot/a1.urdf), its rolling 2 cm foot "
        "spheres against the anchor's point feet, the anchor's 4 cm clearance in flights, its joint paths as "
        "Bézier polynomials per phase, and this library's 0.14 s cap on a phase (8 nodes, 20 ms apart).",
        "",
        "| speed m/s | gait | this library, anchor's model | anchor | ratio | status |",
        "|---|---|---|---|---|---|",
    ]
    for _, r in rows.sort_values(["speed", "gait"]).iterrows():
        anchor = ANCHOR_COT.get(r["gait"], {}).get(r["speed"])
        ratio = r["cot"] / anchor if anchor and r["accepted"] else math.nan
        status = "accepted" if r["accepted"] else f"rejected: {r['reason']}"
        lines.append(
            f"| {r['speed']:g} | {r['gait']} | {_fmt(r['cot'])} | {_fmt(anchor)} | {_fmt(ratio, 2)} | {status} |"
        )
    lines += ["", "The anchor's numbers and where they come from: pipeline/report/anchor.py.", ""]
    return lines


def _smoothing(smoothing: pd.DataFrame, design: TrajectoryDesign) -> list[str]:
    if smoothing.empty:
        return []
    lines = [
        "## The smoothing's effect",
        "",
        f"The library optimises |x| as sqrt(x² + ε²) − ε with ε = {design.smoothing:g} W. The same strides "
        f"solved again from themselves with ε × {design.smoothing_factor:g} and ε / {design.smoothing_factor:g}: "
        "the objective (smoothed) and the exact eq. 3 COT.",
        "",
        "| gait | speed m/s | ε W | objective | eq. 3 exact | T s | accepted |",
        "|---|---|---|---|---|---|---|",
    ]
    for _, r in smoothing.sort_values(["gait", "speed", "smoothing"]).iterrows():
        lines.append(
            f"| {r['gait']} | {r['speed']:g} | {r['smoothing']:g} | {_fmt(r['objective'], 4)} | "
            f"{_fmt(r['cot'], 4)} | {r['stride_duration']:.3f} | {'yes' if r['accepted'] else 'no'} |"
        )
    return lines + [""]


def _checks(library: pd.DataFrame) -> list[str]:
    ok = library[library["accepted"]]
    if ok.empty:
        return []
    return [
        "## The independent checks of the kept strides",
        "",
        f"- Pinocchio's integration of every phase (RK4, driven by the solved torques, the feet down held by "
        f"the ground's contact dynamics): trunk within "
        f"{ok['check_position_m'].max() * 1e3:.2f} mm, angles within {ok['check_angle_rad'].max():.3f} rad, "
        f"velocities within {ok['check_velocity'].max():.3f} (m/s or rad/s), every foot down within "
        f"{ok['check_foot_m'].max() * 1e3:.2f} mm of the ground; the ground forces that the torques alone give "
        f"there differ from the solved ones by at most {ok['check_force_N'].max():.1f} N.",
        f"- The friction cone and the push: violated by at most {ok['check_cone_N'].max():.3g} N.",
        f"- Every landing's momentum balance (Pinocchio's mass matrix): within {ok['check_impact_Ns'].max():.2g} N s.",
        f"- {len(ok)} of {len(library)} strides accepted.",
        "",
    ]


def map_lines(library: pd.DataFrame, measure: str) -> pd.DataFrame:
    """The trajectory optimum per gait of the gait map and speed (gait, speed, cot): the cheapest accepted
    stride under ``measure`` on the A1's actuator among the library's gaits that are that map gait
    (``MAP_GAIT``: the map's trot is the cheaper of the trot with and without flight), optimised for
    ``measure``."""
    own = library[
        (library["plant"] == "realistic") & library["accepted"].astype(bool) & (library["measure"] == measure)
    ]
    own = own[own["gait"].isin(list(MAP_GAIT))].assign(gait=lambda t: t["gait"].map(MAP_GAIT))
    if own.empty:
        return pd.DataFrame(columns=["gait", "speed", "cot"])
    best = own.groupby(["gait", "speed"], sort=False)[measure].min().reset_index()
    return best.rename(columns={measure: "cot"}).sort_values(["gait", "speed"], kind="stable", ignore_index=True)


def map_figure(library: pd.DataFrame, gait_map: pd.DataFrame, design, path: Path) -> None:
    """The gait map's COT figure (``pipeline.report.gaitmap.figure_cot``; ``design``: the gait map's) with
    each gait's trajectory optimum under the map's measure as a dashed line."""
    from pipeline.report.gaitmap import figure_cot

    path.parent.mkdir(parents=True, exist_ok=True)
    figure_cot(gait_map, None, path, design, map_lines(library, design.measure))


def figure(
    library: pd.DataFrame, gait_map: pd.DataFrame | None, path: Path, tracking: pd.DataFrame | None = None
) -> None:
    own = library[(library["plant"] == "realistic") & library["accepted"]]
    measures = list(dict.fromkeys(own["measure"])) or ["cot"]
    fig, axes = plt.subplots(1, len(measures), figsize=(6.5 * len(measures), 4.5), squeeze=False)
    colours = dict(zip(sorted(library["gait"].unique()), plt.get_cmap("tab10").colors, strict=False))
    for ax, measure in zip(axes[0], measures, strict=True):
        rows = own[own["measure"] == measure]
        col = map_column(gait_map, measure)[0] if gait_map is not None else None
        for gait, group in rows.groupby("gait"):
            group = group.sort_values("speed")
            ax.plot(group["speed"], group[measure], "-o", ms=4, color=colours[gait], label=f"{gait} (optimum)")
            if col and gait in MAP_GAIT:
                m = gait_map[gait_map["gait"] == MAP_GAIT[gait]].sort_values("speed")
                ax.plot(m["speed"], m[col], "x--", ms=5, lw=0.8, color=colours[gait], alpha=0.7)
        if tracking is not None and len(tracking):
            done = tracking[(tracking["measure"] == measure) & (tracking["status"] != "no trajectory")]
            for gait, group in done.groupby("gait"):
                faithful = group["status"] == "faithful"
                ran = group[f"tracked_{measure}"].notna()
                for sel, fill, words in (
                    (faithful, None, "tracked in MuJoCo, faithful"),
                    (~faithful & ran, "none", "tracked, not faithful"),
                ):
                    if group.loc[sel, f"tracked_{measure}"].notna().any():
                        ax.plot(group.loc[sel, "speed"], group.loc[sel, f"tracked_{measure}"], "D", ms=6, mfc=fill,
                                color=colours.get(gait, "k"), label=f"{gait} {words}")  # fmt: skip
                # a run that failed has no tracked COT: marked on its trajectory's own, so that it is not missed
                failed = group[~ran]
                if len(failed):
                    ax.plot(failed["speed"], failed[f"trajectory_{measure}"], "X", ms=8, mfc="none",
                            color=colours.get(gait, "k"), label=f"{gait} tracked, failed (at the optimum)")  # fmt: skip
        if measure == "cot":
            for gait, marker in (("bound", "k*"), ("pronk", "kP")):
                ax.plot(list(ANCHOR_COT[gait]), list(ANCHOR_COT[gait].values()), marker, ms=9,
                        label=f"anchor's {gait} (its model)")  # fmt: skip
        ax.set_xlabel("speed (m/s)")
        ax.set_ylabel(f"COT ({MEASURE_NAMES[measure]})")
        ax.set_title(
            f"optimised for {MEASURE_NAMES[measure]}" + ("; x: the gait map's controller optimum" if col else "")
        )
        ax.grid(alpha=0.3)
        ax.set_ylim(bottom=0)
    axes[0][0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, metadata={"Software": None})
    plt.close(fig)


def summary(library: pd.DataFrame) -> str:
    own = library[library["plant"] == "realistic"]
    lines = [f"trajectory library: {int(library['accepted'].sum())} of {len(library)} strides accepted"]
    for measure, rows in own.groupby("measure"):
        lines.append(f"  cheapest ({MEASURE_NAMES[measure]}): " + _winners(rows, measure))
    return "\n".join(lines)
