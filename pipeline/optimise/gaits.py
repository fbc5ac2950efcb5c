"""The gait objective: a point of a gait's timing space is a run of the study's configuration at one speed,
its cost the median COT of its recorded strides, feasible when the run is faithful
(``pipeline.analysis.faithful``); a failed run violates by 2, an unfaithful one by 1.  A search's runs
are pruned while they run (``gait_map.prune``, ``pipeline.optimise.prune``) once their strides prove
that they cannot be faithful or cannot come among its ``gait_map.confirm`` best.  Runs go through the
sweep's worker pool and run folders (``pipeline.study.sweep.run_many``), so a point evaluated before is
read back, not simulated again.

    ./run py -m pipeline.optimise.gaits --speed 1.8                       # the bound's optimum at 1.8 m/s
    ./run py -m pipeline.optimise.gaits --speed 1.0 --gait trot --trials 40 controller.mpc.pitch_weight=50
    ./run py -m pipeline.optimise.gaits --speed 1.8 sweep.launcher=slurm gait_map.workers=32   # on SLURM

On a cluster (``sweep.launcher=slurm``, the settings of ``conf/hydra/launcher/cluster.yaml``) each batch of
``gait_map.workers`` trials is one job array; several such processes, on one machine or several sharing
the file system, may work on one study: they append to the same journal file.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from controller.gait import PATTERNS
from pipeline.optimise.search import FINISHED, Dimension, best_feasible, minimise, open_study


def search_space(design, pattern: str) -> tuple[Dimension, ...]:
    """``pattern``'s timing space: its search box (``gait_map.boxes``) on the grid of ``SEARCH_STEPS`` (the
    stride duration in whole control ticks of 2 ms)."""
    from pipeline.study.config import SEARCH_STEPS

    if pattern not in design.boxes:
        raise ValueError(f"gait_map.boxes has no search box for {pattern!r}")
    dims = []
    for name, (low, high) in design.boxes[pattern].items():
        integer = name == "stride_ticks"
        low, high = (int(round(low)), int(round(high))) if integer else (float(low), float(high))
        dims.append(Dimension(name, low, high, SEARCH_STEPS[name], integer=integer))
    return tuple(dims)


INFEASIBLE_COST = 10.0  # the value told for a run without a COT (its violation decides)


def gait_of(base, pattern: str, point: dict, control_dt: float):
    """The gait (``controller.gait.Gait``) of a point of ``pattern``'s space.  Values are rounded to
    1e-6 as a sweep's grid rounds them (Optuna's stepped floats carry noise, 0.33999999999999997 for 0.34),
    so a point and the same grid value are one run folder."""
    from controller.gait import Gait

    T = round(point["stride_ticks"] * control_dt, 6)
    phase = point.get("phase_shift", base.phase_shift)
    return Gait(round(point["duty_factor"], 6), round(phase, 6), T, pattern, round(point.get("lead", 0.0), 6))


def screened(study_cfg, spec):
    """``spec`` (a ``RunSpec``) as a single run of the map: its protocol recording ``gait_map.screen_strides``
    strides where that is set (the study's ``protocol.record_strides`` where it is None).  The searches,
    polish, slices, edge probes and local checks run single runs, which only rank points; the replicates
    that choose and report an optimum record the study's full protocol."""
    screen = study_cfg.gait_map.screen_strides
    if screen is None or screen == spec.protocol.record_strides:
        return spec
    return dataclasses.replace(spec, protocol=dataclasses.replace(spec.protocol, record_strides=screen))


def recorded_strides(study_cfg) -> int:
    """The strides a single run of the map records (``screened``)."""
    screen = study_cfg.gait_map.screen_strides
    return study_cfg.protocol.record_strides if screen is None else screen


def point_specs(study_cfg, speed: float, pattern: str, points: list[dict], replicates: bool = False) -> list:
    """The ``RunSpec``s of ``points`` of ``pattern``'s space at ``speed``: one ``screened`` single run per
    point, or with ``replicates`` each point's replicates of ``study_cfg.replicates`` on the full protocol,
    point by point (``pipeline.study.replicates.replicate_runs``)."""
    from pipeline.study.replicates import replicate_runs

    base = study_cfg.run_spec()
    specs = []
    for p in points:
        spec = dataclasses.replace(base, speed=speed, gait=gait_of(base.gait, pattern, p, base.sim.control_dt))
        specs += replicate_runs(spec, study_cfg.replicates) if replicates else [screened(study_cfg, spec)]
    return specs


def run_points(
    study_cfg,
    speed: float,
    pattern: str,
    points: list[dict],
    out: Path,
    workers: int,
    replicates: bool = False,
    quiet: bool = True,
    watch=None,
):
    """The runs of ``point_specs`` (``points`` of ``pattern``'s space at ``speed``: screened single runs, or
    with ``replicates`` each point's replicates) through the sweep's pool and run folders: (runs, strides)
    as ``aggregate``; ``quiet=False`` shows the sweep's progress bar (for many points at once); ``watch``: a
    ``pipeline.optimise.prune.PruneRule`` that may end runs early while they record (their rows' status
    "stopped")."""
    from pipeline.study.runs import run_name
    from pipeline.study.sweep import aggregate, run_many

    specs = point_specs(study_cfg, speed, pattern, points, replicates)
    # where the runs go: the sweeps' launcher (``sweep.launcher``: this machine's processes, or a SLURM job
    # array of each batch of trials, ``workers`` of them at a time)
    folders = run_many(
        specs,
        out / "runs",
        workers=workers,
        log="none",
        quiet=quiet,
        energy_settings=study_cfg.energetics,
        launcher=study_cfg.sweep.launcher,
        watch=watch,
    )
    runs, strides = aggregate(out / "runs", folders, study_cfg.faithful)
    # one row per spec, in order: run_many runs a point asked twice (a batch may) once, and names the
    # folder of each run (a run stopped by the watch has its own)
    folder_of = dict(zip(dict.fromkeys(run_name(spec) for spec in specs), folders, strict=True))
    rows = runs.set_index("run").loc[[folder_of[run_name(spec)] for spec in specs]].reset_index()
    if "median_cot" not in rows:  # every run failed: no strides, so no COT column from ``aggregate``
        rows["median_cot"] = np.nan
    return rows, strides


#: the COT measures every optimum is evaluated under (``pipeline.analysis.energetics.MEASURES``' columns)
MEASURE_COLUMNS = ("cot", "cot_positive", "cot_electrical")


def run_medians(runs: pd.DataFrame, strides: pd.DataFrame, measure: str) -> np.ndarray:
    """Per row of ``runs`` (as ``run_points``), the median of ``measure`` (a column of ``MEASURE_COLUMNS``)
    over the run's valid recorded strides; NaN for a run without one.  For "cot" this is ``aggregate``'s
    ``median_cot``."""
    if measure not in MEASURE_COLUMNS:
        raise ValueError(f"measure must be one of {', '.join(MEASURE_COLUMNS)}, got {measure!r}")
    if strides is None or strides.empty or measure not in strides:
        return np.full(len(runs), np.nan)
    kept = strides[strides["valid"].astype(bool)]
    medians = kept.groupby("run")[measure].median()
    return runs["run"].map(medians).to_numpy(dtype=float)


def prune_rule(study_cfg, study=None):
    """The pruning of a search's runs (``pipeline.optimise.prune``, ``gait_map.prune``) as it stands in
    ``study``: the bar is the ``gait_map.confirm``-th best feasible value of its complete trials (None,
    only the infeasibility checks, while it has fewer); None when pruning is off."""
    from pipeline.optimise.prune import PruneRule

    design = study_cfg.gait_map
    if not design.prune:
        return None
    best = best_feasible(study, k=design.confirm) if study is not None else []
    return PruneRule(
        measure=design.measure,
        bar=float(best[-1][1]) if len(best) == design.confirm else None,
        record_strides=recorded_strides(study_cfg),
        every=design.prune_every,
        criteria=study_cfg.faithful,
        energy=study_cfg.energetics,
    )


def evaluator(study_cfg, speed: float, pattern: str, out: Path, workers: int, study=None):
    """The batch objective of ``pattern`` at ``speed`` for ``optimise.search.minimise``: a run's median
    COT under ``gait_map.measure``.  With ``study`` (the search's) and ``gait_map.prune``, each batch's
    runs are watched by ``prune_rule`` as the study stands when it is asked; a stopped run is a pruned
    trial (``Outcome``) whose intermediate values are its running medians."""
    from pipeline.optimise.prune import UNFAITHFUL, running_medians
    from pipeline.optimise.search import Outcome

    measure = study_cfg.gait_map.measure

    def evaluate(points: list[dict]) -> list[Outcome]:
        rule = prune_rule(study_cfg, study) if study is not None else None
        runs, strides = run_points(study_cfg, speed, pattern, points, out, workers, watch=rule)
        values = run_medians(runs, strides, measure)
        results = []
        for (_, r), cot in zip(runs.iterrows(), values, strict=True):
            if r["status"] == "stopped":
                mine = strides[strides["run"] == r["run"]] if len(strides) else pd.DataFrame()
                steps = tuple(running_medians(mine, measure, rule.every).items())
                infeasible = r.get("stop_kind") == UNFAITHFUL
                results.append(Outcome(INFEASIBLE_COST, 1.0 if infeasible else 0.0, True, steps, r["reason"]))
                continue
            value = float(cot) if np.isfinite(cot) else INFEASIBLE_COST
            violation = 0.0 if r["status"] == "faithful" else (2.0 if r["status"] == "failed" else 1.0)
            results.append(Outcome(value, violation))
        return results

    return evaluate


def study_name(kind: str, study_cfg, speed: float, seed: int, space=(), starts=()) -> str:
    """The journal's name of a study: ``kind``, speed and seed, and a hash of all that decides its
    trials' values (the run configuration at that speed with the code that computes a run, the energetics
    and the faithful-run criteria) and its points (``space``: its ``Dimension``s; ``starts``: the points
    it is started at, which steer the sampler), so that a study of other code, another configuration,
    another search space or other starts is never resumed from the journal (its trials would be stale,
    outside the space, or another search's)."""
    import hashlib
    import json

    from pipeline.study.runs import spec_digest
    from robot.schema import plain

    text = spec_digest(study_cfg.run_spec(speed=speed)) + json.dumps(
        plain([dataclasses.asdict(study_cfg.energetics), dataclasses.asdict(study_cfg.faithful)]), sort_keys=True
    )
    if space:
        text += json.dumps([dataclasses.asdict(d) for d in space], sort_keys=True)
    if starts:
        text += json.dumps([plain(p) for p in starts], sort_keys=True)
    if study_cfg.gait_map.screen_strides is not None:  # the trials' runs record this many strides
        text += json.dumps({"screen_strides": study_cfg.gait_map.screen_strides})
    if study_cfg.gait_map.prune:  # pruned trials are told otherwise, and steer the sampler otherwise
        text += json.dumps({"prune_every": study_cfg.gait_map.prune_every, "confirm": study_cfg.gait_map.confirm})
    return f"{kind}_v{speed:g}_seed{seed}_{hashlib.sha256(text.encode()).hexdigest()[:8]}"


def optimise(
    study_cfg,
    speed: float,
    pattern: str,
    out: Path,
    trials: int,
    seed: int,
    workers: int = 2,
    known: Sequence[dict] = (),
):
    """The optimisation of ``pattern`` at ``speed``; returns (the Optuna study, the best feasible
    (point, value) or None, the trials run by this call: 0 when the study is read back from the journal).
    The search starts at the study's gait (the gait check's for the other patterns), then at each of
    ``known`` (points of the space known to be good: the paper's one-at-a-time sweep's best, the gait's
    optimum at the map's previous speed)."""
    space = search_space(study_cfg.gait_map, pattern)
    # the start: the study's gait for the bound, the gait check's (faithful at 1 m/s) for the others
    others = {g.pattern: g for g in study_cfg.gait_check.gaits}
    g, dt = (others.get(pattern, study_cfg.gait) if pattern != "bound" else study_cfg.gait), study_cfg.sim.control_dt
    start = {
        "duty_factor": g.duty_factor,
        "phase_shift": g.phase_shift,
        "lead": g.lead,
        "stride_ticks": round(g.stride_duration / dt),
    }
    starts = [{d.name: start[d.name] for d in space}]
    for p in known:  # each start once, in order
        p = {d.name: p[d.name] for d in space}
        if p not in starts:
            starts.append(p)
    name = study_name(pattern, study_cfg, speed, seed, space, starts)
    study = open_study(out / "studies.journal", name, seed)
    held = len(study.get_trials(deepcopy=False, states=FINISHED))
    t0 = time.perf_counter()

    def progress(done: int, total: int, best: float | None) -> None:
        best_text = f"best feasible COT {best:.3f}" if best is not None else "no feasible run yet"
        print(f"  {name}: {done}/{total} trials, {best_text}, {time.perf_counter() - t0:.0f} s", flush=True)

    minimise(
        study,
        space,
        evaluator(study_cfg, speed, pattern, out, workers, study=study),
        trials,
        batch=workers,
        starts=starts,
        progress=progress,
    )
    best = best_feasible(study)
    ran = max(0, min(trials, len(study.get_trials(deepcopy=False, states=FINISHED))) - held)
    return study, (best[0] if best else None), ran


def confirm(study_cfg, speed: float, pattern: str, points: list[dict], out: Path, workers: int = 2) -> pd.DataFrame:
    """The best points run again with the replicates' perturbations (``pipeline.study.replicates``): per
    point its replicates' count, how many were faithful, and under each of ``MEASURE_COLUMNS`` the faithful
    replicates' mean, its 95 % interval (``<measure>_low``, ``_high``) and the 95 % prediction interval of
    one more replicate (``_plow``, ``_phigh``); ``mean``, ``low``, ``high``: those of ``gait_map.measure``."""
    from pipeline.study.replicates import interval, prediction

    rows = []
    for p in points:
        runs, strides = run_points(study_cfg, speed, pattern, [p], out, workers, replicates=True)
        faithful = (runs["status"] == "faithful").to_numpy()
        T = gait_of(study_cfg.gait, pattern, p, study_cfg.sim.control_dt).stride_duration
        row = {**p, "stride_duration": T, "faithful_replicates": int(faithful.sum()), "replicates": len(runs)}
        for measure in MEASURE_COLUMNS:
            values = run_medians(runs, strides, measure)[faithful]
            mean, low, high = interval(values)
            plow, phigh = prediction(values)
            row |= {
                f"{measure}_mean": mean,
                f"{measure}_low": low,
                f"{measure}_high": high,
                f"{measure}_plow": plow,
                f"{measure}_phigh": phigh,
            }
        m = study_cfg.gait_map.measure
        row |= {"mean": row[f"{m}_mean"], "low": row[f"{m}_low"], "high": row[f"{m}_high"]}
        row |= screen_check(study_cfg, runs.iloc[0], strides)
        rows.append(row)
    return pd.DataFrame(rows)


def screen_check(study_cfg, run: pd.Series, strides: pd.DataFrame) -> dict:
    """The screen against the full run, on a point's first replicate (``run``: its row; the point's
    unperturbed run on the full protocol, at the trials' start phase): ``screen_value``, the median of
    ``gait_map.measure`` over its valid strides among the first ``recorded_strides`` (what the point's
    single run measured: a run is causal, so its first strides are the shorter run's), and ``full_value``,
    over all of them (NaN where the run is not faithful, and where single runs are not screened)."""
    nan = {"screen_value": np.nan, "full_value": np.nan}
    if study_cfg.gait_map.screen_strides is None:
        return nan
    if run["status"] != "faithful" or strides is None or strides.empty:
        return nan
    mine = strides[strides["run"] == run["run"]].sort_values("stride")
    valid = mine[mine["valid"].astype(bool)]
    first = mine.head(recorded_strides(study_cfg))
    first = first[first["valid"].astype(bool)]
    m = study_cfg.gait_map.measure
    if valid.empty or first.empty:
        return nan
    return {"screen_value": float(first[m].median()), "full_value": float(valid[m].median())}


def _count(low: int):
    """An argparse type: a whole number of at least ``low``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be at least {low}, got {value}")
        return value

    return parse


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(
        description="The energy-optimal timing of a gait at a speed: Optuna over the gait's search box "
        "(gait_map.boxes), eq. 3 on the study's plant, faithful runs only; the best points re-run with the "
        "replicates; the optimum printed and written to OUT/optimum_<gait>_v<speed>.csv.",
        epilog="example: gait-optimise --speed 1.0 --gait trot --trials 12 'gait_map.boxes.trot.duty_factor=[0.3,0.6]'",
    )
    parser.add_argument("--speed", type=float, required=True, help="m/s")
    parser.add_argument("--gait", choices=tuple(PATTERNS), default="bound")
    parser.add_argument(
        "--trials", type=_count(1), default=40, help="trials of this call (a study resumes from its journal)"
    )
    parser.add_argument("--seed", type=_count(0), default=0, help="the sampler's seed")
    parser.add_argument("--out", default="data/sim/optimise", help="the journal, run folders and optimum table")
    parser.add_argument("--confirm", type=_count(1), default=3, help="best points re-run with replicates")
    parser.add_argument("overrides", nargs="*", help="configuration overrides (Hydra syntax, as gait-run)")
    args = parser.parse_args(argv)
    from pipeline.study import MachineError
    from pipeline.study.config import ConfigError, study_from_config
    from pipeline.study.params import composed
    from pipeline.study.sweep import check_launcher

    try:
        # the map's configuration at this speed (its ramp gait at the top speeds), so that this command
        # finds what the map would
        study_cfg = study_from_config(composed([f"speed={args.speed}", *args.overrides])).gait_map_study(args.speed)
        study_cfg.run_spec()
        check_launcher(study_cfg.sweep.launcher)
    except ConfigError as err:
        print(f"configuration error: {err}", file=sys.stderr)
        sys.exit(2)
    out = Path(args.out)
    print(
        f"optimising the {args.gait}'s timing at {args.speed} m/s: {args.trials} trials (TPE, seed {args.seed}),"
        f" study in {out / 'studies.journal'}"
    )
    ramp = study_cfg.protocol.ramp_gait
    print(
        f"ramp to speed on the bound gamma {ramp.duty_factor:g}, T {ramp.stride_duration:g} s"
        + (
            f" (gait_map.top_ramp_gait, from {study_cfg.gait_map.top_ramp_from:g} m/s)"
            if study_cfg.gait_map.ramps_on_top_gait(args.speed)
            else ""
        )
    )
    workers = study_cfg.gait_map.workers
    try:
        study, best, _ = optimise(study_cfg, args.speed, args.gait, out, args.trials, args.seed, workers=workers)
    except MachineError as err:
        print(f"machine error: {err}", file=sys.stderr)
        sys.exit(3)
    except OSError as err:  # the journal or the run folders cannot be written
        from pipeline.stages import os_error

        print(f"machine error: {os_error(err)}", file=sys.stderr)
        sys.exit(3)
    except KeyboardInterrupt as err:  # trials under way stay in the journal, asked again on resuming
        print(
            f"{err or 'interrupted'}; the same command resumes the study from {out / 'studies.journal'}",
            file=sys.stderr,
        )
        sys.exit(130)
    if best is None:
        print("no faithful run found")
        return
    top = [p for p, _ in best_feasible(study, k=args.confirm)]
    table = confirm(study_cfg, args.speed, args.gait, top, out, workers=workers)
    print(table.round(4).to_string(index=False))
    win = table.loc[table["mean"].idxmin()]
    saved = out / f"optimum_{args.gait}_v{args.speed:g}.csv"
    table.assign(gait=args.gait, speed=args.speed, optimum=table.index == table["mean"].idxmin()).to_csv(
        saved, index=False
    )
    print(f"written: {saved} (the confirmed points, the optimum marked)")
    print(
        f"optimum of the {args.gait} at {args.speed} m/s: "
        + ", ".join(f"{k} {win[k]:.3g}" for k in top[0])
        + f" (T {win['stride_duration']:.3f} s): COT {win['mean']:.3f} (95 % {win['low']:.3f}-{win['high']:.3f})"
    )


if __name__ == "__main__":
    main()
