"""Sweeps: many configurations, each a run folder (``pipeline.study.runs``), resumable and aggregated.

The core is ``run_many``: a list of RunSpecs run in worker processes; a run whose folder is complete is
skipped (an interrupted sweep resumes without recomputing); a run that raises, or whose worker process
dies, is recorded as failed with the reason; progress (done, failed, left, time to go) is printed as
runs finish.  ``aggregate`` joins the runs' summaries and strides into one table per sweep;
``paper_sweep`` is the sweep stage.
"""

from __future__ import annotations

import multiprocessing
import os
import shutil
import signal
import sys
import time
import traceback
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from controller.gait import Gait
from pipeline.analysis.energetics import EnergySettings
from pipeline.analysis.faithful import FaithfulCriteria, judge
from pipeline.sim.simulate import RunResult, RunSpec, simulate
from pipeline.study import MachineError, private_folder, warmstart
from pipeline.study.runs import (
    energy_of,
    incomplete,
    is_complete,
    read_energy,
    read_meta,
    read_strides,
    run_name,
    write_run,
)
from pipeline.study.tables import write_tables
from pipeline.study.warmstart import warm_start
from robot.schema import ConfigError, plain

#: faults of the machine, not of the robot: a run they stop is no result
MACHINE_FAULTS = (OSError, MemoryError)


def _failed_result(spec: RunSpec, reason: str, **extra) -> RunResult:
    meta = {"status": "failed", "reason": reason, **extra, "spec": plain(asdict(spec))}
    return RunResult(log=pd.DataFrame(), meta=meta, strides=pd.DataFrame())


def stopped_name(name: str, watch) -> str:
    """The folder of run ``name`` stopped by ``watch`` (``run_many``): apart from the run's own folder,
    which holds only a run simulated to its end, and one per watch (its ``key``), since another watch might
    not have stopped it."""
    return f"{name}-stopped-{watch.key}"


def _run_one(
    name: str, spec: RunSpec, out_dir: str, log: str, energy_settings, warm: str | None = None, watch=None
) -> tuple[str, str, str]:
    """Simulate and write one run (in a worker process), from the warm start in folder ``warm``
    (``pipeline.study.warmstart``) or, without one, from the stand; ``watch`` may stop it while it records
    (``pipeline.sim.simulate.Watch``; its run then goes to ``stopped_name``).  While it runs,
    ``out_dir/.running-<name>`` holds the worker's pid: a run whose worker dies leaves it behind.  Returns
    (the folder written, the run's status, its reason)."""
    marker = Path(out_dir) / f".running-{name}"
    folder = name
    try:
        marker.write_text(str(os.getpid()))
        try:
            result = simulate(spec, start=warm_start(spec, warm) if warm else None, watch=watch)
            if result.meta["status"] == "stopped":
                folder = stopped_name(name, watch)
            energy = energy_of(result, energy_settings)
        except (MachineError, *MACHINE_FAULTS):
            raise
        except Exception as err:  # a crash of the simulation code is a failed run, not a failed sweep
            result, energy = _failed_result(spec, f"exception: {err!r}", traceback=traceback.format_exc()), None
        write_run(result, out_dir, folder, log="none" if result.log.empty else log, energy=energy)
    except MachineError as err:
        raise MachineError(f"run {name}: {err}") from None
    except MACHINE_FAULTS as err:
        # the machine's fault (a full disk, no memory, an unreadable file): no result, nothing complete kept
        raise MachineError(f"run {name}: {type(err).__name__}: {err}") from None
    marker.unlink(missing_ok=True)
    return folder, result.meta["status"], result.meta.get("reason", "")


class Interrupted(KeyboardInterrupt):
    """A sweep stopped by the user (Ctrl-C): its message says what finished and how to resume."""


def die_with_parent() -> None:
    """A worker's initializer: on Linux, the kernel ends the worker (SIGTERM) when the process that started
    it ends.  A sweep killed outright (SIGTERM, SIGKILL: no Ctrl-C handler runs) would otherwise leave its
    workers behind, idle forever or running and writing on their own."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass  # not Linux: no such guard


def _leave_interrupts_to_the_sweep() -> None:
    """In a worker: Ctrl-C (SIGINT to the terminal's process group) is the sweep's to handle: it stops the
    workers itself (``_stop``) and says once what finished; a run under way is lost whole, since each run
    folder is written atomically at its end.  The worker also ends with the sweep (``die_with_parent``)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent()


def _complete(out_dir: Path, names: list[str]) -> int:
    return sum(is_complete(out_dir / n) for n in names)


def _stop(pool: ProcessPoolExecutor) -> None:
    """Stop a pool's workers now (their runs under way are lost: each writes its folder atomically at its
    end) and the pending runs with them."""
    for proc in list(getattr(pool, "_processes", {}).values()):
        proc.terminate()
    for proc in list(getattr(pool, "_processes", {}).values()):
        proc.join(timeout=5)
    pool.shutdown(wait=False, cancel_futures=True)


#: the exit code of a run alone stopped by a fault of the machine (``_run_one_alone``; EX_TEMPFAIL)
MACHINE_EXIT = 75


def _run_one_alone(*args) -> None:
    try:
        _run_one(*args)
    except MachineError as err:
        print(err, file=sys.stderr)
        sys.exit(MACHINE_EXIT)


def _alone(args: tuple) -> tuple[str, str, str] | int:
    """Run one run in a process of its own: its result, or the process's exit code if it died (negative:
    killed by that signal)."""
    ctx = multiprocessing.get_context()
    proc = ctx.Process(target=_run_one_alone, args=args)
    proc.start()
    proc.join()
    name, _, out_dir = args[0], args[1], Path(args[2])
    watch = args[6] if len(args) > 6 else None
    for folder in (name, stopped_name(name, watch)) if watch is not None else (name,):
        if proc.exitcode == 0 and is_complete(out_dir / folder):
            meta = read_meta(out_dir / folder)
            return folder, meta["status"], meta.get("reason", "")
    return proc.exitcode if proc.exitcode is not None else -1


def _death(code: int) -> str:
    if code < 0:
        try:
            return f"killed by signal {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


def run_many(
    specs: Iterable[RunSpec],
    out_dir: str | Path,
    workers: int = 2,
    log: str | Callable[[RunSpec], str] = "record",
    quiet: bool = False,
    energy_settings: EnergySettings | None = None,
    warm: str | Path | bool = True,
    launcher: str = "local",
    watch=None,
) -> list[str]:
    """Run every spec not already complete under ``out_dir``; returns the run folders' names in input
    order.
    ``log``: what of the per-tick log to keep (``pipeline.study.runs.LOG_CHOICES``), or a function of the
    spec.  ``warm``: the folder of the warm starts (``pipeline.study.warmstart``: runs that share a speed
    and everything else up to the hold continue from one saved state, with the same results; True: its
    ``WARM_DIR``); False: every run from the stand.  ``launcher`` (``SweepSpec.launcher``): "local" runs
    them in ``workers`` processes here; "slurm" submits them as a SLURM job array through submitit with
    the multirun launcher's settings (``conf/hydra/launcher/cluster.yaml``); "submitit_local" takes the
    same code path on this machine (submitit's local executor, for tests).  A cluster job that dies or
    runs out of time is a fault of the cluster: its run is not kept, and the sweep stops with a
    ``MachineError`` once the array's other jobs are done.

    ``watch`` (``pipeline.sim.simulate.Watch`` with a ``key``, text naming it and all that decides it):
    what may stop each run while it records, an optimiser's pruning.  A stopped run is written to
    ``stopped_name``, and its name returned; a run simulated to its end is the unwatched run, in its own
    folder, and serves watched and unwatched sweeps alike.

    A worker process that dies (killed by a signal, or a crash of native code) breaks the process pool:
    the runs that were running then are each run again alone, and one whose process dies again is
    written as a failed run with the reason; the runs not yet started go to a new pool.  The sweep goes on."""
    energy_settings = energy_settings or EnergySettings()
    warm_folder = str(warmstart.WARM_DIR if warm is True else warm) if warm else None
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if os.environ.get("NUMBA_CACHE_DIR"):  # numba loads its cached kernels with pickle
        private_folder(os.environ["NUMBA_CACHE_DIR"])
    if warm_folder:
        private_folder(warmstart.KEY_FILE.parent)  # the key that signs the warm starts
    named = {}
    for spec in specs:
        named.setdefault(run_name(spec), spec)
    names = list(named)
    _remove_stale_temporaries(out_dir)

    def folder_of(n: str) -> str:
        """Where run ``n`` is: its own folder, or the folder of its run stopped by this watch."""
        if watch is not None and not is_complete(out_dir / n) and is_complete(out_dir / stopped_name(n, watch)):
            return stopped_name(n, watch)
        return n

    todo, broken_folders = [], []
    for n in names:
        why = incomplete(out_dir / folder_of(n))
        if why:
            todo.append(n)
            if why != "not run":
                broken_folders.append(f"{n} ({why})")
    total, skipped = len(names), len(names) - len(todo)
    if not quiet:
        print(f"sweep: {total} runs, {skipped} already done, {len(todo)} to run on {workers} workers", flush=True)
        for b in broken_folders:
            print(f"  recomputing {b}", flush=True)
    counts = {"done": 0, "failed": 0, "stopped": 0}
    bar = tqdm(
        total=len(todo),
        unit="run",
        disable=quiet or not todo,
        dynamic_ncols=True,
        mininterval=1.0,
        bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}<{remaining}] {postfix}",
    )

    def args_of(n: str) -> tuple:
        return (n, named[n], str(out_dir), log(named[n]) if callable(log) else log, energy_settings, warm_folder,
                watch)  # fmt: skip

    def finished(name: str, status: str, reason: str) -> None:
        counts["done"] += 1
        counts["failed"] += status == "failed"
        counts["stopped"] += status == "stopped"  # by the watch: not the robot's failure
        if not quiet:
            if status == "failed":
                bar.write(f"  failed: {name}: {reason}")
            stopped = f"{counts['stopped']} stopped by the watch, " if counts["stopped"] else ""
            bar.set_postfix_str(f"{counts['failed']} failed, {stopped}{len(todo) - counts['done']} left", refresh=False)
            bar.update(1)

    pending = list(todo)
    if launcher != "local" and pending:
        try:
            _run_on_submitit(pending, args_of, finished, named, out_dir, launcher, bar.write)
        finally:
            bar.close()  # before the stop's message
        pending = []
    while pending:
        broken = False
        pool = ProcessPoolExecutor(max_workers=workers, initializer=_leave_interrupts_to_the_sweep)
        with pool:
            futures = {pool.submit(_run_one, *args_of(n)): n for n in pending}
            try:
                for fut in as_completed(futures):
                    try:
                        finished(*fut.result())
                    except BrokenProcessPool:
                        broken = True
            except KeyboardInterrupt:
                _stop(pool)
                bar.close()
                done = _complete(out_dir, [folder_of(n) for n in names])
                raise Interrupted(
                    f"interrupted: {done} of {total} runs complete in {out_dir}, the runs under way stopped "
                    "and nothing of them kept; the same command resumes"
                ) from None
            except MachineError as err:
                pool.shutdown(wait=True, cancel_futures=True)
                bar.close()
                done = _complete(out_dir, [folder_of(n) for n in names])
                raise MachineError(
                    f"{err}; the sweep stopped with {done} of {total} runs complete (the same command resumes "
                    "once the fault is gone)"
                ) from None
        pending = [n for n in pending if not is_complete(out_dir / folder_of(n))]
        if not broken:
            break
        # the runs that were running when a worker died left their marker: each alone, to find the culprit
        for n in [n for n in pending if (out_dir / f".running-{n}").exists()]:
            (out_dir / f".running-{n}").unlink()
            outcome = _alone(args_of(n))
            if outcome == MACHINE_EXIT:
                raise MachineError(f"run {n}: a fault of the machine (its message above); the sweep stopped")
            if isinstance(outcome, int):
                reason = f"the worker process died while simulating this run ({_death(outcome)}), twice"
                write_run(_failed_result(named[n], reason), out_dir, n, log="none")
                (out_dir / f".running-{n}").unlink(missing_ok=True)
                outcome = (n, "failed", reason)
            finished(*outcome)
            pending.remove(n)
    bar.close()
    return [folder_of(n) for n in names]


#: the multirun's SLURM launcher settings (hydra-submitit), which a sweep on SLURM takes as well
CLUSTER_SETTINGS = Path(__file__).resolve().parents[2] / "conf" / "hydra" / "launcher" / "cluster.yaml"
LAUNCHERS = ("local", "slurm", "submitit_local")


def slurm_available() -> bool:
    """Whether this machine can submit to SLURM (its sbatch and srun on PATH)."""
    import shutil

    return bool(shutil.which("sbatch") and shutil.which("srun"))


def check_launcher(launcher: str) -> None:
    """A ``ConfigError`` where ``sweep.launcher`` is "slurm" and this machine cannot submit to SLURM: one
    line before anything runs, not submitit's traceback."""
    if launcher == "slurm" and not slurm_available():
        raise ConfigError(
            "sweep.launcher=slurm needs a SLURM cluster, and this machine has no sbatch/srun on PATH "
            "(sweep.launcher=local runs the runs here)"
        )


def submitit_executor(folder: Path, launcher: str):
    """A submitit executor for ``launcher`` ("slurm" or "submitit_local") with ``CLUSTER_SETTINGS``'s
    time limit, CPUs, memory, array parallelism and (if set) partition, account, QOS and constraint."""
    import submitit
    from omegaconf import OmegaConf

    if launcher not in LAUNCHERS[1:]:
        raise ConfigError(f"sweep.launcher must be one of {', '.join(LAUNCHERS)}, got {launcher!r}")
    check_launcher(launcher)
    cfg = {k: v for k, v in OmegaConf.to_container(OmegaConf.load(CLUSTER_SETTINGS)).items() if k != "defaults"}
    params = {k: cfg[k] for k in ("timeout_min", "cpus_per_task", "mem_gb", "tasks_per_node") if k in cfg}
    if "array_parallelism" in cfg:
        params["slurm_array_parallelism"] = cfg["array_parallelism"]
    for key in ("partition", "account", "qos", "constraint"):
        if cfg.get(key):
            params[f"slurm_{key}"] = cfg[key]
    executor = submitit.AutoExecutor(folder=folder, cluster="slurm" if launcher == "slurm" else "local")
    executor.update_parameters(**params)
    return executor


def _run_on_submitit(pending, args_of, finished, named, out_dir: Path, launcher: str, say=print) -> None:
    """The runs ``pending`` as one submitit job array (logs under ``out_dir/.submitit``).  A job that dies
    (cancelled, out of time, its node lost) is a fault of the cluster, not of the robot: nothing of its run
    is kept, the array's other jobs finish, and then the sweep stops with a ``MachineError`` naming the
    lost runs and their reasons; the same command runs them again."""
    import submitit

    private_folder(out_dir / ".submitit")  # the jobs unpickle what is written there
    executor = submitit_executor(out_dir / ".submitit", launcher)
    columns = list(zip(*(args_of(n) for n in pending), strict=True))
    jobs = executor.map_array(_run_one, *columns)
    name_of = {job.job_id: n for job, n in zip(jobs, pending, strict=True)}
    lost = []
    try:
        for job in submitit.helpers.as_completed(jobs, poll_frequency=2.0):
            n = name_of[job.job_id]
            try:
                outcome = job.result()
            except Exception as err:  # the job died
                lost.append(f"{n} (the {launcher} job {job.job_id} died: {_death_of_job(err)})")
                say(f"  lost: {lost[-1]}")
                (out_dir / f".running-{n}").unlink(missing_ok=True)
                continue
            finished(*outcome)
    except KeyboardInterrupt:  # Ctrl-C: the array's jobs are cancelled, not left to run on
        for job in jobs:
            job.cancel(check=False)
        raise Interrupted(
            f"interrupted: {_complete(out_dir, list(named))} of {len(named)} runs complete in {out_dir}, the "
            "array's other jobs cancelled and nothing of them kept; the same command resumes"
        ) from None
    if lost:
        raise MachineError(
            f"{len(lost)} of {len(pending)} cluster jobs died, nothing of their runs kept (first: {lost[0]}); "
            f"{_complete(out_dir, list(named))} of {len(named)} runs complete, the same command runs the rest"
        )


def _death_of_job(err: Exception) -> str:
    """Why a cluster job gave no result, in a few words: the scheduler's state for a job that never
    finished (submitit's ``UncompletedJobError`` says it: "CANCELLED by 0", "TIMEOUT"), the last line of
    the job's own traceback for one whose code raised (``FailedJobError``)."""
    import re

    text = str(err).strip()
    state = re.search(r"\(state: ([^)]*)\)", text)
    if state:
        return state.group(1)
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    return lines[-1] if lines else type(err).__name__


def _remove_stale_temporaries(out_dir: Path) -> None:
    """Temporary run folders (``.tmp-<run>-<pid>``) and running markers (``.running-<run>`` holding a pid,
    ``_run_one``) of processes that no longer run (called before a sweep starts its workers).  A marker is
    read only by the sweep whose worker wrote it, when its pool breaks; one left by a killed sweep whose
    run a later sweep never runs (finished since, or of an older code) would stay for good."""

    def alive(pid: str) -> bool:
        return pid.isdigit() and Path(f"/proc/{pid}").exists() and int(pid) != os.getpid()

    for tmp in out_dir.glob(".tmp-*"):
        if not alive(tmp.name.rsplit("-", 1)[-1]) and tmp.is_dir():
            shutil.rmtree(tmp, ignore_errors=True)
    for marker in out_dir.glob(".running-*"):
        try:
            pid = marker.read_text().strip()
        except OSError:
            pid = ""
        if not alive(pid):
            marker.unlink(missing_ok=True)


def aggregate(
    out_dir: str | Path, names: Iterable[str], criteria: FaithfulCriteria | None = None
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(one row per run, one row per recorded stride) for the runs ``names`` under ``out_dir``.  A run's
    ``status`` is its verdict (``pipeline.analysis.faithful``: faithful, unfaithful or failed) by
    ``criteria``, or "stopped" for a run a watch stopped (``run_many``), ``reason`` the failure, the
    watch's reason or the missed checks; ``sim_status`` what the run itself said."""
    criteria = criteria or FaithfulCriteria()
    out_dir = Path(out_dir)
    runs, strides = [], []
    for name in names:
        meta = read_meta(out_dir / name)
        spec = meta.get("spec", {})
        gait = spec.get("gait", {})
        s = read_strides(out_dir / name)
        e = read_energy(out_dir / name)
        verdict = _verdict(meta, s, criteria)
        row = {
            "run": name,
            "path": os.path.relpath(out_dir / name),  # from the working directory
            "speed": spec.get("speed"),
            "duty_factor": gait.get("duty_factor"),
            "phase_shift": gait.get("phase_shift"),
            "stride_duration": gait.get("stride_duration"),
            "pattern": gait.get("pattern", "bound"),
            "lead": gait.get("lead", 0.0),
            "controller": spec.get("controller", {}).get("stance_law"),
            "status": verdict["status"],
            "reason": meta.get("reason", "") if verdict["status"] in ("failed", "stopped") else verdict["checks"],
            "sim_status": meta.get("status"),
        }
        if "stopped" in meta:  # what stopped it (``pipeline.optimise.prune``: "unfaithful" or "costly")
            row["stop_kind"] = meta["stopped"].get("kind")
        for key in (
            "recorded_strides",
            "mean_speed",
            "height_mean_m",
            "height_pp_m",
            "pitch_mean_rad",
            "pitch_pp_rad",
            "mpc_solves",
            "mpc_failures",
        ):
            row[key] = meta.get(key)
        row.update({k: v for k, v in verdict.items() if k.startswith("measured_")})
        if len(s) and len(e) == len(s):
            s = pd.concat([s, e.drop(columns=["t_start", "t_end"])], axis=1)
            valid = e["valid"].astype(bool)
            row["median_cot"] = float(e.loc[valid, "cot"].median()) if valid.any() else np.nan
        runs.append(row)
        if len(s):
            s = s.assign(
                run=name,
                speed=row["speed"],
                cmd_duty_factor=row["duty_factor"],
                cmd_phase_shift=row["phase_shift"],
                cmd_stride_duration=row["stride_duration"],
            )
            strides.append(s)
    table = pd.DataFrame(runs)
    if "median_cot" not in table:  # no run recorded a stride (all failed early): the column, empty
        table["median_cot"] = np.nan
    return table, (pd.concat(strides, ignore_index=True) if strides else pd.DataFrame())


def _verdict(meta: dict, strides: pd.DataFrame, criteria: FaithfulCriteria) -> dict:
    """``pipeline.analysis.faithful.judge`` of a run folder's metadata and strides."""
    spec = meta.get("spec", {})
    g = spec.get("gait")
    if meta.get("status") == "stopped":  # ended by a watch (``run_many``): no verdict, the watch's reason
        return {"status": "stopped", "checks": ""}
    if not g or "reason" in meta and meta.get("status") != "ok" and not len(strides):
        return {"status": "failed", "checks": ""}
    try:
        gait = Gait(**g).periodic()
    except (TypeError, ValueError):
        return {"status": "failed", "checks": ""}
    record = spec.get("protocol", {}).get("record_strides", criteria.min_strides)
    return judge(meta.get("status", "failed"), strides, gait, spec["speed"], meta.get("mean_speed"), criteria, record)


def prune_runs(root: Path, keep: list[str]) -> int:
    """Remove the run folders under ``root`` (the sweep stage's own output) that are not the runs
    ``keep`` of the sweep just finished: runs of an earlier code or configuration (a run's name carries
    its digest), complete or not (folders of a code that wrote no completeness marker), which no table
    reads.  Hidden entries (temporary folders, running markers, submitit's logs) are left to their owners.
    Returns how many were removed."""
    wanted = set(keep)
    if not wanted:  # a sweep of no runs keeps what is there: it has nothing to replace it with
        return 0
    stale = [p for p in root.iterdir() if p.is_dir() and not p.name.startswith(".") and p.name not in wanted]
    for p in stale:
        shutil.rmtree(p)
    return len(stale)


def paper_range_specs(study, step: float) -> list:
    """One-at-a-time designs at the paper's speeds, each parameter through the paper's feasible range at
    that speed in steps of ``step`` (``pipeline.study.design.PAPER_RANGES``)."""
    from pipeline.study.config import GAIT_PARAMETERS, grid_specs
    from pipeline.study.design import PAPER_RANGES, Grid

    specs, seen = [], set()
    for v, ranges in PAPER_RANGES.items():
        grids = {p: Grid(*ranges[p], step) for p in GAIT_PARAMETERS}
        for spec in grid_specs(study.run_spec(), grids, [v], "paper_law"):
            key = (spec.speed, spec.gait)
            if key not in seen:
                seen.add(key)
                specs.append(spec)
    return specs


def paper_sweep(study, out: Path, specs: list | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The study's one-at-a-time sweep (``study.sweep``; or ``specs``) into ``out/runs/<run>``, aggregated
    into ``out/runs.csv`` and ``out/strides.csv``; the per-tick logs of the runs the figures read are kept
    (``sweep.keep_logs``); run folders of an earlier code or configuration are removed."""
    from pipeline.analysis.sweeps import is_figure_run
    from pipeline.study.config import GAIT_PARAMETERS, grid_specs

    sweep = study.sweep
    base = study.run_spec()
    if specs is None:
        specs = grid_specs(base, {p: getattr(sweep, p) for p in GAIT_PARAMETERS}, list(sweep.speeds), "sweep")

    defaults = asdict(base.gait)

    def keep(spec) -> str:
        if sweep.keep_logs in ("all", "none"):
            return "record" if sweep.keep_logs == "all" else "none"
        return "record" if is_figure_run(spec.speed, asdict(spec.gait), defaults, sweep) else "none"

    t0 = time.perf_counter()
    names = run_many(
        specs, out / "runs", workers=sweep.workers, log=keep, energy_settings=study.energetics, launcher=sweep.launcher
    )
    runs, strides = aggregate(out / "runs", names, study.faithful)
    write_tables(runs, strides, out)
    stale = prune_runs(out / "runs", names)
    if stale:
        print(f"sweep: removed {stale} run folders of an earlier code or configuration from {out / 'runs'}")
    size = sum(p.stat().st_size for n in names for p in (out / "runs" / n).rglob("*") if p.is_file())
    counts = runs["status"].value_counts()
    if len(runs) and counts.get("failed", 0) == len(runs):
        print(f"sweep: every one of its {len(runs)} runs failed (the tables are written; the reasons are in runs.csv)")
    print(summary_table(runs, base.gait))
    print(
        f"sweep: {len(runs)} runs, {counts.get('faithful', 0)} faithful, {counts.get('unfaithful', 0)} unfaithful, "
        f"{counts.get('failed', 0)} failed; {time.perf_counter() - t0:.0f} s; "
        f"{size / 1e6:.1f} MB in {out / 'runs'} ({size / max(len(runs), 1) / 1e3:.0f} kB per run)"
    )
    return runs, strides


def summary_table(runs: pd.DataFrame, default: Gait) -> str:
    """The sweep at a glance: per speed and swept parameter (the default gait's run counted in each of its
    lines), the runs by verdict and the lowest median COT of a faithful run, with its value."""
    from pipeline.study.config import GAIT_PARAMETERS

    rows = []
    for speed, at in runs.groupby("speed", sort=True):
        for param in GAIT_PARAMETERS:
            others = [p for p in GAIT_PARAMETERS if p != param]
            line = at[np.all([np.isclose(at[p], getattr(default, p)) for p in others], axis=0)]
            if len(line) <= 1:
                continue
            counts = line["status"].value_counts()
            faithful = line[line["status"] == "faithful"].dropna(subset=["median_cot"])
            best = faithful.loc[faithful["median_cot"].idxmin()] if len(faithful) else None
            rows.append(
                {
                    "speed m/s": f"{speed:.2f}",
                    "parameter": param,
                    "values": f"{line[param].min():.2f}-{line[param].max():.2f}",
                    "runs": len(line),
                    "faithful": int(counts.get("faithful", 0)),
                    "unfaithful": int(counts.get("unfaithful", 0)),
                    "failed": int(counts.get("failed", 0)),
                    "lowest COT": f"{best['median_cot']:.3f}" if best is not None else "-",
                    "at": f"{best[param]:.2f}" if best is not None else "-",
                }
            )
    if not rows:
        return "sweep: no one-at-a-time lines"
    return "sweep summary (faithful runs' median COT per stride):\n" + pd.DataFrame(rows).to_string(index=False)
