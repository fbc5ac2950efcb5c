"""Sweeps: many configurations, each a run folder (pipeline/runs.py), resumable and aggregated.

The core is ``run_many``: a list of (name, RunSpec) run in worker processes; a run whose folder is
complete is skipped (an interrupted sweep resumes without recomputing); a run that raises is recorded
as failed with the exception as its reason; progress (done, failed, left, time to go) is printed as
runs finish.  ``aggregate`` joins the runs' summaries and strides into one table per sweep.
"""

from __future__ import annotations

import os
import time
import traceback
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict
from pathlib import Path

import pandas as pd

from pipeline.energetics import EnergySettings
from pipeline.runs import energy_of, is_complete, read_energy, read_meta, read_strides, run_name, write_run
from pipeline.simulate import RunResult, RunSpec, _plain, simulate


def _run_one(name: str, spec: RunSpec, out_dir: str, log: str, energy_settings) -> tuple[str, str, str]:
    try:
        result = simulate(spec)
        energy = energy_of(result, energy_settings)
    except Exception as err:  # a crash of the simulation code is a failed run, not a failed sweep
        result = RunResult(
            log=pd.DataFrame(),
            meta={
                "status": "failed",
                "reason": f"exception: {err!r}",
                "traceback": traceback.format_exc(),
                "spec": _plain(asdict(spec)),
            },
            strides=pd.DataFrame(),
        )
        energy = None
    write_run(result, out_dir, name, log="none" if result.log.empty else log, energy=energy)
    return name, result.meta["status"], result.meta.get("reason", "")


def run_many(
    specs: Iterable[RunSpec],
    out_dir: str | Path,
    workers: int = 2,
    log: str | Callable[[RunSpec], str] = "record",
    quiet: bool = False,
    energy_settings: EnergySettings | None = None,
) -> list[str]:
    """Run every spec not already complete under ``out_dir``; returns the run names in input order.
    ``log``: what of the per-tick log to keep (pipeline.runs.LOG_CHOICES), or a function of the spec."""
    energy_settings = energy_settings or EnergySettings()
    out_dir = Path(out_dir)
    named = {}
    for spec in specs:
        named.setdefault(run_name(spec), spec)
    names = list(named)
    todo = [n for n in names if not is_complete(out_dir / n)]
    total, skipped = len(names), len(names) - len(todo)
    if not quiet:
        print(
            f"sweep: {total} runs, {skipped} already done, {len(todo)} to run on {workers} workers",
            flush=True,
        )
    t0 = time.perf_counter()
    done = failed = 0
    if todo:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = [
                pool.submit(
                    _run_one, n, named[n], str(out_dir), log(named[n]) if callable(log) else log, energy_settings
                )
                for n in todo
            ]
            for fut in as_completed(futures):
                name, status, reason = fut.result()
                done += 1
                failed += status != "ok"
                elapsed = time.perf_counter() - t0
                eta = elapsed / done * (len(todo) - done)
                if not quiet:
                    tail = f"  [{reason[:70]}]" if status != "ok" else ""
                    print(
                        f"  {done}/{len(todo)} done, {failed} failed, {len(todo) - done} left, "
                        f"~{eta:.0f} s to go: {name} {status}{tail}",
                        flush=True,
                    )
    return names


def aggregate(out_dir: str | Path, names: Iterable[str]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(one row per run, one row per recorded stride) for the runs ``names`` under ``out_dir``."""
    out_dir = Path(out_dir)
    runs, strides = [], []
    for name in names:
        meta = read_meta(out_dir / name)
        spec = meta.get("spec", {})
        gait = spec.get("gait", {})
        row = {
            "run": name,
            "path": os.path.relpath(out_dir / name),  # from the working directory
            "speed": spec.get("speed"),
            "duty_factor": gait.get("duty_factor"),
            "phase_shift": gait.get("phase_shift"),
            "stride_duration": gait.get("stride_duration"),
            "status": meta.get("status"),
            "reason": meta.get("reason", ""),
        }
        for key in (
            "recorded_strides",
            "mean_speed",
            "height_mean_m",
            "height_pp_m",
            "pitch_mean_rad",
            "pitch_pp_rad",
        ):
            row[key] = meta.get(key)
        runs.append(row)
        s = read_strides(out_dir / name)
        e = read_energy(out_dir / name)
        if len(s) and len(e) == len(s):
            s = pd.concat([s, e.drop(columns=["t_start", "t_end"])], axis=1)
        if len(s):
            s = s.assign(
                run=name,
                speed=row["speed"],
                cmd_duty_factor=row["duty_factor"],
                cmd_phase_shift=row["phase_shift"],
                cmd_stride_duration=row["stride_duration"],
            )
            strides.append(s)
    return pd.DataFrame(runs), (pd.concat(strides, ignore_index=True) if strides else pd.DataFrame())
