"""The library's whole computation: its chains in parallel worker processes, then the smoothing check."""

from __future__ import annotations

import json
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, replace
from pathlib import Path

import pandas as pd

from pipeline.study.sweep import die_with_parent
from pipeline.trajopt.library import (
    TIMING,
    Chain,
    _log,
    chains,
    pick,
    problem_key,
    progress_line,
    read_solve,
    solve_chain,
    write_solve,
)
from pipeline.trajopt.problem import Transcription
from robot.schema import ConfigError


@dataclass
class Library:
    solves: pd.DataFrame  # every solve of every pass
    library: pd.DataFrame  # per (gait, measure, plant, speed) the stride kept
    smoothing: pd.DataFrame
    timing: pd.DataFrame


def _work(chain: Chain, design, out: str, collect: bool = False) -> list[dict]:
    return solve_chain(chain, design, Path(out), log=_log, collect=collect)


def build_library(study, out: Path, collect: bool = False) -> Library:
    """The whole library into ``out``; ``collect``: solve nothing, tabulate what has been solved."""
    design = study.trajopt
    todo = chains(design, study.actuator, study.ideal_plant.actuator, study.protocol.failure.min_height)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    rows: list[dict] = []
    done = failed = 0
    _log(f"[trajopt] {len(todo)} chains ({sum(len(c.speeds) for c in todo)} speeds) on {design.workers} workers")
    if design.workers == 1:
        for chain in todo:
            got = _work(chain, design, str(out), collect)
            rows += got
            done += 1
            failed += any(not r["accepted"] for r in got)
            _log(progress_line(done, failed, len(todo), started))
    else:
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(design.workers, mp_context=context, initializer=die_with_parent) as pool:
            futures = {pool.submit(_work, c, design, str(out), collect): c for c in todo}
            for future in as_completed(futures):
                got = future.result()
                rows += got
                done += 1
                failed += any(not r["accepted"] for r in got)
                _log(progress_line(done, failed, len(todo), started))
    if not rows:
        raise ConfigError(f"{out} holds no solve of this library yet (run the stage without --collect)")
    solves = pd.DataFrame(rows).sort_values(["measure", "plant", "gait", "speed", "pass"]).reset_index(drop=True)
    library = pick(solves)
    smoothing = smoothing_check(study, solves, library, out, collect)
    timing = _timing(solves, out)
    accepted = int(library["accepted"].sum())
    _log(
        f"[trajopt] done in {(time.perf_counter() - started) / 60:.1f} min: {accepted} of {len(library)} strides "
        f"accepted, {len(solves)} solves"
    )
    return Library(solves, library, smoothing, timing)


def smoothing_check(
    study, solves: pd.DataFrame, library: pd.DataFrame, out: Path, collect: bool = False
) -> pd.DataFrame:
    """The kept eq. 3 strides of ``smoothing_gaits`` at ``smoothing_speeds`` solved again from themselves
    with the smoothing multiplied and divided by ``smoothing_factor``: the exact COT of each."""
    design = study.trajopt
    rows = []
    for gait in design.smoothing_gaits:
        for speed in design.smoothing_speeds:
            kept = library[
                (library["gait"] == gait)
                & (library["measure"] == "cot")
                & (library["plant"] == "realistic")
                & (library["speed"] == speed)
                & library["accepted"]
            ]
            if kept.empty:
                continue
            row = kept.iloc[0]
            chain = next(
                c for c in chains(design, study.actuator, study.ideal_plant.actuator, study.protocol.failure.min_height)
                if c.gait == gait and c.measure == "cot" and c.plant == "realistic"
            )  # fmt: skip
            base = replace(chain.base, speed=speed)
            source = read_solve(out / row["folder"], base, Path(row["folder"]).name.rsplit("_", 1)[1], design)
            if source is None:
                continue
            stride, meta = source
            rows.append({"gait": gait, "speed": speed, "smoothing": design.smoothing, **_exact(meta)})
            tr: Transcription | None = None
            for eps in (design.smoothing * design.smoothing_factor, design.smoothing / design.smoothing_factor):
                problem = replace(base, smoothing=eps)
                key = problem_key(problem, "smoothing", row["folder"], design)
                folder = out / "smoothing" / gait / f"v{speed:.2f}_e{eps:g}_{key}"
                found = read_solve(folder, problem, key, design)
                if found is None and collect:
                    continue
                if found is None:
                    if tr is None:
                        tr = Transcription(problem)
                    tr.set_smoothing(eps)
                    tr.warm(stride)
                    solved = tr.solve(max_iter=design.max_iter, tol=design.tol)
                    solved.problem = problem
                    found = (solved, write_solve(solved, folder, key, row["folder"], design))
                    _log(f"  {gait} smoothing {eps:g} W at {speed:.2f} m/s: eq. 3 {found[1]['exact_cot']:.4f}, "
                         f"{solved.iterations} it, {solved.solve_time:.0f} s")  # fmt: skip
                rows.append({"gait": gait, "speed": speed, "smoothing": eps, **_exact(found[1])})
    return pd.DataFrame(rows)


def _exact(meta: dict) -> dict:
    return {
        "accepted": meta["accepted"],
        "objective": meta["objective"],
        "cot": meta["exact_cot"],
        "cot_electrical": meta["exact_cot_electrical"],
        "stride_duration": meta["stride_duration"],
    }


def _timing(solves: pd.DataFrame, out: Path) -> pd.DataFrame:
    rows = []
    for _, r in solves.iterrows():
        path = out / r["folder"] / TIMING
        seconds = json.loads(path.read_text())["solve_time_s"] if path.is_file() else float("nan")
        rows.append(
            {k: r[k] for k in ("gait", "measure", "plant", "speed", "pass", "status", "iterations")}
            | {"solve_time_s": seconds}
        )
    return pd.DataFrame(rows)
