"""The map's optimiser checked against dense grids: for each gait of ``gait_map.check_gaits`` at each
speed of ``gait_map.check_speeds``, every point of a grid over the gait's search box (``gait_map.boxes``)
with at least ``gait_map.check_points`` points, run on the map's model (its plant, measure, swing
clearance and screened single runs: ``gaits.point_specs``); then the map's optimiser (its space, its
sampler, its pruning) from the gait's default start alone, from ``check_seeds`` seeds, ``check_budget``
trials each.

The measure is the map's own selection, not a best single trial. The grid's best is chosen as the map
chooses an optimum (``gaitmap.confirmed``: its ``gait_map.confirm`` best faithful single runs re-run with the
replicates, the lowest mean of those whose replicates are all faithful). After every ``check_every``
trials, a seed's selection is made the same way from the trials it has so far. The seed's runs to 1 % are
the trials after which its selection's replicate mean first lies within 1 % of the grid's best (above it,
or below: the grid's steps are coarser than the optimiser's).  The map's budget for the gait
(``trials_per_parameter`` per timing parameter) is marked against it.

Given the gait map's table (``reports/gait_map.csv``), each case also sets the map's own optimum beside
the grid's best (``map_against_grid``): the map searches from the previous speed's optimum too and
polishes what it keeps, so its optimum can be closer to the grid's best than a seed started cold.

Each grid axis has ``ceil(check_points ** (1 / d))`` values over its box (d: the gait's timing parameters),
on the search's grid: 10 x 10 x 10 for the bound, 32 x 32 for the trot.  Every run is a run folder under
``out/runs`` and every search a study of ``out/studies.journal``, so an interrupted check resumes.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from pathlib import Path

import numpy as np
import pandas as pd
from optuna.trial import TrialState

from pipeline.optimise.gaitmap import confirmed
from pipeline.optimise.gaits import optimise, run_medians, run_points, search_space
from pipeline.optimise.search import Dimension, violation

#: how close to the grid's best a selection must come (a fraction of it)
TOLERANCE = 0.01


def grid_axes(space: tuple[Dimension, ...], target: int) -> list[list]:
    """Per dimension of ``space``, ``ceil(target ** (1 / d))`` values evenly over [low, high], rounded to
    the dimension's step (whole ticks for the stride), so that the grid has at least ``target`` points when
    no two values land on the same grid value (``grid_points`` checks)."""
    n = math.ceil(target ** (1.0 / len(space)) - 1e-9)
    axes = []
    for d in space:
        raw = np.linspace(d.low, d.high, n)
        if d.integer:
            axes.append([int(v) for v in dict.fromkeys(np.round(raw).astype(int))])
        else:
            step = d.step or 1e-6
            axes.append([round(float(v), 6) for v in dict.fromkeys(np.round(np.round(raw / step) * step, 6))])
    return axes


def grid_points(space: tuple[Dimension, ...], target: int) -> list[dict]:
    """Every point of ``grid_axes`` (the last dimension fastest); at least ``target`` of them, or a
    ValueError naming the box too small for that many on the search's grid."""
    axes = grid_axes(space, target)
    points = [dict(zip([d.name for d in space], values, strict=True)) for values in itertools.product(*axes)]
    if len(points) < target:
        raise ValueError(
            f"gait_map.check_points: {target} points do not fit the box {[(d.name, d.low, d.high) for d in space]} "
            f"on its grid ({len(points)} distinct)"
        )
    return points


def selection(trials: list, k: int, confirm: int) -> list[dict]:
    """The points the map would confirm after the first ``k`` of ``trials`` (finished Optuna trials in
    order): the ``confirm`` best complete, feasible ones by value, best first."""
    ok = [t for t in trials[:k] if t.state == TrialState.COMPLETE and violation(t) <= 0.0]
    ok.sort(key=lambda t: t.value)
    return [dict(t.params) for t in ok[:confirm]]


def runs_to(values: pd.Series, best: float, tolerance: float = TOLERANCE) -> int | None:
    """The first index (trials, ascending) whose value lies within ``tolerance`` of ``best`` (above it or
    below), None if none does."""
    for k, v in values.sort_index().items():
        if np.isfinite(v) and v <= best * (1.0 + tolerance):
            return int(k)
    return None


def map_against_grid(best: pd.DataFrame, optima: pd.DataFrame, measure: str, plant: str) -> pd.DataFrame:
    """Per case of ``best`` with a replicate mean: the gait map's optimum of that gait and speed under
    ``measure`` on ``plant`` (a row of ``optima``, the map's table): its point, replicate mean and
    interval; ``ratio`` its mean over the grid's best's; ``within`` whether it lies within 1 % of it (or
    below); ``apart`` whether its interval lies wholly above the grid's best's.  A case the map has no
    optimum for, or whose optimum had an unfaithful replicate (not ``robust``), has no row."""
    rows = []
    for _, b in best.iterrows():
        if not np.isfinite(b.get("mean", np.nan)):
            continue
        mine = optima[
            (optima["gait"] == b["gait"])
            & np.isclose(optima["speed"].astype(float), float(b["speed"]))
            & (optima["measure"] == measure)
            & (optima["plant"] == plant)
            & (optima["robust"].astype(str).str.lower() == "true")
        ]
        if mine.empty or not np.isfinite(float(mine["cot"].iloc[0])):
            continue
        m = mine.iloc[0]
        point = {c: m[c] for c in ("duty_factor", "phase_shift", "lead", "stride_ticks") if c in m and pd.notna(m[c])}
        rows.append(
            {
                "gait": b["gait"],
                "speed": float(b["speed"]),
                **point,
                "map_mean": float(m["cot"]),
                "map_low": float(m["cot_low"]),
                "map_high": float(m["cot_high"]),
                "grid_mean": float(b["mean"]),
                "grid_low": float(b["low"]),
                "grid_high": float(b["high"]),
                "ratio": float(m["cot"]) / float(b["mean"]),
                "within": bool(float(m["cot"]) <= float(b["mean"]) * (1.0 + TOLERANCE)),
                "apart": bool(float(m["cot_low"]) > float(b["high"])),
            }
        )
    return pd.DataFrame(rows)


@dataclasses.dataclass
class GridCheck:
    grid: pd.DataFrame  # per case and grid point: its timing, status, value (the map's measure, one run)
    best: pd.DataFrame  # per case: the grid's best by the map's selection (its point, replicate mean, interval)
    checkpoints: pd.DataFrame  # per case, seed and checkpoint (trials so far): the selection's point and mean
    seeds: pd.DataFrame  # per case and seed: runs to 1 %, its final selection's mean, the map's budget


def _kept(table: pd.DataFrame) -> pd.Series | None:
    """The kept row of ``confirmed``'s table (its replicates all faithful), None if none is."""
    ok = table[table["all_faithful"]]
    return None if ok.empty else ok.iloc[0]


def check_case(study_cfg, gait: str, speed: float, out: Path, say=print) -> tuple[pd.DataFrame, dict, list, list]:
    """One (gait, speed) of the check: (its grid rows, its best's row, its checkpoint rows, its seed rows)."""
    design = study_cfg.gait_map
    at = study_cfg.gait_map_study(speed)
    space = search_space(design, gait)
    points = grid_points(space, design.check_points)
    say(f"optimiser check: {gait} at {speed:g} m/s, the {len(points)}-point grid")
    runs, strides = run_points(at, speed, gait, points, out, design.workers, quiet=False)
    values = run_medians(runs, strides, design.measure)
    grid = pd.DataFrame(points).assign(gait=gait, speed=speed, status=runs["status"].to_numpy(), value=values)
    faithful = grid[(grid["status"] == "faithful") & np.isfinite(grid["value"])].sort_values("value", kind="stable")
    top = [{d.name: r[d.name] for d in space} for _, r in faithful.head(design.confirm).iterrows()]
    case = {"gait": gait, "speed": speed, "points": len(points), "faithful": len(faithful)}
    if not top:
        return grid, case | {"mean": np.nan}, [], []
    best = _kept(confirmed(at, speed, gait, top, out, design.workers))
    if best is None:
        return grid, case | {"mean": np.nan}, [], []
    case |= {d.name: best[d.name] for d in space} | {
        "mean": float(best["mean"]),
        "low": float(best["low"]),
        "high": float(best["high"]),
        "best_single": float(faithful["value"].iloc[0]),
    }
    budget = design.trials_per_parameter * len(space)
    checkpoints, seeds = [], []
    for seed in range(design.check_seeds):
        say(f"optimiser check: {gait} at {speed:g} m/s, seed {seed}, {design.check_budget} trials")
        study, _, _ = optimise(at, speed, gait, out, design.check_budget, seed, workers=design.workers)
        done = [t for t in study.trials if t.state in (TrialState.COMPLETE, TrialState.PRUNED)]
        done = done[: design.check_budget]
        marks = list(range(design.check_every, len(done) + 1, design.check_every))
        if marks and marks[-1] != len(done) or not marks:
            marks.append(len(done))
        means = {}
        for k in marks:
            chosen = selection(done, k, design.confirm)
            kept = _kept(confirmed(at, speed, gait, chosen, out, design.workers)) if chosen else None
            mean = float(kept["mean"]) if kept is not None else np.nan
            means[k] = mean
            point = {d.name: kept[d.name] for d in space} if kept is not None else {}
            checkpoints.append({"gait": gait, "speed": speed, "seed": seed, "trials": k, **point, "mean": mean})
        reached = runs_to(pd.Series(means), case["mean"])
        seeds.append(
            {
                "gait": gait,
                "speed": speed,
                "seed": seed,
                "runs_to_1pct": reached,
                "final_mean": means[marks[-1]],
                "grid_mean": case["mean"],
                "map_budget": budget,
                "within_map_budget": reached is not None and reached <= budget,
            }
        )
        say(f"  seed {seed}: within 1 % of the grid's best after {reached if reached else 'more than all'} trials")
    return grid, case, checkpoints, seeds


def grid_check(study_cfg, out: Path, say=print) -> GridCheck:
    design = study_cfg.gait_map
    grids, bests, checkpoints, seeds = [], [], [], []
    for gait in design.check_gaits:
        for speed in design.check_speeds:
            g, b, c, s = check_case(study_cfg, gait, speed, out, say)
            grids.append(g)
            bests.append(b)
            checkpoints += c
            seeds += s
    return GridCheck(
        pd.concat(grids, ignore_index=True), pd.DataFrame(bests), pd.DataFrame(checkpoints), pd.DataFrame(seeds)
    )


def _point_text(row, control_dt: float) -> str:
    parts = [f"γ {row['duty_factor']:.2f}"]
    if "phase_shift" in row and pd.notna(row.get("phase_shift")):
        parts.append(f"φ {row['phase_shift']:.2f}")
    if "lead" in row and pd.notna(row.get("lead")):
        parts.append(f"lead {row['lead']:.2f}")
    parts.append(f"T {row['stride_ticks'] * control_dt:.3f} s")
    return ", ".join(parts)


def report(check: GridCheck, study_cfg, against: pd.DataFrame | None = None) -> str:
    """The check's report; with ``against`` (``map_against_grid``) a section on the map's own optima."""
    design, dt = study_cfg.gait_map, study_cfg.sim.control_dt
    lines = [
        "# The optimiser against dense grids",
        "",
        f"Each case: a grid of at least {design.check_points} points over the gait's search box, single runs of "
        f"the map's model ({design.measure} on the {design.plant} plant, screened runs of "
        f"{design.screen_strides or study_cfg.protocol.record_strides} strides), the grid's best chosen as the "
        f"map chooses an optimum (its {design.confirm} best single runs re-run with the replicates, the lowest "
        "mean of those all faithful). Then the map's optimiser from the gait's default start alone, "
        f"{design.check_budget} trials per seed, its selection made the same way every {design.check_every} "
        "trials: the trials until that selection's replicate mean lies within 1 % of the grid's best.",
        "",
        "| gait | speed m/s | grid points (faithful) | grid's best | its replicate mean (95 %) | map's budget "
        "| runs to 1 %, per seed | within the map's budget |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for _, b in check.best.iterrows():
        mine = check.seeds[(check.seeds["gait"] == b["gait"]) & np.isclose(check.seeds["speed"], b["speed"])]
        if not np.isfinite(b.get("mean", np.nan)):
            lines.append(
                f"| {b['gait']} | {b['speed']:g} | {b['points']} ({b['faithful']}) | none robust | — | — | — | — |"
            )
            continue
        per = ", ".join("never" if pd.isna(v) else f"{v:.0f}" for v in mine["runs_to_1pct"])
        budget = int(mine["map_budget"].iloc[0]) if len(mine) else 0
        lines.append(
            f"| {b['gait']} | {b['speed']:g} | {b['points']} ({b['faithful']}) | {_point_text(b, dt)} | "
            f"{b['mean']:.4f} ({b['low']:.4f}-{b['high']:.4f}) | {budget} | {per} | "
            f"{int(mine['within_map_budget'].sum())} of {len(mine)} |"
        )
    lines += [
        "",
        "A seed's runs to 1 % count its trials, pruned ones included (they count towards the map's budget). "
        "Below the grid's best is within too: the optimiser's grid is finer than the check's.",
        "",
    ]
    if against is not None:
        lines += [
            "## The map's own optima against the grids",
            "",
            "The gait map's optimum of each case (reports/gait_map.csv: its search starts at the previous "
            "speed's optimum as well as at the gait's default, and its kept point is polished), its replicate "
            "mean against the grid's best's. Apart: the map's interval lies wholly above the grid's best's.",
            "",
            "| gait | speed m/s | the map's optimum | its replicate mean (95 %) | the grid's best | ratio "
            "| within 1 % | apart |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for _, a in against.iterrows():
            lines.append(
                f"| {a['gait']} | {a['speed']:g} | {_point_text(a, dt)} | {a['map_mean']:.4f} "
                f"({a['map_low']:.4f}-{a['map_high']:.4f}) | {a['grid_mean']:.4f} | {a['ratio']:.3f} | "
                f"{'yes' if a['within'] else 'no'} | {'yes' if a['apart'] else 'no'} |"
            )
        missing = len(check.best) - len(against)
        if missing:
            lines.append("")
            lines.append(f"{missing} case(s) without a robust optimum in the grid or in the map are left out.")
        lines.append("")
    return "\n".join(lines)


def figure(check: GridCheck, study_cfg, path: Path, against: pd.DataFrame | None = None) -> None:
    """Per case: each seed's selection (replicate mean) against trials, the grid's best with its 1 % band,
    the map's budget and, with ``against``, the map's own optimum (its replicate mean)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = list(check.best.itertuples(index=False))
    fig, axes = plt.subplots(1, max(1, len(cases)), figsize=(4.2 * max(1, len(cases)), 3.6), squeeze=False)
    for ax, case in zip(axes[0], cases, strict=False):
        mine = check.checkpoints[
            (check.checkpoints["gait"] == case.gait) & np.isclose(check.checkpoints["speed"], case.speed)
        ]
        for seed, t in mine.groupby("seed"):
            ax.plot(t["trials"], t["mean"], marker="o", ms=3, label=f"seed {seed}")
        if np.isfinite(case.mean):
            ax.axhspan(case.mean, case.mean * (1 + TOLERANCE), color="grey", alpha=0.3, label="grid's best, +1 %")
        if against is not None and len(against):
            mapped = against[(against["gait"] == case.gait) & np.isclose(against["speed"], case.speed)]
            if len(mapped):
                ax.axhline(mapped["map_mean"].iloc[0], color="tab:red", lw=1.2, label="the map's optimum")
        seeds = check.seeds[(check.seeds["gait"] == case.gait) & np.isclose(check.seeds["speed"], case.speed)]
        if len(seeds):
            ax.axvline(int(seeds["map_budget"].iloc[0]), color="black", ls="--", lw=1, label="the map's budget")
        ax.set_title(f"{case.gait} at {case.speed:g} m/s", fontsize=9)
        ax.set_xlabel("trials")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel(f"selection's replicate mean ({study_cfg.gait_map.measure})")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("The map's optimiser against dense grids", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
