"""The optimiser checked against a dense grid, once, at one speed: every point of the bound's 3-D
(gamma, phi, T) box over the paper's feasible ranges at ``gait_map.check_speed`` in steps of 0.02 (T in
whole control ticks, 0.02 s = 10 ticks), then the optimiser (``pipeline.optimise.search``, the gait map's
settings) in the same box and steps from ``check_seeds`` seeds.  Each seed's number of runs until its best
faithful COT lies within 1 % of the grid's lowest faithful COT is the measure; the optimiser's points are
grid points, so its runs are read back from the grid's run folders.

The box's size sets the stage's time: 19 x 5 x 11 = 1,045 points at 2.5 m/s (the default), 22 x 17 x 11 =
4,114 at 1.5 m/s, 27 x 19 x 11 = 5,643 at 0.5 m/s (about 1.3 s per run on 2 cores).
"""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.optimise.gaitmap import within
from pipeline.optimise.gaits import evaluator, run_points, study_name
from pipeline.optimise.search import Dimension, minimise, open_study, violation
from pipeline.study.design import PAPER_RANGES

STEP = 0.02  # the grid's step of gamma (1), phi (1) and T (s)


def box(study_cfg) -> tuple[Dimension, Dimension, Dimension]:
    """The checked box as the optimiser's space: gamma, phi and T (in control ticks) over the paper's
    feasible ranges at the check's speed."""
    speed, dt = study_cfg.gait_map.check_speed, study_cfg.sim.control_dt
    ranges = PAPER_RANGES[speed]
    (g0, g1), (p0, p1), (t0, t1) = ranges["duty_factor"], ranges["phase_shift"], ranges["stride_duration"]
    ticks = round(STEP / dt)
    return (
        Dimension("duty_factor", g0, g1, STEP),
        Dimension("phase_shift", p0, p1, STEP),
        Dimension("stride_ticks", round(t0 / dt), round(t1 / dt), ticks, integer=True),
    )


def grid_points(space: tuple[Dimension, ...]) -> list[dict]:
    """Every point of ``space``'s grid (each dimension from low to high in its steps), the last fastest."""
    axes = []
    for d in space:
        if d.integer:
            axes.append([int(v) for v in range(int(d.low), int(d.high) + 1, int(d.step))])
        else:
            axes.append([float(v) for v in np.round(np.arange(d.low, d.high + d.step / 2, d.step), 6)])
    return [dict(zip([d.name for d in space], values, strict=True)) for values in itertools.product(*axes)]


@dataclasses.dataclass
class GridCheck:
    grid: pd.DataFrame  # one row per grid point: duty_factor, phase_shift, stride_ticks, status, median_cot
    seeds: pd.DataFrame  # one row per seed: runs to 1 %, its best, the grid's best
    trials: pd.DataFrame  # every seed's trials in order: seed, trial, value (NaN: not faithful)


def grid_check(study_cfg, out: Path) -> GridCheck:
    design = study_cfg.gait_map
    speed, workers = design.check_speed, design.workers
    space = box(study_cfg)
    points = grid_points(space)
    print(f"optimiser check: the {len(points)}-point grid at {speed:g} m/s")
    runs, _ = run_points(study_cfg, speed, "bound", points, out, workers, quiet=False)
    grid = pd.DataFrame(points).assign(status=runs["status"].to_numpy(), median_cot=runs["median_cot"].to_numpy())
    ok = grid[grid["status"] == "faithful"]
    best = float(ok["median_cot"].min())
    start = {
        "duty_factor": study_cfg.gait.duty_factor,
        "phase_shift": study_cfg.gait.phase_shift,
        "stride_ticks": round(study_cfg.gait.stride_duration / study_cfg.sim.control_dt),
    }
    seeds, trials = [], []
    for seed in range(design.check_seeds):
        study = open_study(out / "check.journal", study_name("check_box", study_cfg, speed, seed, space), seed)
        minimise(
            study,
            space,
            evaluator(study_cfg, speed, "bound", out, workers),
            design.check_budget,
            batch=workers,
            starts=[start],
        )
        done = [t for t in study.trials if t.state.name == "COMPLETE"][: design.check_budget]
        values = np.array([t.value if violation(t) <= 0 else np.nan for t in done])
        trials += [{"seed": seed, "trial": k + 1, "value": v} for k, v in enumerate(values)]
        seeds.append(
            {
                "seed": seed,
                "runs_to_1pct": within(best, values),
                "best": float(np.nanmin(values)),
                "grid_best": best,
                "distinct_points": len({tuple(t.params.values()) for t in done}),
            }
        )
        print(f"  seed {seed}: within 1 % of the grid's best after {seeds[-1]['runs_to_1pct']} runs")
    return GridCheck(grid, pd.DataFrame(seeds), pd.DataFrame(trials))


def _at_edges(point, space) -> str:
    """The clause ", on the box's edge in ...": the parameters of ``point`` at a bound of ``space`` ("" if none)."""
    names = {"duty_factor": "gamma", "phase_shift": "phi", "stride_ticks": "T"}
    edges = [
        f"{names[d.name]} (its {'lowest' if abs(point[d.name] - d.low) < 1e-9 else 'highest'} value)"
        for d in space
        if min(abs(point[d.name] - d.low), abs(point[d.name] - d.high)) < 1e-9
    ]
    if not edges:
        return ""
    return f", on the box's edge in {' and '.join(edges)}: the optimum may lie outside the paper's range"


def report(check: GridCheck, study_cfg) -> str:
    design, dt = study_cfg.gait_map, study_cfg.sim.control_dt
    g, s = check.grid, check.seeds
    ok = g[g["status"] == "faithful"]
    low = ok.loc[ok["median_cot"].idxmin()]
    reached = s["runs_to_1pct"].dropna()
    median = float(np.median(s["runs_to_1pct"].fillna(np.inf)))
    per_seed = ", ".join("never" if pd.isna(v) else f"{v:.0f}" for v in s["runs_to_1pct"])
    lines = [
        "# The optimiser against a dense grid",
        "",
        f"The bound at {design.check_speed:g} m/s: gamma, phi and T over the paper's feasible ranges there in "
        f"steps of {STEP} ({len(g)} grid points, {len(ok)} faithful). The grid's lowest faithful median COT: "
        f"{low['median_cot']:.4f} at gamma {low['duty_factor']:.2f}, phi {low['phase_shift']:.2f}, "
        f"T {low['stride_ticks'] * dt:.2f} s{_at_edges(low, box(study_cfg))}.",
        "",
        f"The optimiser (Optuna TPE, the gait map's settings, starting at the default gait) in the same box, "
        f"{design.check_budget} runs per seed at most, {len(s)} seeds: runs until its best faithful COT lies within "
        f"1 % of the grid's best, per seed: {per_seed}; "
        f"median {'never' if not np.isfinite(median) else f'{median:.0f}'} (target: ≤ 120; reached by "
        f"{len(reached)} of {len(s)} seeds).",
        "",
        "| seed | runs to 1 % | its best COT | distinct points tried |",
        "|---|---|---|---|",
    ]
    for _, r in s.iterrows():
        runs = "never" if pd.isna(r["runs_to_1pct"]) else f"{r['runs_to_1pct']:.0f}"
        lines.append(f"| {r['seed']:.0f} | {runs} | {r['best']:.4f} | {r['distinct_points']:.0f} |")
    lines += [
        "",
        "The grid's faithful runs per phase shift (of the gamma x T points at that phi) and the lowest "
        "median COT among them:",
        "",
        "| phi | faithful | lowest COT | at gamma | at T (s) |",
        "|---|---|---|---|---|",
    ]
    for phi, part in g.groupby("phase_shift"):
        good = part[part["status"] == "faithful"]
        if len(good):
            b = good.loc[good["median_cot"].idxmin()]
            lines.append(
                f"| {phi:.2f} | {len(good)}/{len(part)} | {b['median_cot']:.4f} | {b['duty_factor']:.2f} | "
                f"{b['stride_ticks'] * dt:.2f} |"
            )
        else:
            lines.append(f"| {phi:.2f} | 0/{len(part)} | - | - | - |")
    lines.append("")
    return "\n".join(lines)


def figure(check: GridCheck, study_cfg, path: Path) -> None:
    """The grid's COT (faithful points) over (gamma, T) at the grid optimum's phi beside each seed's running
    best against runs, with the 1 % band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dt = study_cfg.sim.control_dt
    low = check.grid[check.grid["status"] == "faithful"].sort_values("median_cot").iloc[0]
    g = check.grid[np.isclose(check.grid["phase_shift"], low["phase_shift"])]
    gammas, ticks = sorted(g["duty_factor"].unique()), sorted(g["stride_ticks"].unique())
    image = np.full((len(ticks), len(gammas)), np.nan)
    for _, r in g[g["status"] == "faithful"].iterrows():
        image[ticks.index(r["stride_ticks"]), gammas.index(r["duty_factor"])] = r["median_cot"]
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.2))
    half = STEP / 2
    extent = (gammas[0] - half, gammas[-1] + half, ticks[0] * dt - half, ticks[-1] * dt + half)
    im = a.imshow(image, origin="lower", aspect="auto", cmap="viridis", extent=extent)
    fig.colorbar(im, ax=a, label="median COT (faithful runs; blank: unfaithful or failed)")
    a.plot(low["duty_factor"], low["stride_ticks"] * dt, "*", color="white", mec="black", ms=13, label="grid's best")
    a.set_xlabel("duty factor $\\gamma$")
    a.set_ylabel("stride duration $T$ (s)")
    a.set_title(
        f"the grid at {study_cfg.gait_map.check_speed:g} m/s: the slice phi = {low['phase_shift']:.2f} of "
        f"the grid's best ({len(g)} of {len(check.grid)} runs)",
        fontsize=9,
    )
    a.legend(fontsize=7, loc="upper right")
    best = float(check.seeds["grid_best"].iloc[0])
    for seed, t in check.trials.groupby("seed"):
        running = np.fmin.accumulate(np.where(np.isfinite(t["value"]), t["value"], np.inf))
        b.step(t["trial"], np.where(np.isfinite(running), running, np.nan), where="post", label=f"seed {seed}")
    b.axhspan(best, best * 1.01, color="grey", alpha=0.3, label="within 1 % of the grid's best")
    b.set_xlabel("runs")
    b.set_ylabel("best faithful COT so far")
    b.set_title("the optimiser's running best", fontsize=9)
    b.legend(fontsize=7)
    b.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
