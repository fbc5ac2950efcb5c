"""The gait map: each gait's timing optimised at each speed (``pipeline.optimise.gaits``), its optimum
confirmed with replicates, and 2-D COT slices of the bound around its optimum.

Inputs: the study's configuration, its ``gait_map`` section (``pipeline.study.config.GaitMapDesign``:
speeds, gaits, trials per timing parameter, confirmation, slices).  Outputs (``gait_map``): three tables,

* ``optima``: one row per (gait, speed): the confirmed optimum (its timing, stride frequency, the mean and
  95 % interval of its replicates' median COT (|tau qd|, paper eq. 3) and of the positive-work COT), the
  trials run, how many were feasible, the runs it took to come within 1 % of its best, the wall time;
  no optimum (NaN) when no trial was faithful: the gait is infeasible at that speed on this controller;
* ``trials``: every trial (its point, value, violation) for the convergence record;
* ``slices``: the bound's median COT and verdict on (gamma, phi), (gamma, T) and (phi, T) grids centred on
  its optimum at ``slice_speeds``: the interactions a one-at-a-time sweep cannot show;
* ``edges``: runs past the search box's edges of every robust optimum on one (``beyond_edges``): whether
  the box or the feasible region bounds the optimum.

The bound's search starts at the study's default gait and, where the paper's one-at-a-time sweep ran
that speed, at the sweep's best faithful point; every gait's search also starts at its optimum at the
map's previous speed (continuation in speed).  Every run is a run folder under ``out/runs`` (read back
when complete), every study a journal entry in ``out/studies.journal``: an interrupted map resumes where it
stopped.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from optuna.trial import TrialState

from pipeline.optimise.gaits import MEASURE_COLUMNS, confirm, optimise, run_medians, run_points, search_space
from pipeline.optimise.search import FINISHED, best_feasible, violation

#: the planes (x, y) of the bound's slices around its optimum
PLANES = (("duty_factor", "phase_shift"), ("duty_factor", "stride_ticks"), ("phase_shift", "stride_ticks"))
#: the parameters' names in the progress lines
SYMBOL_TEXT = {"duty_factor": "gamma", "phase_shift": "phi", "lead": "lead", "stride_ticks": "T"}


def one_at_a_time(runs: pd.DataFrame) -> pd.DataFrame:
    """Per speed, the faithful run of the paper's one-at-a-time sweep with the lowest median COT."""
    ok = runs[(runs["status"] == "faithful") & runs["median_cot"].notna()]
    best = ok.loc[ok.groupby("speed")["median_cot"].idxmin()]
    return best[["speed", "duty_factor", "phase_shift", "stride_duration", "median_cot"]].reset_index(drop=True)


def within(best: float, values: np.ndarray, tolerance: float = 0.01) -> int | None:
    """The 1-based count of evaluations after which the running best feasible value first lies within
    ``tolerance`` (relative) of ``best``; None if never (``values``: NaN where infeasible)."""
    running = np.fmin.accumulate(np.where(np.isfinite(values), values, np.inf))
    hit = np.flatnonzero(running <= best * (1.0 + tolerance))
    return int(hit[0]) + 1 if len(hit) else None


def busy_seconds(intervals) -> float:
    """The time (s) covered by the union of the (start, end) ``intervals`` (datetimes or seconds): a search's
    own time from its trials' timestamps, without the pauses of a map that was stopped and resumed (a batch's
    trials run at once and overlap; the time between a stop and the resume is in no trial)."""
    merged: list[list] = []
    for a, b in sorted(intervals):
        if merged and a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    spans = (b - a for a, b in merged)
    return float(sum(d.total_seconds() if hasattr(d, "total_seconds") else d for d in spans))


def confirmed(study_cfg, speed: float, pattern: str, top: list[dict], out: Path, workers: int) -> pd.DataFrame:
    """The ``top`` points re-run with the replicates' start-phase perturbation (``gaits.confirm``), the
    one to keep first: all replicates faithful, then the lowest mean."""
    table = confirm(study_cfg, speed, pattern, top, out, workers=workers)
    table["all_faithful"] = table["faithful_replicates"] == table["replicates"]
    return table.sort_values(["all_faithful", "mean"], ascending=[False, True], kind="stable")


def screen_summary(table: pd.DataFrame) -> dict:
    """The screen against the full runs over a search's confirmed candidates (``confirmed``'s table, with
    ``gaits.screen_check``'s columns): ``screen_max_dev_pct``, the largest |screen - full| / full (%), and
    ``screen_order_holds``, whether the screen orders the candidates as their full runs do (NaN, None with
    fewer than one, two faithful candidates)."""
    ok = table[np.isfinite(table["screen_value"]) & np.isfinite(table["full_value"])]
    dev = 100 * (ok["screen_value"] - ok["full_value"]).abs() / ok["full_value"]
    order = None
    if len(ok) >= 2:
        order = bool(list(ok["screen_value"].rank(method="first")) == list(ok["full_value"].rank(method="first")))
    return {"screen_max_dev_pct": float(dev.max()) if len(ok) else np.nan, "screen_order_holds": order}


def descend(
    start: dict,
    value: float,
    evaluate: Callable[[list[dict]], list[tuple[str, float]]],
    steps_of: Callable[[dict], list[dict]],
    max_steps: int,
) -> tuple[dict, float, int, int]:
    """Greedy descent from ``start`` (its value ``value``): at each step ``evaluate`` (points -> (status, value)
    each) the points ``steps_of`` the current one gives, and move to the cheapest faithful one while it is
    cheaper; at most ``max_steps`` moves.  Returns (the end point, its value, the moves, the points evaluated)."""
    point, best, moves, evaluated = start, value, 0, 0
    while moves < max_steps:
        candidates = steps_of(point)
        if not candidates:
            break
        results = evaluate(candidates)
        evaluated += len(candidates)
        ok = [(v, i) for i, (status, v) in enumerate(results) if status == "faithful" and np.isfinite(v)]
        if not ok:
            break
        v, i = min(ok)
        if not v < best:
            break
        point, best, moves = candidates[i], v, moves + 1
    return point, best, moves, evaluated


def polished(
    at, gait: str, speed: float, win: pd.Series, value: float, out: Path, workers: int
) -> tuple[pd.Series, dict]:
    """``win`` (a row of ``confirmed``, robust, its single run's value ``value``) polished: ``descend`` over its
    neighbours (``neighbours``) on single runs at the trials' start phase, ``gait_map.polish_steps`` moves at
    most; the end point re-run with the replicates and kept when they are all faithful and their mean is lower.
    Returns (the row kept, its polish record: moves, runs, whether the end point was kept)."""
    design = at.gait_map
    start = {d.name: (int(win[d.name]) if d.integer else float(win[d.name])) for d in search_space(design, gait)}

    def evaluate(points: list[dict]) -> list[tuple[str, float]]:
        runs, strides = run_points(at, speed, gait, points, out, workers)
        return list(zip(runs["status"], run_medians(runs, strides, design.measure), strict=True))

    def steps_of(point: dict) -> list[dict]:
        return [p for *_, p in neighbours(point, gait, design, at.sim.control_dt)]

    end, _, moves, runs = descend(start, value, evaluate, steps_of, design.polish_steps)
    record = {"polish_moves": moves, "polish_runs": runs, "polished": False}
    if moves == 0:
        return win, record
    table = confirmed(at, speed, gait, [end], out, workers)
    new = table.iloc[0]
    record["polish_runs"] += int(new["replicates"])
    if bool(new["all_faithful"]) and float(new["mean"]) < float(win["mean"]):
        record["polished"] = True
        return new, record
    return win, record


def model_columns(row, plant: str) -> dict:
    """The columns of one confirmed point (a row of ``gaits.confirm``) on ``plant`` in an optimum's row: per
    measure of ``MEASURE_COLUMNS`` its replicates' mean ``<measure>_<plant>`` with ``_low``, ``_high`` (95 %
    interval of the mean) and ``_plow``, ``_phigh`` (95 % prediction interval of one more replicate), and
    ``faithful_<plant>``, ``replicates_<plant>``, ``robust_<plant>`` (every replicate faithful there)."""
    out = {}
    for m in MEASURE_COLUMNS:
        for part, suffix in (("mean", ""), ("low", "_low"), ("high", "_high"), ("plow", "_plow"), ("phigh", "_phigh")):
            out[f"{m}_{plant}{suffix}"] = float(row[f"{m}_{part}"])
    faithful, replicates = int(row["faithful_replicates"]), int(row["replicates"])
    out |= {f"faithful_{plant}": faithful, f"replicates_{plant}": replicates, f"robust_{plant}": faithful == replicates}
    return out


def other_plant(plant: str) -> str:
    return "ideal" if plant == "realistic" else "realistic"


def optimum_row(
    study_cfg,
    gait: str,
    speed: float,
    out: Path,
    trials: int,
    workers: int,
    known: Sequence[dict] = (),
) -> tuple[dict, list[dict], int]:
    """One (gait, speed) of the map: (its optimum row, its trials' rows, the trials this call ran);
    ``study_cfg``: the study's configuration (the map's at ``speed``: ``StudyConfig.gait_map_study``);
    ``known``: starts after the gait's default (``gaits.optimise``).  The optimum is chosen by its
    replicates among the search's ``gait_map.confirm`` best points (``confirmed``), then evaluated under
    every measure and, with ``gait_map.other_plant``, its replicates run again on the other plant."""
    design = study_cfg.gait_map
    at = study_cfg.gait_map_study(speed)
    study, best, ran = optimise(at, speed, gait, out, trials, design.seed, workers=workers, known=known)
    done = [t for t in study.trials if t.state in FINISHED][:trials]
    complete = [t.state == TrialState.COMPLETE for t in done]
    # a pruned trial has no value: it was stopped as unable to be faithful or to come among the best
    values = np.array([t.value if ok and violation(t) <= 0 else np.nan for t, ok in zip(done, complete, strict=True)])
    trial_rows = [
        {
            "gait": gait,
            "speed": speed,
            "trial": t.number,
            **t.params,
            "value": t.value if ok else np.nan,
            "violation": violation(t) if ok else np.nan,
            "pruned": "" if ok else t.user_attrs.get("pruned", "pruned"),
        }
        for t, ok in zip(done, complete, strict=True)
    ]
    # the search's own time, from the journal's timestamps: the same when a resumed map reads its trials back
    search_s = busy_seconds([(t.datetime_start, t.datetime_complete) for t in done])
    row = {
        "gait": gait,
        "speed": speed,
        "measure": design.measure,
        "plant": design.plant,
        "trials": len(done),
        "pruned_trials": int(len(done) - sum(complete)),
        "feasible_trials": int(np.isfinite(values).sum()),
        "search_s": search_s,
    }
    if best is not None:
        ranked = best_feasible(study, k=design.confirm)
        top = [p for p, _ in ranked]
        table = confirmed(at, speed, gait, top, out, workers)
        win = table.iloc[0]
        screen = screen_summary(table)
        point = {k: win[k] for k in top[0]}
        trial_rank = 1 + next(i for i, p in enumerate(top) if p == point)
        winner_trial = float(dict((tuple(p.items()), v) for p, v in ranked)[tuple(point.items())])
        polish = {"polish_moves": 0, "polish_runs": 0, "polished": False}
        if design.polish_steps and bool(win["all_faithful"]):
            win, polish = polished(at, gait, speed, win, winner_trial, out, workers)
            point = {k: (int(win[k]) if k == "stride_ticks" else float(win[k])) for k in top[0]}
        dt = study_cfg.sim.control_dt
        row |= {
            "duty_factor": float(win["duty_factor"]),
            "phase_shift": float(win["phase_shift"]) if "phase_shift" in win else np.nan,
            "lead": float(win["lead"]) if "lead" in win else np.nan,  # the gallop's and the walk's
            "stride_duration": float(win["stride_duration"]),
            "stride_frequency": 1.0 / float(win["stride_duration"]),
            "stride_ticks": int(round(float(win["stride_duration"]) / dt)),
            "cot": float(win["mean"]),  # the searched measure on the searched plant
            "cot_low": float(win["low"]),
            "cot_high": float(win["high"]),
            "faithful_replicates": int(win["faithful_replicates"]),
            "robust": bool(win["all_faithful"]),  # every replicate faithful: the optimum counts in the map
            "replicates": int(win["replicates"]),
            "best_trial_cot": float(ranked[0][1]),
            # the winner's place among the candidates by their single runs (1: the best trial was kept)
            "trial_rank": trial_rank,
            "winner_trial_cot": winner_trial,
            "runs_to_1pct": within(float(np.nanmin(values)), values),
            **polish,
            **screen,
        }
        row |= model_columns(win, design.plant)
        if design.other_plant:
            there = other_plant(design.plant)
            elsewhere = confirm(study_cfg.gait_map_study(speed, there), speed, gait, [point], out, workers=workers)
            row |= model_columns(elsewhere.iloc[0], there)
    return row, trial_rows, ran


def point_of(row: dict, gait: str, design) -> dict | None:
    """An optimum row's point in ``gait``'s space (``design``: the gait map's; None when the row has no
    optimum)."""
    if not np.isfinite(row.get("cot", np.nan)):
        return None
    return {d.name: int(row[d.name]) if d.integer else round(float(row[d.name]), 6) for d in search_space(design, gait)}


def slice_points(
    center: dict, plane: tuple[str, str], n: int, space, half_width: dict, limits: dict | None = None
) -> list[dict]:
    """An n x n grid in ``plane`` centred on ``center`` (``half_width`` per parameter), clipped to
    ``limits`` (name -> (low, high); the gait's search box where None) and rounded to the space's grid; the
    third parameter stays at the centre's value.  The map clips to its ``probe_limits``, past the box, so that
    an optimum on the box's edge is still bracketed on both sides."""
    bounds = {d.name: d for d in space}
    axes = []
    for name in plane:
        d, h = bounds[name], half_width[name]
        low, high = (d.low, d.high) if limits is None else limits[name]
        values = np.clip(center[name] + np.linspace(-h, h, n), low, high)
        values = np.round(values) if d.integer else np.round(values / d.step) * d.step
        axes.append([int(v) if d.integer else round(float(v), 6) for v in values])
    return [center | {plane[0]: a, plane[1]: b} for a in dict.fromkeys(axes[0]) for b in dict.fromkeys(axes[1])]


def slices(
    study_cfg, optima: pd.DataFrame, out: Path, workers: int, say: Callable[[str], None] = print
) -> pd.DataFrame:
    """The bound's COT on the three planes around its optimum at each of ``gait_map.slice_speeds``; each
    plane's runs show the sweep's progress (done, failed, left, time to go), after a line per plane."""
    design = study_cfg.gait_map
    rows = []
    centers = {}
    for speed in design.slice_speeds:
        opt = optima[(optima["gait"] == "bound") & np.isclose(optima["speed"], speed)]
        if opt.empty or not np.isfinite(opt["cot"].iloc[0]):
            say(f"gait map slices: no bound optimum at {speed:g} m/s, no slices there")
            continue
        o = opt.iloc[0]
        centers[speed] = {
            "duty_factor": float(o["duty_factor"]),
            "phase_shift": float(o["phase_shift"]),
            "stride_ticks": int(o["stride_ticks"]),
        }
    planes = [(speed, plane) for speed in centers for plane in PLANES]
    for k, (speed, plane) in enumerate(planes, 1):
        center = centers[speed]
        points = slice_points(
            center,
            plane,
            design.slice_points,
            search_space(design, "bound"),
            design.slice_half_width,
            design.probe_limits,
        )
        say(f"gait map slices {k}/{len(planes)}: {plane[0]} x {plane[1]} at {speed:g} m/s, {len(points)} runs")
        runs, strides = run_points(study_cfg.gait_map_study(speed), speed, "bound", points, out, workers, quiet=False)
        values = run_medians(runs, strides, design.measure)
        for p, (_, r), value in zip(points, runs.iterrows(), values, strict=True):
            rows.append(
                {
                    "speed": speed,
                    "plane": f"{plane[0]}-{plane[1]}",
                    "x": plane[0],
                    "y": plane[1],
                    "x_value": p[plane[0]],
                    "y_value": p[plane[1]],
                    **p,
                    "status": r["status"],
                    "cot": value,
                }
            )
    table = pd.DataFrame(rows)
    if len(table):
        table["stride_duration"] = table["stride_ticks"] * study_cfg.sim.control_dt
    return table


def at_edges(point: dict, gait: str, design) -> list[tuple[str, str]]:
    """The parameters of ``point`` (of ``gait``'s space in ``design``, the gait map's) on the search box's
    edge, as (name, "low" | "high"): within ``design.edge_band`` of the parameter's range (at least a grid
    step) of a bound.  There the gait's best may lie outside the box."""
    out = []
    for d in search_space(design, gait):
        band = max(design.edge_band * (d.high - d.low), d.step or 0.0) * 1.001
        if point[d.name] <= d.low + band:
            out.append((d.name, "low"))
        elif point[d.name] >= d.high - band:
            out.append((d.name, "high"))
    return out


def is_gait(gait: str, point: dict) -> bool:
    """Whether ``point`` is a gait of ``gait``'s kind (``controller.gait.Gait``'s checks: a walk's duty
    factor above 0.5, a lead in its pattern's range)."""
    from controller.gait import Gait, GaitParameterError

    try:
        Gait(point["duty_factor"], point.get("phase_shift", 0.5), 0.2, gait, point.get("lead", 0.0))
    except (GaitParameterError, ValueError):
        return False
    return True


def edge_probes(point: dict, gait: str, design) -> list[tuple[str, str, list[dict]]]:
    """For each edge ``point`` is on (``at_edges``): (name, side, the points past that bound: ``point`` with
    the parameter ``edge_step``, 2 ``edge_step``, ... of its range beyond the bound, ``edge_probes`` of them
    at most, on the parameter's grid and within ``probe_limits``; none where the bound is the limit; all of
    ``design``, the gait map's)."""
    dims = {d.name: d for d in search_space(design, gait)}
    out = []
    for name, side in at_edges(point, gait, design):
        d, (lo, hi) = dims[name], design.probe_limits[name]
        bound, sign = (d.low, -1.0) if side == "low" else (d.high, 1.0)
        points = []
        for k in range(1, design.edge_probes + 1):
            v = bound + sign * k * design.edge_step * (d.high - d.low)
            v = int(round(v)) if d.integer else round(round(v / d.step) * d.step, 6)
            if not lo <= v <= hi or not is_gait(gait, point | {name: v}):
                break
            points.append(point | {name: v})
        out.append((name, side, points))
    return out


def edge_verdict(reference_cot: float, probes: pd.DataFrame) -> str:
    """What the single runs past an edge show, from ``probes`` (one row per probe, nearest the box first:
    status, cot) against the optimum's own run (``reference_cot``, at the same start phase): "limit" (no probe
    possible), "closed" (no probe faithful: the feasible region ends at the box there), "rises" (faithful past
    the edge, every one dearer: the optimum holds), "lower" (a faithful probe is cheaper: to be confirmed with
    replicates, ``confirmed_verdict``)."""
    if probes.empty:
        return "limit"
    ok = probes[probes["status"] == "faithful"]
    if ok.empty:
        return "closed"
    return "lower" if float(ok["cot"].min()) < reference_cot else "rises"


def confirmed_verdict(optimum_cot: float, mean: float, faithful: int, replicates: int) -> str:
    """The verdict of an edge whose cheapest faithful probe (a "lower" ``edge_verdict``) was re-run with the
    replicates: "falls" (their mean under the optimum's, ``optimum_cot``, every replicate faithful: the box
    cut off a cheaper robust point, and the map's COT there is an upper bound), "fragile" (cheaper, but a
    replicate is not faithful: not an optimum by the map's rule, yet a hint that one may lie past the box),
    "rises" (the replicates' mean is not under the optimum's: the single run's saving was its start phase's)."""
    if not mean < optimum_cot:
        return "rises"
    return "falls" if faithful == replicates else "fragile"


def beyond_edges(
    study_cfg, optima: pd.DataFrame, out: Path, workers: int, say: Callable[[str], None] = print
) -> pd.DataFrame:
    """Runs past the search box's edges (``edge_probes``) of every robust optimum on one, at the trials' start
    phase, against the optimum's own trial run; where a probe is faithful and cheaper, the cheapest such probe
    is re-run with the replicates' start phases (``gaits.confirm``) against the optimum's replicates.  One row
    per probe: gait, speed, parameter, side, bound, value (the parameter's; the stride in ticks), status, cot,
    the optimum's reference_cot and change_pct, the edge's verdict (``edge_verdict``, or after a confirmation
    ``confirmed_verdict``), and for the confirmed probe its replicates' mean, low, high, faithful_replicates;
    a bound with no probe possible is one row with value NaN."""
    jobs = []
    for _, r in robust(optima).iterrows():
        point = point_of(r.to_dict(), r["gait"], study_cfg.gait_map)
        probes = edge_probes(point, r["gait"], study_cfg.gait_map)
        if probes:
            jobs.append((r, point, probes))
    rows = []
    total = sum(len(ps) for _, _, probes in jobs for _, _, ps in probes)
    done, t0 = 0, time.perf_counter()
    for k, (r, point, probes) in enumerate(jobs, 1):
        gait, speed = r["gait"], float(r["speed"])
        edges_text = ", ".join(f"{SYMBOL_TEXT[n]} {side}" for n, side, _ in probes)
        points = [point] + [p for _, _, ps in probes for p in ps]
        # the time to go at this call's time per probe so far (probes read back from their run folders: none)
        left = f", about {(time.perf_counter() - t0) / done * (total - done) / 60:.0f} min left" if done else ""
        say(
            f"gait map edges {k}/{len(jobs)}: {gait} at {speed:g} m/s ({edges_text}), {len(points) - 1} runs "
            f"past the box; {done} of {total} probes done{left}"
        )
        done += len(points) - 1
        at = study_cfg.gait_map_study(speed)
        runs, strides = run_points(at, speed, gait, points, out, workers)
        values = run_medians(runs, strides, study_cfg.gait_map.measure)
        reference = float(values[0])
        i = 1
        for name, side, ps in probes:
            d = next(x for x in search_space(study_cfg.gait_map, gait) if x.name == name)
            bound = d.low if side == "low" else d.high
            part = runs.iloc[i : i + len(ps)]
            table = pd.DataFrame({"status": part["status"].to_numpy(), "cot": values[i : i + len(ps)]})
            i += len(ps)
            verdict = edge_verdict(reference, table)
            base = {
                "gait": gait,
                "speed": speed,
                "parameter": name,
                "side": side,
                "bound": bound,
                "reference_cot": reference,
                "verdict": verdict,
            }
            if not ps:
                rows.append(base | {"value": np.nan, "status": "", "cot": np.nan, "change_pct": np.nan})
                continue
            new = [
                base
                | {
                    "value": p[name],
                    "status": t["status"],
                    "cot": t["cot"],
                    "change_pct": 100.0 * (t["cot"] / reference - 1.0),
                }
                for p, (_, t) in zip(ps, table.iterrows(), strict=True)
            ]
            if verdict == "lower":
                j = int(np.nanargmin([x["cot"] if x["status"] == "faithful" else np.nan for x in new]))
                c = confirm(at, speed, gait, [ps[j]], out, workers=workers).iloc[0]
                verdict = confirmed_verdict(
                    float(r["cot"]), float(c["mean"]), int(c["faithful_replicates"]), int(c["replicates"])
                )
                new[j] |= {
                    "confirmed_mean": float(c["mean"]),
                    "confirmed_low": float(c["low"]),
                    "confirmed_high": float(c["high"]),
                    "faithful_replicates": int(c["faithful_replicates"]),
                    "replicates": int(c["replicates"]),
                }
                for x in new:
                    x["verdict"] = verdict
            rows += new
    return pd.DataFrame(rows)


def edge_counts(past: pd.DataFrame) -> dict[str, int]:
    """How many edges of ``beyond_edges``'s table got each verdict."""
    if past.empty:
        return {}
    verdicts = past.groupby(["gait", "speed", "parameter"], sort=False)["verdict"].first()
    return {k: int(v) for k, v in verdicts.value_counts().items()}


def neighbours(point: dict, gait: str, design, control_dt: float) -> list[tuple[str, str, dict]]:
    """The neighbours of ``point`` in ``gait``'s space (``design``: the gait map's): per timing parameter
    (name, "-" | "+", the point with that parameter ``neighbour_step`` lower or higher, the stride
    ``neighbour_stride`` of itself shorter or longer, at least one control tick), on the parameter's grid,
    within ``probe_limits`` and a gait of its kind; outside the search box too (a neighbour past the box's
    edge is still a neighbour)."""
    out = []
    for d in search_space(design, gait):
        lo, hi = design.probe_limits[d.name]
        for side, sign in (("-", -1), ("+", 1)):
            if d.integer:
                v = int(point[d.name]) + sign * max(1, round(point[d.name] * design.neighbour_stride))
            else:
                v = round(round((point[d.name] + sign * design.neighbour_step) / d.step) * d.step, 6)
            if lo <= v <= hi and is_gait(gait, point | {d.name: v}):
                out.append((d.name, side, point | {d.name: v}))
    return out


def local_verdict(reference: float, half_width: float, table: pd.DataFrame) -> str:
    """Whether an optimum is a local one, from its neighbours' single runs (``table``: status, cot) against
    the optimum's own run at the same start phase (``reference``): "holds" when no faithful neighbour is
    cheaper than it by more than ``half_width`` (its replicates' 95 % half-width: closer than that, the
    replicates cannot tell the two apart), else "cheaper neighbour"."""
    ok = table[table["status"] == "faithful"]
    if ok.empty or not float(ok["cot"].min()) < reference - half_width:
        return "holds"
    return "cheaper neighbour"


def local_check(
    study_cfg, optima: pd.DataFrame, out: Path, workers: int, say: Callable[[str], None] = print
) -> pd.DataFrame:
    """Every robust optimum simulated afresh at the trials' start phase (in a scratch folder, so that nothing
    is read back) against its recorded run, and its neighbours (``neighbours``) run there too.  One row per
    neighbour: gait, speed, parameter, side, value, status, cot (the map's measure), the optimum's recorded
    run ``reference`` and its fresh ``rerun`` (``reproduces``: the two equal, as a deterministic run must
    be), its replicates' ``half_width``, the neighbour's ``change_pct`` against the reference, and the
    optimum's ``verdict`` (``local_verdict``)."""
    import tempfile

    design = study_cfg.gait_map
    rows = []
    jobs = list(robust(optima).iterrows())
    for k, (_, r) in enumerate(jobs, 1):
        gait, speed = r["gait"], float(r["speed"])
        at = study_cfg.gait_map_study(speed)
        point = point_of(r.to_dict(), gait, design)
        near = neighbours(point, gait, design, study_cfg.sim.control_dt)
        say(f"gait map local check {k}/{len(jobs)}: {gait} at {speed:g} m/s, {len(near)} neighbours and a fresh run")
        runs, strides = run_points(at, speed, gait, [point] + [p for *_, p in near], out, workers)
        values = run_medians(runs, strides, design.measure)
        with tempfile.TemporaryDirectory(dir=out, prefix=".rerun-") as scratch:
            again, again_strides = run_points(at, speed, gait, [point], Path(scratch), workers)
            rerun = float(run_medians(again, again_strides, design.measure)[0])
        reference = float(values[0])
        half = (float(r["cot_high"]) - float(r["cot_low"])) / 2.0
        table = pd.DataFrame({"status": runs["status"].to_numpy()[1:], "cot": values[1:]})
        verdict = local_verdict(reference, half, table)
        reproduces = bool(np.isfinite(rerun) and rerun == reference)
        for (name, side, p), (_, t) in zip(near, table.iterrows(), strict=True):
            rows.append(
                {
                    "gait": gait,
                    "speed": speed,
                    "parameter": name,
                    "side": side,
                    "value": p[name],
                    "status": t["status"],
                    "cot": t["cot"],
                    "reference": reference,
                    "rerun": rerun,
                    "reproduces": reproduces,
                    "half_width": half,
                    "change_pct": 100.0 * (t["cot"] / reference - 1.0),
                    "verdict": verdict,
                }
            )
    return pd.DataFrame(rows)


def search_noise(
    study_cfg, optima: pd.DataFrame, starts: dict, out: Path, workers: int, say: Callable[[str], None] = print
) -> pd.DataFrame:
    """The searches of ``gait_map.noise_gaits`` at ``gait_map.noise_speeds`` (those the map has) run again from
    each of ``gait_map.noise_seeds``, with the map's starts (``starts``: (gait, speed) -> the starts after the
    gait's default) and budget, without the other plant.  One row per (gait, speed, seed), the map's own
    seed's from ``optima``: the optimum's point, its replicate mean ``cot`` (95 % ``cot_low``, ``cot_high``),
    ``robust``, the search's best trial and ``trials``."""
    design = study_cfg.gait_map
    jobs = [
        (g, float(v))
        for g in design.noise_gaits
        for v in design.noise_speeds
        if g in design.gaits and any(np.isclose(v, w) for w in design.speeds)
    ]
    keep = ["gait", "speed", "duty_factor", "phase_shift", "lead", "stride_duration", "cot", "cot_low", "cot_high",
            "robust", "best_trial_cot", "trials"]  # fmt: skip
    rows = []
    for k, (gait, speed) in enumerate(jobs, 1):
        mine = optima[(optima["gait"] == gait) & np.isclose(optima["speed"], speed)]
        if len(mine):
            rows.append({c: mine.iloc[0].get(c, np.nan) for c in keep} | {"seed": design.seed})
        budget = design.trials_per_parameter * len(search_space(design, gait))
        for seed in design.noise_seeds:
            say(f"gait map search noise {k}/{len(jobs)}: {gait} at {speed:g} m/s, seed {seed}, {budget} trials")
            again = dataclasses.replace(study_cfg, gait_map=dataclasses.replace(design, seed=seed, other_plant=False))
            row, _, _ = optimum_row(again, gait, speed, out, budget, workers, known=starts.get((gait, speed), ()))
            rows.append({c: row.get(c, np.nan) for c in keep} | {"seed": seed})
    return pd.DataFrame(rows)


def noise_spread(noise: pd.DataFrame) -> pd.DataFrame:
    """Per (gait, speed) of ``search_noise``'s table: the seeds, how many found a robust optimum, and the
    spread of their replicate means (the highest over the lowest, less 1; NaN with fewer than two)."""
    rows = []
    for (g, v), t in noise.groupby(["gait", "speed"], sort=False):
        ok = t[np.isfinite(t["cot"].astype(float)) & (t["robust"] == True)]  # noqa: E712 (NaN rows)
        cots = ok["cot"].astype(float)
        rows.append(
            {
                "gait": g,
                "speed": v,
                "seeds": len(t),
                "robust": len(ok),
                "lowest": float(cots.min()) if len(ok) else np.nan,
                "highest": float(cots.max()) if len(ok) else np.nan,
                "spread": float(cots.max() / cots.min() - 1.0) if len(ok) >= 2 else np.nan,
            }
        )
    return pd.DataFrame(rows)


def level_hip(study_cfg):
    """``study_cfg`` with eq. 2's dip removed from the hip reference (``controller.slip`` a1 = a2 = 0): every
    stance holds the hips at eq. 2's offset, a3 - a4 v."""
    c = study_cfg.controller
    return dataclasses.replace(
        study_cfg, controller=dataclasses.replace(c, slip=dataclasses.replace(c.slip, a1=0.0, a2=0.0))
    )


def hip_check(
    study_cfg, optima: pd.DataFrame, out: Path, workers: int, say: Callable[[str], None] = print
) -> pd.DataFrame:
    """At every speed with two robust gaits: the two cheapest gaits' optima run again, with their replicates,
    under a level hip reference (``level_hip``).  One row per optimum: speed, gait, rank (1: the cheapest
    under eq. 2's reference), ``cot`` (the map's), ``level_cot`` with its interval and faithful replicates,
    and per speed ``holds`` (the cheaper gait under eq. 2 is not the dearer under the level reference, both
    robust there)."""
    design = study_cfg.gait_map
    ok = robust(optima)
    picks = []
    for v, t in ok.groupby("speed"):
        t = t.sort_values("cot")
        if t["gait"].nunique() >= 2:
            picks += [(v, 1, t.iloc[0]), (v, 2, t[t["gait"] != t.iloc[0]["gait"]].iloc[0])]
    rows = []
    for k, (v, rank, r) in enumerate(picks, 1):
        say(f"gait map hip reference {k}/{len(picks)}: {r['gait']} at {v:g} m/s, level hips")
        point = point_of(r.to_dict(), r["gait"], design)
        c = confirm(level_hip(study_cfg.gait_map_study(float(v))), float(v), r["gait"], [point], out, workers).iloc[0]
        rows.append(
            {
                "speed": float(v),
                "gait": r["gait"],
                "rank": rank,
                "cot": float(r["cot"]),
                "level_cot": float(c["mean"]),
                "level_low": float(c["low"]),
                "level_high": float(c["high"]),
                "level_robust": int(c["faithful_replicates"]) == int(c["replicates"]),
            }
        )
    table = pd.DataFrame(rows)
    if len(table):
        holds = {}
        for v, t in table.groupby("speed"):
            first, second = t.sort_values("rank").iloc[0], t.sort_values("rank").iloc[1]
            holds[v] = bool(
                first["level_robust"] and (not second["level_robust"] or first["level_cot"] <= second["level_cot"])
            )
        table["holds"] = table["speed"].map(holds)
    return table


@dataclasses.dataclass
class GaitMap:
    optima: pd.DataFrame
    trials: pd.DataFrame
    slices: pd.DataFrame
    wall_s: float
    edges: pd.DataFrame = dataclasses.field(default_factory=pd.DataFrame)
    local: pd.DataFrame = dataclasses.field(default_factory=pd.DataFrame)
    noise: pd.DataFrame = dataclasses.field(default_factory=pd.DataFrame)
    hips: pd.DataFrame = dataclasses.field(default_factory=pd.DataFrame)


def known_points(sweep: pd.DataFrame | None, control_dt: float) -> dict[float, dict]:
    """Per speed, the one-at-a-time sweep's best faithful point as a point of the bound's space."""
    if sweep is None or sweep.empty:
        return {}
    return {
        float(r["speed"]): {
            "duty_factor": round(float(r["duty_factor"]), 6),
            "phase_shift": round(float(r["phase_shift"]), 6),
            "stride_ticks": int(round(float(r["stride_duration"]) / control_dt)),
        }
        for _, r in one_at_a_time(sweep).iterrows()
    }


def gait_map(study_cfg, out: Path, sweep: pd.DataFrame | None = None, say: Callable[[str], None] = print) -> GaitMap:
    """The whole map (module docstring); ``sweep``: the paper's one-at-a-time runs (runs.csv), whose best
    faithful point at a speed is the bound's second start there."""
    known = known_points(sweep, study_cfg.sim.control_dt)
    design = study_cfg.gait_map
    t0 = time.perf_counter()
    optima, trials = [], []
    jobs = [(g, v) for g in design.gaits for v in design.speeds]
    budgets = [design.trials_per_parameter * len(search_space(design, g)) for g, _ in jobs]
    ran, previous = 0, {}  # the trials this invocation ran; per gait, its optimum at the previous speed
    starts_of = {}  # (gait, speed) -> the starts of its search after the gait's default
    read_back = 0  # the searches this invocation read back from the journal
    for k, (gait, speed) in enumerate(jobs, 1):
        budget = budgets[k - 1]
        say(f"gait map {k}/{len(jobs)}: {gait} at {speed:g} m/s, {budget} trials")
        # the starts after the gait's default: for the bound the paper's sweep's best at this speed, then
        # (continuation in speed) the gait's optimum at the previous speed, where the optimum's basin
        # usually still is; a search from the default alone can settle in another basin (the bound at 0.75 m/s
        # without this start: phase shift 0.7, COT 0.85; with it 0.62, at phase shift 0.37 like its neighbours)
        sweep_best = next((p for v, p in known.items() if np.isclose(v, speed)), None) if gait == "bound" else None
        starts = [p for p in (sweep_best, previous.get(gait)) if p is not None]
        starts_of[(gait, speed)] = starts
        t_job = time.perf_counter()
        row, rows, new = optimum_row(study_cfg, gait, speed, out, budget, design.workers, known=starts)
        ran += new
        optima.append(row)
        trials += rows
        if (p := point_of(row, gait, design)) is not None:
            previous[gait] = p
        # the time to go at this invocation's time per trial run (trials read back from the journal take no
        # time; a gait's budget: its trials).  Which of the searches to come the journal holds is not known
        # before each one's starts are (its previous speed's optimum), so a map that has read searches back
        # gives the estimate as an upper bound: every search to come run afresh
        cot = f"COT {row['cot']:.3f}" if np.isfinite(row.get("cot", np.nan)) else "no faithful run"
        read_back += new == 0
        status = "read back from the journal" if new == 0 else f"{new} trials run"
        if ran and k < len(jobs):
            left = (time.perf_counter() - t0) / ran * sum(budgets[k:]) / 60
            status += (
                f"; at most about {left:.0f} min left, if none of the rest is in the journal"
                if read_back
                else f"; about {left:.0f} min left"
            )
        # this invocation's time, shown, not stored: a map read back takes seconds (the journal's search_s
        # is the searches' own time)
        say(f"  {gait} at {speed:g} m/s: {cot} ({time.perf_counter() - t_job:.0f} s; {status})")
    optima = pd.DataFrame(optima)
    say("gait map: slices around the bound's optimum")
    cut = slices(study_cfg, optima, out, design.workers, say)
    say("gait map: runs past the search box's edges")
    past = beyond_edges(study_cfg, optima, out, design.workers, say)
    say("gait map: every optimum against its neighbours")
    trials = pd.DataFrame(trials)
    local = local_check(study_cfg, optima, out, design.workers, say)
    say("gait map: the search's own noise")
    noise = search_noise(study_cfg, optima, starts_of, out, design.workers, say)
    hips = pd.DataFrame()
    if design.hip_check:
        say("gait map: the two cheapest gaits under a level hip reference")
        hips = hip_check(study_cfg, optima, out, design.workers, say)
    return GaitMap(optima, trials, cut, time.perf_counter() - t0, past, local, noise, hips)


#: the timing parameters of ``timing_bands``: the searched ones and the two derived from the stride's ticks
TIMING = ("duty_factor", "phase_shift", "lead", "stride_duration", "stride_frequency")


def timing_bands(optima: pd.DataFrame, trials: pd.DataFrame, control_dt: float) -> pd.DataFrame:
    """How sharply each robust optimum's timing is determined: per (gait, speed) and timing parameter
    (``TIMING``; T in s, frequency in Hz from the trials' ``stride_ticks`` and ``control_dt`` in s), the
    range over the optimum and its search's complete, feasible trials that cost at most the optimum's own
    trial (``winner_trial_cot``; ``cot`` where it has none) plus its replicates' 95 % half-width: timings the
    map cannot tell from its optimum.  Trials and the optimum's trial are single runs at the same start
    phase, so the two compare like with like.  Columns gait, speed, parameter, value (the optimum's), low,
    high, trials (the trials in the band)."""
    rows = []
    for _, o in robust(optima).iterrows():
        half = 0.5 * (o.get("cot_high", np.nan) - o.get("cot_low", np.nan))
        reference = o.get("winner_trial_cot", np.nan)
        reference = reference if np.isfinite(reference) else o["cot"]
        if not np.isfinite(half) or not np.isfinite(reference):
            continue
        mine = trials[(trials["gait"] == o["gait"]) & np.isclose(trials["speed"], o["speed"])]
        complete = ~mine["pruned"].fillna(False).astype(bool) if "pruned" in mine else True
        near = mine[complete & (mine["violation"] <= 0) & (mine["value"] <= reference + half)]
        for name in TIMING:
            if name == "stride_duration":
                values, value = near["stride_ticks"] * control_dt, o["stride_ticks"] * control_dt
            elif name == "stride_frequency":
                values, value = 1.0 / (near["stride_ticks"] * control_dt), 1.0 / (o["stride_ticks"] * control_dt)
            elif name in near and np.isfinite(o.get(name, np.nan)):
                values, value = near[name].dropna(), o[name]
            else:
                continue  # a parameter the gait does not search (the trot's phase shift, the bound's lead)
            every = np.append(values.to_numpy(dtype=float), float(value))
            rows.append(
                {
                    "gait": o["gait"],
                    "speed": o["speed"],
                    "parameter": name,
                    "value": float(value),
                    "low": float(every.min()),
                    "high": float(every.max()),
                    "trials": len(values),
                }
            )
    return pd.DataFrame(rows, columns=["gait", "speed", "parameter", "value", "low", "high", "trials"])


def robust(optima: pd.DataFrame) -> pd.DataFrame:
    """The optima whose replicates were all faithful (a point that fails when the robot starts bounding a
    little earlier or later is not an optimum of the gait)."""
    if "cot" not in optima or "robust" not in optima:
        return optima.iloc[:0]
    return optima[np.isfinite(optima["cot"]) & (optima["robust"] == True)]  # noqa: E712 (NaN rows)


def cheapest(optima: pd.DataFrame) -> pd.DataFrame:
    """Per speed, the gait with the lowest robust COT (speeds where no gait was: none)."""
    ok = robust(optima)
    return ok.loc[ok.groupby("speed")["cot"].idxmin()].sort_values("speed").reset_index(drop=True)


def runners_up(optima: pd.DataFrame) -> pd.DataFrame:
    """Per speed with a cheapest gait, the next cheapest robust optimum of another gait (``runner_up``,
    ``runner_up_cot``, ``runner_up_low``, ``runner_up_high``; NaN where no other gait was robust) and
    whether the two are ``separated``: the cheapest one's 95 % interval lies wholly below the runner-up's.
    Where they overlap, the replicates do not tell the two gaits apart."""
    ok = robust(optima)
    rows = []
    for _, best in cheapest(optima).iterrows():
        others = ok[np.isclose(ok["speed"], best["speed"]) & (ok["gait"] != best["gait"])].sort_values("cot")
        row = {
            "speed": best["speed"],
            "gait": best["gait"],
            "runner_up": None,
            "runner_up_cot": np.nan,
            "runner_up_low": np.nan,
            "runner_up_high": np.nan,
            "separated": False,
        }
        if len(others):
            o = others.iloc[0]
            row |= {
                "runner_up": o["gait"],
                "runner_up_cot": float(o["cot"]),
                "runner_up_low": float(o["cot_low"]),
                "runner_up_high": float(o["cot_high"]),
                "separated": bool(float(best["cot_high"]) < float(o["cot_low"])),
            }
        rows.append(row)
    return pd.DataFrame(rows)


def crossovers(optima: pd.DataFrame) -> list[dict]:
    """Where the cheapest gait changes between two neighbouring speeds: the speeds, the gaits, and the speed
    at which their COT lines cross (linear between the two speeds; NaN when a gait lacks one of them)."""
    best = cheapest(optima)
    out = []
    for (_, a), (_, b) in zip(best.iloc[:-1].iterrows(), best.iloc[1:].iterrows(), strict=True):
        if a["gait"] == b["gait"]:
            continue

        def cot(gait, speed):
            ok = robust(optima)
            hit = ok[(ok["gait"] == gait) & np.isclose(ok["speed"], speed)]["cot"]
            return float(hit.iloc[0]) if len(hit) else np.nan

        d0 = cot(a["gait"], a["speed"]) - cot(b["gait"], a["speed"])
        d1 = cot(a["gait"], b["speed"]) - cot(b["gait"], b["speed"])
        cross = a["speed"] + (b["speed"] - a["speed"]) * d0 / (d0 - d1) if np.isfinite(d0 + d1) and d0 != d1 else np.nan
        missing = [
            f"{g} at {v:g} m/s"
            for g, v in ((b["gait"], a["speed"]), (a["gait"], b["speed"]))
            if not np.isfinite(cot(g, v))
        ]
        out.append(
            {
                "from": a["gait"],
                "to": b["gait"],
                "between": (float(a["speed"]), float(b["speed"])),
                "speed": float(cross),
                "missing": missing,
            }
        )
    return out


def feasible_ranges(optima: pd.DataFrame) -> dict[str, list[float]]:
    """Per gait, the speeds at which it had a robust optimum."""
    ok = robust(optima)
    return {g: sorted(float(v) for v in ok.loc[ok["gait"] == g, "speed"]) for g in dict.fromkeys(optima["gait"])}


#: the models every optimum is judged under: (measure column, plant), the searched one among them
MODELS = tuple((m, p) for p in ("realistic", "ideal") for m in MEASURE_COLUMNS)


def model_view(optima: pd.DataFrame, measure: str, plant: str) -> pd.DataFrame:
    """``optima`` as judged under ``measure`` on ``plant``: its ``cot``, ``cot_low``, ``cot_high`` and
    ``robust`` columns those of that model (``model_columns``); empty when the map has no such columns (a
    map without ``other_plant``, or rows without an optimum)."""
    key = f"{measure}_{plant}"
    if key not in optima:
        return optima.iloc[:0]
    view = optima.drop(columns=[c for c in ("cot", "cot_low", "cot_high", "robust") if c in optima])
    return view.assign(
        cot=optima[key], cot_low=optima[f"{key}_low"], cot_high=optima[f"{key}_high"], robust=optima[f"robust_{plant}"]
    )


def model_verdicts(optima: pd.DataFrame) -> pd.DataFrame:
    """Per speed and model (``MODELS``) of which the map has columns: the cheapest robust gait, its mean and
    95 % interval, the runner-up's, and whether they are ``apart`` (the cheapest's interval wholly below the
    runner-up's; ``runners_up``'s ``separated``)."""
    rows = []
    for measure, plant in MODELS:
        view = model_view(optima, measure, plant)
        if view.empty:
            continue
        best = cheapest(view).set_index("speed")
        for _, r in runners_up(view).iterrows():
            b = best.loc[r["speed"]]
            rows.append(
                {
                    "speed": float(r["speed"]),
                    "measure": measure,
                    "plant": plant,
                    "gait": r["gait"],
                    "cot": float(b["cot"]),
                    "cot_low": float(b["cot_low"]),
                    "cot_high": float(b["cot_high"]),
                    "runner_up": r["runner_up"],
                    "runner_up_cot": r["runner_up_cot"],
                    "runner_up_low": r["runner_up_low"],
                    "runner_up_high": r["runner_up_high"],
                    "apart": bool(r["separated"]),
                }
            )
    return pd.DataFrame(rows)


def verdict_line(verdicts: pd.DataFrame, speed: float, short: dict[str, str]) -> str:
    """One line for ``speed`` from ``model_verdicts``' rows: the same winner under every model (and under how
    many it is apart from the runner-up), or which models' winners differ (``short``: a measure's name)."""
    here = verdicts[np.isclose(verdicts["speed"], speed)]
    if here.empty:
        return "no gait robust under any model"
    winners = dict.fromkeys(here["gait"])
    apart = int(here["apart"].sum())
    if len(winners) == 1:
        gait = next(iter(winners))
        return f"the {gait} under every model ({len(here)}), apart from the runner-up under {apart}"
    by = [
        f"{', '.join(f'{short[m]} on the {p} plant' for m, p in zip(g['measure'], g['plant'], strict=True))}: {gait}"
        for gait, g in here.groupby("gait", sort=False)
    ]
    return "the winner depends on the model: " + "; ".join(by)
