"""The gait map's report (``pipeline.optimise.gaitmap``): the table of optima, the cheapest gait per speed,
the crossovers, each gait's feasible speeds, the bound's optimum against the best point of the paper's
one-at-a-time sweep and against the trajectory-optimisation anchor; three figures and the metrics.

COT here is paper eq. 3 (|tau qd| summed over the joints, per stride, over m g d) unless said otherwise;
the anchor's is the same measure (absolute mechanical work of an optimised trajectory over M g d,
M = 12.454 kg: ``TRAJECTORY_OPTIMISATION``), so our eq. 3 COT is the one set beside it.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from controller.gait import LEAD_LIMITS  # noqa: E402
from pipeline.analysis.energetics import MEASURES, SHORT  # noqa: E402
from pipeline.optimise.gaitmap import (  # noqa: E402
    PLANES,
    at_edges,
    cheapest,
    crossovers,
    edge_counts,
    feasible_ranges,
    model_verdicts,
    noise_spread,
    one_at_a_time,
    robust,
    runners_up,
    verdict_line,
)
from pipeline.optimise.gaits import search_space  # noqa: E402
from pipeline.report.anchor import ANCHOR_COT, ANCHOR_MASS, TRAJECTORY_OPTIMISATION  # noqa: E402
from pipeline.study.config import PLANTS  # noqa: E402

SYMBOL = {"duty_factor": "γ", "phase_shift": "φ", "lead": "lead", "stride_ticks": "T"}
COLORS = {
    "bound": "tab:red",
    "pronk": "tab:purple",
    "trot": "tab:blue",
    "pace": "tab:green",
    "gallop": "tab:orange",
    "walk": "tab:brown",
}
LABEL = {
    "duty_factor": "duty factor $\\gamma$",
    "phase_shift": "phase shift $\\phi$",
    "stride_ticks": "stride duration $T$ (s)",
    "stride_duration": "stride duration $T$ (s)",
}


def _pruned(row) -> str:
    """ "n, " of an optimum's pruned trials, for a table's "trials (pruned, feasible)" cell."""
    n = row.get("pruned_trials", 0)
    return f"{n:.0f}, " if np.isfinite(n) else "0, "


def anchor_gaits_lines(optima: pd.DataFrame) -> list[str]:
    """Every gait of the map that the anchor also solved, but the two-flight bound (``comparison``): the
    optimum's eq. 3 on ideal torque sources beside the anchor's number at each speed it has."""
    if "cot_ideal" not in optima:
        return []
    rows = []
    for gait, numbers in ANCHOR_COT.items():
        if gait == "bound" or gait not in set(optima["gait"]):
            continue
        for v, anchor in numbers.items():
            o = optima[(optima["gait"] == gait) & np.isclose(optima["speed"], v)]
            if o.empty:  # a speed this map did not search
                continue
            ideal = float(o["cot_ideal"].iloc[0])
            rows.append(f"| {gait} | {v:g} | {_fmt(ideal)} | {anchor:.3f} | {_fmt(ideal / anchor, 2)} |")
    if not rows:
        return []
    return [
        "The anchor's other gaits that this map searched: each optimum's eq. 3 on ideal torque sources against "
        "the same group's optimised trajectory of that gait (pipeline/report/anchor.py).",
        "",
        "| gait | speed | optimum, eq. 3, ideal | anchor (eq. 3) | optimum / anchor |",
        "|---|---|---|---|---|",
        *rows,
    ]


def comparison(optima: pd.DataFrame, sweep: pd.DataFrame) -> pd.DataFrame:
    """At the paper's speeds: the bound's optimum, the sweep's best point, the anchor."""
    best = one_at_a_time(sweep)
    rows = []
    for v, anchor in TRAJECTORY_OPTIMISATION.items():
        o = optima[(optima["gait"] == "bound") & np.isclose(optima["speed"], v)]
        b = best[np.isclose(best["speed"], v)]
        row = {"speed": v, "trajectory_optimisation_cot": anchor}
        if len(o) and np.isfinite(o["cot"].iloc[0]):
            o = o.iloc[0]
            # eq. 3 on the A1's actuator (the sweep's model) and on ideal torque sources (the anchor's)
            row |= {
                "optimum": f"{o['duty_factor']:.2f} / {o['phase_shift']:.2f} / {o['stride_duration']:.3f}",
                "optimum_cot": o.get("cot_realistic", np.nan),
                "optimum_cot_ideal": o.get("cot_ideal", np.nan),
            }
        if len(b):
            b = b.iloc[0]
            row |= {
                "sweep_best": f"{b['duty_factor']:.2f} / {b['phase_shift']:.2f} / {b['stride_duration']:.3f}",
                "sweep_best_cot": b["median_cot"],
            }
        if "optimum_cot" in row and "sweep_best_cot" in row:
            row["optimum_vs_sweep_pct"] = 100 * (row["optimum_cot"] / row["sweep_best_cot"] - 1)
        if "optimum_cot_ideal" in row:
            row["optimum_vs_anchor"] = row["optimum_cot_ideal"] / anchor
        rows.append(row)
    return pd.DataFrame(rows)


def edges(r, design) -> str:
    """The optimum's parameters on the search box's edge (``gaitmap.at_edges``: "T high", ...) as a table
    cell: an optimum there may lie outside the space searched (``past_edges`` shows what lies past it)."""
    point = {d.name: r[d.name] for d in search_space(design, r["gait"])}
    return f" {', '.join(f'{SYMBOL[n]} {side}' for n, side in at_edges(point, r['gait'], design))} |"


VERDICT = {
    "closed": "closed: no faithful run past it",
    "rises": "rises: faithful past it, not cheaper",
    "falls": "falls: cheaper past it, robust",
    "fragile": "cheaper past it, not robust",
    "limit": "the gait's or the faithful test's limit",
}
COUNTED = (
    ("closed", "closed"),
    ("rises", "rise"),
    ("falls", "fall"),
    ("fragile", "cheaper but not robust"),
    ("limit", "at a limit"),
)


def _value(name: str, value, control_dt: float) -> str:
    """``_axis``'s value with the stride's unit."""
    return _axis(name, value, control_dt) + (" s" if name == "stride_ticks" else "")


def past_edges(past: pd.DataFrame, optima: pd.DataFrame, control_dt: float, design) -> list[str]:
    """The report's section on the runs past the search box's edges (``gaitmap.beyond_edges``; ``design``:
    the gait map's)."""
    limits = design.probe_limits
    lines = ["", "## Past the search box's edges", ""]
    if past.empty:
        return lines + ["No robust optimum lies on an edge of its gait's search box."]
    per_edge = past.groupby(["gait", "speed", "parameter"], sort=False)
    counts = edge_counts(past)
    lines += [
        f"Every robust optimum on an edge of its gait's search box (within {100 * design.edge_band:g} % of a "
        f"parameter's range of a bound) was run again past that bound: up to {design.edge_probes} runs, each a further "
        f"{100 * design.edge_step:g} % of the range beyond it (within what the gait can be: a stride of "
        f"{limits['stride_ticks'][0] * control_dt:g}-{limits['stride_ticks'][1] * control_dt:g} s, γ "
        f"{limits['duty_factor'][0]:g}-{limits['duty_factor'][1]:g}, φ "
        f"{limits['phase_shift'][0]:g}-{limits['phase_shift'][1]:g}, a lead of "
        f"{limits['lead'][0]:g}-{limits['lead'][1]:g}), at the trials' start phase, each against the "
        "optimum's own run there (the change in %); where one is faithful and cheaper, the cheapest such run is "
        "re-run with the replicates' start phases (confirmed, 95 %) against the optimum's replicates. Closed: no "
        "run past the edge is faithful, so the feasible region ends at the box. Rises: faithful past it, and no "
        "cheaper by the replicates, so the optimum holds. Falls: cheaper by the replicates, all of them "
        "faithful: the box cut off cheaper timing, and the map's COT there is an upper bound. Not robust: cheaper, "
        "but a replicate is not faithful (by the map's rule no optimum, yet a sign that one may lie past the box).",
        "",
        f"Of {sum(counts.values())} edges: " + ", ".join(f"{counts.get(v, 0)} {label}" for v, label in COUNTED) + ".",
        "",
        "| gait | speed | parameter | optimum | bound | past the bound (status, COT change) | verdict | confirmed |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for (gait, speed, name), t in per_edge:
        o = optima[(optima["gait"] == gait) & np.isclose(optima["speed"], speed)].iloc[0]
        runs = (
            "; ".join(
                f"{_value(name, r['value'], control_dt)} {r['status']}"
                + (f" {r['change_pct']:+.1f} %" if r["status"] == "faithful" else "")
                for _, r in t.iterrows()
                if np.isfinite(r["value"])
            )
            or "none possible"
        )
        conf = "—"
        if "confirmed_mean" in t and t["confirmed_mean"].notna().any():
            c = t[t["confirmed_mean"].notna()].iloc[0]
            conf = (
                f"{_value(name, c['value'], control_dt)}: {_fmt(c['confirmed_mean'])} "
                f"({_fmt(c['confirmed_low'])}-{_fmt(c['confirmed_high'])}), {c['faithful_replicates']:.0f}/"
                f"{c['replicates']:.0f} faithful, against {o['cot']:.3f} ({_fmt(o['cot_low'])}-"
                f"{_fmt(o['cot_high'])})"
            )
        side, bound, verdict = t["side"].iloc[0], t["bound"].iloc[0], VERDICT[t["verdict"].iloc[0]]
        lines.append(
            f"| {gait} | {speed:g} | {SYMBOL[name]} {side} | {_value(name, o[name], control_dt)} | "
            f"{_value(name, bound, control_dt)} | {runs} | {verdict} | {conf} |"
        )
    # where a gait's confirmed point past its box undercuts the map's cheapest gait at that speed
    best = cheapest(optima).set_index("speed")
    changes, hints, lower = [], [], []
    if "confirmed_mean" in past:
        for _, c in past[past["confirmed_mean"].notna()].iterrows():
            w = best.loc[c["speed"]] if c["speed"] in best.index else None
            if w is None or not c["confirmed_mean"] < w["cot"]:
                continue
            share = f"{c['faithful_replicates']:.0f}/{c['replicates']:.0f} faithful"
            text = (
                f"{c['speed']:g} m/s: the {c['gait']} past its {SYMBOL[c['parameter']]} bound "
                f"({c['confirmed_mean']:.3f}, {share})"
            )
            if w["gait"] == c["gait"]:
                lower.append(text + f" under its own optimum {w['cot']:.3f}")
            elif c["faithful_replicates"] == c["replicates"]:
                changes.append(text + f" under the {w['gait']}'s {w['cot']:.3f}")
            else:
                hints.append(text + f" under the {w['gait']}'s {w['cot']:.3f}")
    lines.append("")
    if changes:
        lines.append("Where the cheapest gait may change (a robust point past the box): " + "; ".join(changes) + ".")
    else:
        lines.append("No robust point past an edge undercuts the cheapest gait of its speed.")
    if hints:
        lines.append("Not robust, but cheaper than the speed's cheapest gait: " + "; ".join(hints) + ".")
    if lower:
        lines.append("The cheapest gait itself is cheaper past its box: " + "; ".join(lower) + ".")
    return lines


def step_of(r, swing) -> float:
    """The swing step (m) of an optimum's row ``r`` by the swing law of ``swing`` (``SwingParameters``)."""
    from controller.swing import step_height

    swing_time = (1.0 - float(r["duty_factor"])) * float(r["stride_duration"])
    return float(step_height(swing.step_height, swing.step_speed or 0.0, swing.step_acceleration or 0.0, swing_time))


def _fmt(x, digits=3) -> str:
    return "—" if x is None or (isinstance(x, float) and not np.isfinite(x)) else f"{x:.{digits}f}"


def models_section(optima: pd.DataFrame) -> list[str]:
    """Per speed, the cheapest gait under each measure and plant (``gaitmap.model_verdicts``) and the verdict:
    the same winner under every model, or which choice flips it."""
    verdicts = model_verdicts(optima)
    lines = ["", "## Under every measure and plant", ""]
    if verdicts.empty:
        return lines + ["No optimum was evaluated under the other measures and plants."]
    models = list(dict.fromkeys(zip(verdicts["measure"], verdicts["plant"], strict=True)))
    lines += [
        "Every optimum of this map evaluated under each energy measure, and its replicates run again on the other "
        "plant. Per model: the cheapest robust gait, its replicate mean (95 % interval), the runner-up's, and "
        "whether the two are apart (the cheapest's interval wholly below the runner-up's; else the replicates "
        "do not tell them apart). The timing of each gait is this map's optimum, found for the searched model; "
        "under another model each gait's own optimum may lie elsewhere (the other maps).",
        "",
        "| speed (m/s) | " + " | ".join(f"{SHORT[m]}, {p}" for m, p in models) + " | verdict |",
        "|---|" + "---|" * (len(models) + 1),
    ]
    for v in sorted(verdicts["speed"].unique()):
        cells = []
        for m, p in models:
            r = verdicts[np.isclose(verdicts["speed"], v) & (verdicts["measure"] == m) & (verdicts["plant"] == p)]
            if r.empty:
                cells.append("—")
                continue
            r = r.iloc[0]
            two = (
                f"; {r['runner_up']} {r['runner_up_cot']:.3f} ({_fmt(r['runner_up_low'])}-{_fmt(r['runner_up_high'])})"
                if isinstance(r["runner_up"], str)
                else "; no runner-up"
            )
            apart = "apart" if r["apart"] else "not apart"
            cells.append(f"**{r['gait']}** {r['cot']:.3f} ({_fmt(r['cot_low'])}-{_fmt(r['cot_high'])}){two}; {apart}")
        lines.append(f"| {v:g} | " + " | ".join(cells) + f" | {verdict_line(verdicts, v, SHORT)} |")
    return lines


def selection_section(optima: pd.DataFrame) -> list[str]:
    """How selecting by replicates changed the optima: how often the best single trial was not kept, and how
    far the kept optimum's replicate mean lies above its own single run (the best trial's optimism)."""
    ok = optima[np.isfinite(optima.get("cot", pd.Series(dtype=float)))]
    lines = ["", "## Selection by replicates", ""]
    if ok.empty or "trial_rank" not in ok:
        return lines + ["No optimum was selected by replicates."]
    moved = ok[ok["trial_rank"] > 1]
    above = 100 * (ok["cot"] / ok["winner_trial_cot"] - 1)
    lines.append(
        f"Of {len(ok)} optima, {len(moved)} are not the search's best single trial (another of its best "
        "candidates had the lower replicate mean). The kept optimum's replicate mean lies "
        f"{above.min():+.1f} to {above.max():+.1f} % from its own single run (median {above.median():+.1f} %): "
        "a single run's COT is one draw of the perturbations the replicates sample."
    )
    if "screen_max_dev_pct" in ok and ok["screen_max_dev_pct"].notna().any():
        dev = ok["screen_max_dev_pct"].dropna()
        held = ok["screen_order_holds"].dropna().astype(bool)
        lines += [
            "",
            "Single runs are screens of fewer strides than the replicates record (`gait_map.screen_strides`). "
            "On each confirmed candidate's first replicate, the same run at the trials' start phase on the full "
            f"protocol, the screen's median lay within {dev.max():.2f} % of the full median (median "
            f"{dev.median():.2f} % over {len(dev)} searches' worst candidates), and the screen ordered the "
            f"candidates as their full runs did in {int(held.sum())} of {len(held)} searches.",
        ]
    return lines


def local_section(local: pd.DataFrame, design) -> list[str]:
    """The report's section on every optimum against its neighbours (``gaitmap.local_check``)."""
    lines = ["", "## Local optimality", ""]
    if local.empty:
        return lines + ["No robust optimum to check."]
    per = local.groupby(["gait", "speed"], sort=False)
    verdict = per["verdict"].first()
    reproduces = per["reproduces"].first()
    lines.append(
        f"Every robust optimum simulated afresh at the trials' start phase, and its neighbours (γ, φ, lead ±"
        f"{design.neighbour_step:g}, T ±{100 * design.neighbour_stride:g} %, at least a tick) run there: "
        f"{int(reproduces.sum())} of {len(reproduces)} fresh runs reproduce the recorded run's value exactly; "
        f"{int((verdict == 'holds').sum())} of {len(verdict)} optima hold (no faithful neighbour cheaper by more "
        "than the optimum's replicate half-width)."
    )
    bad = local[(local["verdict"] != "holds")]
    for (g, v), t in bad.groupby(["gait", "speed"], sort=False):
        ok = t[t["status"] == "faithful"]
        low = ok.loc[ok["cot"].idxmin()]
        lines.append(
            f"- {g} at {v:g} m/s: {SYMBOL[low['parameter']]} {low['side']} is {-low['change_pct']:.1f} % cheaper "
            f"(half-width {100 * low['half_width'] / low['reference']:.1f} %)"
        )
    return lines


def noise_section(noise: pd.DataFrame | None) -> list[str]:
    """The report's section on the search's own noise (``gaitmap.search_noise``, ``noise_spread``)."""
    lines = ["", "## The search's own noise", ""]
    if noise is None or noise.empty:
        return lines + ["Not measured in this map (no `gait_map.noise_seeds` at its speeds)."]
    spread = noise_spread(noise)
    lines += [
        "The searches below run again from other seeds with the same starts and budget, each optimum chosen by "
        "its replicates. Spread: the highest replicate mean over the lowest, less 1.",
        "",
        "| gait | speed (m/s) | seeds | robust optima | replicate means | spread |",
        "|---|---|---|---|---|---|",
    ]
    for _, r in spread.iterrows():
        means = f"{_fmt(r['lowest'])}-{_fmt(r['highest'])}" if r["robust"] else "—"
        pct = f"{100 * r['spread']:.1f} %" if np.isfinite(r["spread"]) else "—"
        lines.append(f"| {r['gait']} | {r['speed']:g} | {r['seeds']:.0f} | {r['robust']:.0f} | {means} | {pct} |")
    return lines


def hips_section(hips: pd.DataFrame | None) -> list[str]:
    """The report's section on the hip reference (``gaitmap.hip_check``)."""
    lines = ["", "## The hip reference", ""]
    if hips is None or hips.empty:
        return lines + ["Not checked in this map."]
    per = hips.groupby("speed")["holds"].first()
    lines += [
        "Every gait's MPC tracks eq. 2's hip height, the bound's SLIP-shaped dip. At each speed the two cheapest "
        "gaits' optima were run again, with their replicates, under a level hip reference (eq. 2 without the "
        f"dip): the order holds at {int(per.sum())} of {len(per)} speeds.",
        "",
        "| speed (m/s) | gait | eq. 2 | level (95 %) | order |",
        "|---|---|---|---|---|",
    ]
    for _, r in hips.sort_values(["speed", "rank"]).iterrows():
        level = f"{r['level_cot']:.3f} ({_fmt(r['level_low'])}-{_fmt(r['level_high'])})" + (
            "" if r["level_robust"] else ", not robust"
        )
        order = ("holds" if r["holds"] else "flips") if r["rank"] == 1 else ""
        lines.append(f"| {r['speed']:g} | {r['gait']} | {r['cot']:.3f} | {level} | {order} |")
    return lines


def report(
    optima: pd.DataFrame,
    cut: pd.DataFrame,
    sweep: pd.DataFrame,
    design,
    design_dt: float = 0.002,
    swing=None,
    past: pd.DataFrame | None = None,
    local: pd.DataFrame | None = None,
    noise: pd.DataFrame | None = None,
    hips: pd.DataFrame | None = None,
) -> str:
    """The markdown report (``design_dt``: the control period, s, of the stride ticks; ``swing``: the swing
    legs' parameters, ``controller.swing.SwingParameters``, for each optimum's step height; ``past``: the
    runs past the search box's edges, ``gaitmap.beyond_edges``; ``local``: every optimum against its
    neighbours, ``gaitmap.local_check``; ``noise``: ``gaitmap.search_noise``; ``hips``: ``gaitmap.hip_check``)."""
    plant, measure = design.plant, design.measure
    name = SHORT[measure]
    lines = [f"# The gait map ({name} COT, {plant} plant): the energy-optimal gait and timing per speed", ""]
    clearance = (
        f"every swing of every gait steps {100 * design.clearance:g} cm (`gait_map.clearance`: no gait saves or "
        "pays for its foot clearance)"
        if design.clearance is not None
        else "each swing steps by the controller's own law"
    )
    lines += [
        f"Searched: the {name} COT ({MEASURES[measure]}) on the {plant} plant ({PLANTS[plant]}). "
        f"Each gait's timing optimised at each speed on the reference controller (Optuna TPE, "
        f"{design.trials_per_parameter} trials per timing parameter, seed {design.seed}; failed and unfaithful "
        "runs are constraint violations; each search starts at the gait's default (the bound's: the study's "
        "default gait), the bound's also at the paper's one-at-a-time sweep's best point where the sweep ran "
        f"that speed, and every gait's at its optimum at the previous speed). "
        + (
            f"Trials are pruned while they run (every {design.prune_every} recorded strides, "
            "`pipeline/optimise/prune.py`) once their strides prove that they cannot be faithful or that their "
            f"median COT cannot come among the search's {design.confirm} best; a pruned trial counts as a trial. "
            if design.prune
            else ""
        )
        + f"The search's best {design.confirm} "
        "points by their single runs are re-run with the replicates (each perturbing the start phase, the MPC's "
        "replanning phase, the mass and a sideways push; `pipeline/study/replicates.py`), and the optimum is the "
        "lowest replicate mean among those whose replicates are all faithful: an optimum with an unfaithful "
        f"replicate is not robust and counts for no gait below. Swings: {clearance}. Every run ramps to speed "
        f"on the study's ramp gait, from {design.top_ramp_from:g} m/s up on the bound gamma "
        f"{design.top_ramp_gait.duty_factor:g}, T {design.top_ramp_gait.stride_duration:g} s "
        "(gait_map.top_ramp_gait: the study's reaches the joint speed limit there). Time on this machine "
        f"(2 cores): the searches {optima['search_s'].sum() / 60:.1f} min in all (the time the trials ran, from the "
        "study journal's timestamps: the same when a resumed map reads them back, without the pauses of a map "
        "that was stopped).",
        "",
        f"## Cheapest gait per speed ({name} COT, {plant} plant)",
        "",
        f"| speed (m/s) | gait | γ | φ | lead | T (s) | f (Hz) | swing step (cm) | {name} COT (95 %) | "
        "runner-up (95 %) | apart | at the search space's edge |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    best = cheapest(optima)
    second = runners_up(optima).set_index("speed")
    # each cheapest optimum's swing step, cm (the swing law at its swing time)
    steps = best.apply(lambda r: 100 * step_of(r, swing), axis=1) if swing is not None and len(best) else None
    for i, r in best.iterrows():
        phi = _fmt(r["phase_shift"], 2) if r["gait"] in ("bound", "gallop") else "—"
        lead = _fmt(r["lead"], 2) if r["gait"] in LEAD_LIMITS and "lead" in r else "—"
        step = _fmt(steps[i], 1) if steps is not None else "—"
        two = second.loc[r["speed"]]
        has = isinstance(two["runner_up"], str)  # a gait's name, else no other gait was robust here
        other = (
            f"{two['runner_up']} {two['runner_up_cot']:.3f} ({_fmt(two['runner_up_low'])}-"
            f"{_fmt(two['runner_up_high'])})"
            if has
            else "none"
        )
        apart = ("yes" if two["separated"] else "no") if has else "—"
        lines.append(
            f"| {r['speed']:g} | {r['gait']} | {r['duty_factor']:.2f} | {phi} | {lead} | "
            f"{r['stride_duration']:.3f} | {r['stride_frequency']:.2f} | {step} | "
            f"{r['cot']:.3f} ({_fmt(r['cot_low'])}-{_fmt(r['cot_high'])}) | "
            f"{other} | {apart} |{edges(r, design)}"
        )
    if len(second):
        apart = second[second["separated"]]
        lines += [
            "",
            f"Apart: the cheapest optimum's 95 % interval lies wholly below the runner-up's (the next "
            f"cheapest robust optimum of another gait at that speed). That holds at {len(apart)} of "
            f"{len(second)} speeds"
            + (f" ({', '.join(f'{v:g}' for v in apart.index)} m/s)" if len(apart) else "")
            + "; at the others the replicates do not tell the two gaits apart, and the crossovers below "
            "between such speeds are not resolved.",
        ]
    if swing is not None:
        limits = [f"at most {100 * swing.step_height:g} cm"]
        if swing.step_acceleration is not None:
            limits.append(f"its peak vertical acceleration at most {swing.step_acceleration:g} m/s²")
        if swing.step_speed is not None:
            limits.append(f"its peak vertical speed at most {swing.step_speed:g} m/s")
        low = best[steps < 0.5 * 100 * swing.step_height] if steps is not None else best.iloc[:0]
        note = ""
        if len(low):
            s_low = steps[low.index]
            note = (
                f" The cheapest optima at {', '.join(f'{v:g}' for v in low['speed'])} m/s are short swings "
                f"stepping {s_low.min():.1f}-{s_low.max():.1f} cm, under half the full step, so their COT "
                "holds for that foot clearance (docs/reference_controller.md measures what a higher step "
                "costs at the 0.5 m/s optimum)."
            )
        lines += [
            "",
            "Swing step: the height of each swing's bump at the optimum's swing time (1 - γ) T by the "
            f"swing law (`controller.swing.step_height`: {', '.join(limits)})." + note,
        ]
    none = sorted(set(optima["speed"]) - set(best["speed"]))
    if none:
        lines += ["", f"No gait had a robust optimum at {', '.join(f'{v:g}' for v in none)} m/s."]
    lines += models_section(optima)
    lines += selection_section(optima)
    lines += ["", "## Crossovers", ""]
    cross = crossovers(optima)
    if not cross:
        lines.append("The cheapest gait does not change over the speeds mapped.")
    for c in cross:
        where = (
            f"the COT lines cross near {c['speed']:.2f} m/s"
            if np.isfinite(c["speed"])
            else f"no crossing speed (no robust optimum of {' or '.join(c['missing'])})"
        )
        lines.append(f"- {c['from']} → {c['to']} between {c['between'][0]:g} and {c['between'][1]:g} m/s: {where}")
    lines += ["", "## Feasible speeds per gait (a robust optimum: every replicate faithful)", ""]
    for g, speeds in feasible_ranges(optima).items():
        mapped = sorted(optima.loc[optima["gait"] == g, "speed"])
        gone = [v for v in mapped if v not in speeds]
        lines.append(
            f"- {g}: "
            + (f"{', '.join(f'{v:g}' for v in speeds)} m/s" if speeds else "none")
            + (f" (none at {', '.join(f'{v:g}' for v in gone)})" if gone else "")
        )
    lines += [
        "",
        "## The bound's optimum, the paper's sweep and the trajectory optimisation",
        "",
        "γ / φ / T (s); every COT here eq. 3. The bound's optimum of this map (its replicate means) on the A1's "
        "actuator and on ideal torque sources. The sweep's best is its lowest faithful median COT (one parameter "
        "varied at a time around the default, the A1's actuator, the controller's own swing law). The anchor is "
        "the eq. 3 COT (absolute mechanical work) of the same group's optimised trajectory of the two-flight "
        f"bound on ideal actuators (no controller, no tracking losses; its model {ANCHOR_MASS} kg), so it is "
        "compared with the optimum on ideal torque sources.",
        "",
        "| speed | optimum | eq. 3, A1 actuator | eq. 3, ideal | sweep's best | eq. 3, A1 actuator | optimum vs "
        "sweep | anchor (eq. 3) | optimum (ideal) / anchor |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in comparison(optima, sweep).iterrows():
        lines.append(
            f"| {r['speed']:g} | {r.get('optimum', '—')} | {_fmt(r.get('optimum_cot'))} | "
            f"{_fmt(r.get('optimum_cot_ideal'))} | {r.get('sweep_best', '—')} | "
            f"{_fmt(r.get('sweep_best_cot'))} | {_fmt(r.get('optimum_vs_sweep_pct'), 1)} % | "
            f"{r['trajectory_optimisation_cot']:.2f} | {_fmt(r.get('optimum_vs_anchor'))} |"
        )
    lines += ["", *anchor_gaits_lines(optima)]
    lines += [
        "",
        "## Every optimum",
        "",
        "| gait | speed | γ | φ | lead | T (s) | COT (95 %) | replicates faithful | trials (pruned, feasible) | "
        "runs to 1 % of best | search time (s) | at the search space's edge |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in optima.iterrows():
        if np.isfinite(r.get("cot", np.nan)):
            phi = _fmt(r["phase_shift"], 2) if r["gait"] in ("bound", "gallop") else "—"
            lead = _fmt(r["lead"], 2) if r["gait"] in LEAD_LIMITS and "lead" in r else "—"
            lines.append(
                f"| {r['gait']} | {r['speed']:g} | {r['duty_factor']:.2f} | {phi} | {lead} | "
                f"{r['stride_duration']:.3f} | "
                f"{r['cot']:.3f} ({_fmt(r['cot_low'])}-{_fmt(r['cot_high'])}) | "
                f"{r['faithful_replicates']:.0f}/{r['replicates']:.0f}"
                f"{'' if r['robust'] else ' (not robust)'} | {r['trials']:.0f} ({_pruned(r)}"
                f"{r['feasible_trials']:.0f}) | "
                f"{r['runs_to_1pct']:.0f} | {r['search_s']:.0f} |{edges(r, design)}"
            )
        else:
            lines.append(
                f"| {r['gait']} | {r['speed']:g} | no faithful run | | | | | | {r['trials']:.0f} ({_pruned(r)}0) | | "
                f"{r['search_s']:.0f} | |"
            )
    if len(cut):
        lines += [
            "",
            "## Slices around the bound's optimum",
            "",
            f"{len(cut)} runs on {design.slice_points} x {design.slice_points} grids "
            "(reports/figures/fig_gait_map_slices.png); faithful share per plane:",
            "",
        ]
        for (v, plane), t in cut.groupby(["speed", "plane"], sort=False):
            ok = t[t["status"] == "faithful"]
            where = ""
            if len(ok):
                low = ok.loc[ok["cot"].idxmin()]
                at = ", ".join(f"{SYMBOL[n]} {_axis(n, low[n], design_dt)}" for n in (low["x"], low["y"]))
                where = f", lowest {low['cot']:.3f} at {at}"
                o = optima[(optima["gait"] == "bound") & np.isclose(optima["speed"], v)]["cot"]
                if len(o) and low["cot"] < 0.99 * o.iloc[0]:
                    where += (
                        f": {100 * (1 - low['cot'] / o.iloc[0]):.1f} % below the confirmed optimum (a single "
                        "run, not replicated: within the replicates' spread of a few per cent, or a point the "
                        "search missed)"
                    )
            named = "-".join(SYMBOL[n] for n in plane.split("-"))
            lines.append(f"- {v:g} m/s, {named}: {len(ok)}/{len(t)} faithful{where}")
    if past is not None:
        lines += past_edges(past, optima, design_dt, design)
    if local is not None:
        lines += local_section(local, design)
    lines += noise_section(noise)
    lines += hips_section(hips)
    lines += [
        "",
        "The gallop is a transverse one: the bound with each pair's left foot landing `lead` T after its "
        "right one; the controller plans each of its feet as its own contact group. Not in this map: speeds "
        "between the ones listed. The optimiser against the dense 3-D grid: reports/optimiser_check.md.",
        "",
    ]
    return "\n".join(lines)


def _optima_lines(ax, optima: pd.DataFrame, column: str, plant: str | None) -> None:
    """Each gait's optima against speed on ``ax``: ``column`` with its ``_low``, ``_high`` interval, robust ones
    as lines with error bars, those with an unfaithful replicate (on ``plant``; None: the searched one) as
    open circles."""
    flag = "robust" if plant is None else f"robust_{plant}"
    low, high = (f"{column}_low", f"{column}_high")
    for g in dict.fromkeys(optima["gait"]):
        mine = optima[(optima["gait"] == g) & np.isfinite(optima.get(column, pd.Series(np.nan, optima.index)))]
        t = mine[mine[flag] == True].sort_values("speed")  # noqa: E712 (NaN rows)
        fragile = mine[mine[flag] != True]  # noqa: E712
        if len(fragile):
            ax.plot(fragile["speed"], fragile[column], "o", mfc="none", color=COLORS.get(g), ms=6)
        if t.empty:
            continue
        err = np.vstack([t[column] - t[low], t[high] - t[column]]).clip(0)
        ax.errorbar(t["speed"], t[column], yerr=np.nan_to_num(err), marker="o", ms=5, capsize=3, color=COLORS.get(g),
                    label=f"{g}: optimum")  # fmt: skip


def figure_cot(
    optima: pd.DataFrame, sweep: pd.DataFrame | None, out: Path, design, trajectory: pd.DataFrame | None = None
) -> None:
    """Left: the map's COT (``design``: the gait map's measure and plant) against speed per gait (the confirmed
    optima with their 95 % intervals), and where the map is of eq. 3 on the A1's actuator the sweep's best
    bound (``sweep``: its runs.csv; None: left out).  ``trajectory`` (gait, speed, cot: per map gait the
    trajectory library's optimum under the map's measure and plant, ``pipeline.report.trajopt.map_lines``)
    adds each gait's trajectory optimum as a dashed line.  Right, where the optima were also run on ideal
    torque sources: their eq. 3 there beside the trajectory-optimisation anchor's two-flight bound and pronk
    (eq. 3 on ideal actuators)."""
    other = "cot_ideal" in optima
    fig, axes = plt.subplots(1, 2 if other else 1, figsize=(13.5 if other else 10.5, 4.6), squeeze=False)
    ax = axes[0, 0]
    optima = optima.assign(cot_low=optima.get("cot_low", np.nan), cot_high=optima.get("cot_high", np.nan))
    _optima_lines(ax, optima, "cot", None)
    if trajectory is not None and len(trajectory):
        for g, t in trajectory.groupby("gait", sort=False):
            t = t.sort_values("speed")
            ax.plot(t["speed"], t["cot"], "--", lw=1.3, color=COLORS.get(g), label=f"{g}: trajectory optimum")
    if sweep is not None and design.measure == "cot" and design.plant == "realistic":  # eq. 3, the A1's actuator
        best = one_at_a_time(sweep)
        ax.plot(best["speed"], best["median_cot"], "s", color="black", ms=7,
                label="bound: best of the one-at-a-time sweep")  # fmt: skip
    ax.set_ylabel(f"{SHORT[design.measure]} COT, {design.plant} plant (searched)")
    ax.set_title("Energy-optimal timing of each gait per speed (reference controller, faithful runs)", fontsize=10)
    ax.plot([], [], "o", mfc="none", color="0.3", label="optimum with an unfaithful replicate (not robust)")
    handles, labels = ax.get_legend_handles_labels()
    if other:
        right = axes[0, 1]
        _optima_lines(right, optima, "cot_ideal", "ideal")
        for gait, marker in (("bound", "D"), ("pronk", "P")):
            v, c = zip(*ANCHOR_COT[gait].items(), strict=True)
            (anchor,) = right.plot(v, c, marker, color="grey", ms=7)
            handles, labels = handles + [anchor], labels + [f"{gait}: trajectory optimisation (right)"]
        right.set_ylabel("eq. 3 COT, ideal torque sources")
        right.set_title("The same optima: eq. 3 on ideal torque sources, and the anchor", fontsize=10)
    for a in axes[0]:
        a.set_xlabel("forward speed (m/s)")
        a.set_ylim(bottom=0)
        a.grid(alpha=0.3)
    # one legend for both panels, beside the axes, never on the data
    axes[0, -1].legend(handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def figure_timing(optima: pd.DataFrame, out: Path, bands: pd.DataFrame | None = None) -> None:
    """The optimal gamma, phi (the bound's and the gallop's), the gallop's and the walk's lead, T and
    stride frequency against speed per gait; ``bands`` (``timing_bands``) as bars: the timings whose trials
    cost no more than the optimum's own trial plus its 95 % half-width.  Gaits are set slightly apart in speed so that
    their bars do not hide each other."""
    fig, axes = plt.subplots(1, 5, figsize=(16, 3.6))
    gaits = list(dict.fromkeys(optima["gait"]))
    ok = robust(optima)
    for (col, label), ax in zip(
        (
            ("duty_factor", "duty factor $\\gamma$"),
            ("phase_shift", "phase shift $\\phi$ (bound, gallop)"),
            ("lead", "lead of the left feet (gallop, walk), / T"),
            ("stride_duration", "stride duration $T$ (s)"),
            ("stride_frequency", "stride frequency (Hz)"),
        ),
        axes,
        strict=True,
    ):
        for i, g in enumerate(gaits):
            if col == "phase_shift" and g not in ("bound", "gallop") or col == "lead" and g not in LEAD_LIMITS:
                continue
            t = ok[ok["gait"] == g].sort_values("speed")
            if col not in t or t[col].isna().all():
                continue
            dx = 0.025 * (i - (len(gaits) - 1) / 2)
            band = None if bands is None else bands[(bands["gait"] == g) & (bands["parameter"] == col)]
            if band is not None and len(band):
                band = band.set_index("speed").reindex(t["speed"].to_numpy())
                err = np.vstack([t[col].to_numpy() - band["low"], band["high"] - t[col].to_numpy()]).clip(0)
                ax.errorbar(t["speed"] + dx, t[col], yerr=np.nan_to_num(err), marker="o", ms=4, lw=1, capsize=2,
                            color=COLORS.get(g), label=g)  # fmt: skip
            else:
                ax.plot(t["speed"] + dx, t[col], marker="o", ms=4, color=COLORS.get(g), label=g)
        ax.set_xlabel("speed (m/s)")
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    bars = "; bars: trials within the optimum's 95 % half-width of its own trial" if bands is not None else ""
    fig.suptitle(f"The optimal timing against speed{bars}", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def figure_slices(cut: pd.DataFrame, optima: pd.DataFrame, out: Path, control_dt: float) -> None:
    """Median COT on each plane around the bound's optimum (rows: speeds); x: a failed run, u: unfaithful."""
    speeds = sorted(cut["speed"].unique()) if len(cut) else []
    if not speeds:
        fig, ax = plt.subplots(figsize=(6, 2))
        ax.axis("off")
        ax.text(0.5, 0.5, "no bound optimum to slice around", ha="center", va="center")
        fig.savefig(out, dpi=110)
        plt.close(fig)
        return
    fig, axes = plt.subplots(len(speeds), 3, figsize=(12, 3.3 * len(speeds)), squeeze=False)
    for i, v in enumerate(speeds):
        o = optima[(optima["gait"] == "bound") & np.isclose(optima["speed"], v)].iloc[0]
        for j, (x, y) in enumerate(PLANES):
            ax = axes[i, j]
            t = cut[np.isclose(cut["speed"], v) & (cut["plane"] == f"{x}-{y}")]
            xs, ys = sorted(t["x_value"].unique()), sorted(t["y_value"].unique())
            grid = np.full((len(ys), len(xs)), np.nan)
            for _, r in t.iterrows():
                a, b = xs.index(r["x_value"]), ys.index(r["y_value"])
                if r["status"] == "faithful":
                    grid[b, a] = r["cot"]
                else:
                    ax.text(a, b, "x" if r["status"] == "failed" else "u", ha="center", va="center", fontsize=8)
            im = ax.imshow(grid, origin="lower", cmap="viridis", aspect="auto")
            ax.set_xticks(range(len(xs)), [f"{_axis(x, s, control_dt)}" for s in xs], fontsize=7)
            ax.set_yticks(range(len(ys)), [f"{_axis(y, s, control_dt)}" for s in ys], fontsize=7)
            ax.set_xlabel(LABEL[x], fontsize=8)
            ax.set_ylabel(LABEL[y], fontsize=8)
            center = {
                "duty_factor": o["duty_factor"],
                "phase_shift": o["phase_shift"],
                "stride_ticks": o["stride_ticks"],
            }
            a, b = np.abs(np.array(xs) - center[x]), np.abs(np.array(ys) - center[y])
            if a.min() < 1e-6 and b.min() < 1e-6:  # the optimum's cell (floats: the grid rounds its values)
                ax.plot(a.argmin(), b.argmin(), "*", color="white", ms=12, mec="black")
            ax.set_title(f"{v:g} m/s", fontsize=9)
            fig.colorbar(im, ax=ax, label="median COT", shrink=0.85)
    fig.suptitle("Bound: COT around the optimum (star); u unfaithful, x failed", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def _axis(name: str, value, control_dt: float) -> str:
    return f"{value * control_dt:.3f}" if name == "stride_ticks" else f"{value:.2f}"


def metrics(
    optima: pd.DataFrame,
    sweep: pd.DataFrame,
    past: pd.DataFrame | None = None,
    local: pd.DataFrame | None = None,
    noise: pd.DataFrame | None = None,
    hips: pd.DataFrame | None = None,
) -> dict:
    """The map's headline numbers (reports/gait_map.json; ``past``: the count of each verdict past the
    search box's edges; ``local``: of the local check)."""
    best = cheapest(optima)
    out = {
        "measure": str(optima["measure"].iloc[0]) if "measure" in optima and len(optima) else None,
        "plant": str(optima["plant"].iloc[0]) if "plant" in optima and len(optima) else None,
        "search_min": round(float(optima["search_s"].sum()) / 60, 2),
        # the trials each gait's searches ran (the budget that ran, per gait: the most of any of its speeds)
        "trials_per_search": {g: int(t) for g, t in optima.groupby("gait", sort=False)["trials"].max().items()},
        "pruned_trials": int(optima["pruned_trials"].sum()) if "pruned_trials" in optima else 0,
        "screen_max_dev_pct": (
            round(float(optima["screen_max_dev_pct"].max()), 3)
            if "screen_max_dev_pct" in optima and optima["screen_max_dev_pct"].notna().any()
            else None
        ),
        "cheapest": {
            f"{r['speed']:g}": {
                "gait": r["gait"],
                "cot": round(float(r["cot"]), 4),
                "runner_up": u["runner_up"] if isinstance(u["runner_up"], str) else None,
                "separated": bool(u["separated"]),
            }
            for (_, r), (_, u) in zip(best.iterrows(), runners_up(optima).iterrows(), strict=True)
        },
        "crossovers": [{k: v for k, v in c.items()} for c in crossovers(optima)],
        "feasible_speeds": feasible_ranges(optima),
    }
    if past is not None and not past.empty:
        out["edges"] = edge_counts(past)
    if local is not None and not local.empty:
        per = local.groupby(["gait", "speed"], sort=False)
        out["local"] = {
            "optima": int(per.ngroups),
            "hold": int((per["verdict"].first() == "holds").sum()),
            "reproduce": int(per["reproduces"].first().sum()),
        }
    if noise is not None and not noise.empty:
        spread = noise_spread(noise)["spread"]
        out["search_noise_max_pct"] = round(100 * float(spread.max()), 2) if spread.notna().any() else None
    if hips is not None and not hips.empty:
        per = hips.groupby("speed")["holds"].first()
        out["hip_reference_order_holds"] = f"{int(per.sum())}/{len(per)}"
    verdicts = model_verdicts(optima)
    if not verdicts.empty:
        out["verdicts"] = {f"{v:g}": verdict_line(verdicts, v, SHORT) for v in sorted(verdicts["speed"].unique())}
    comp = comparison(optima, sweep)
    out["bound_vs_sweep_pct"] = {
        f"{r['speed']:g}": round(float(r.get("optimum_vs_sweep_pct", np.nan)), 2) for _, r in comp.iterrows()
    }
    return json.loads(json.dumps(out, default=float).replace("NaN", "null"))
