"""The treadmill stage: the paper's hardware sweeps (0.5 m/s; duty factor, phase shift and stride duration
one at a time) simulated on a treadmill with the actuator model, each run written in the authors'
recorder format with its sidecar marked ``source: simulated`` (pipeline/hardware.py), and the ingestion
that turns recorder runs (real or simulated) into the tables the figures and claims read.
"""

from __future__ import annotations

import dataclasses
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from datetime import date
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import OmegaConf

from controller.protocol import PHASES
from pipeline.config import ConfigError, from_mapping, gait_from, spec_from_config
from pipeline.energetics import EnergySettings, stride_energetics
from pipeline.gait_analysis import measure_bound
from pipeline.hardware import SIDECAR, LogError, Sidecar, read_run, recorder_table_from_simulation, write_recorder
from pipeline.plant import ActuatorSettings
from pipeline.runs import run_name
from pipeline.simulate import RunSpec, simulate
from robot.constants import LEGS


def treadmill_specs(cfg) -> list[RunSpec]:
    """The one-at-a-time design of ``cfg.treadmill`` on the treadmill scene with its actuator model."""
    tm = cfg.get("treadmill")
    if tm is None:
        raise ConfigError("treadmill is missing (conf/treadmill/paper.yaml)")
    base = spec_from_config(cfg)
    speed = float(tm.speed)
    actuator = from_mapping(ActuatorSettings, tm.get("actuator"), "treadmill.actuator")
    sim = dataclasses.replace(base.sim, scene="treadmill", belt_speed=speed)
    base = dataclasses.replace(base, speed=speed, sim=sim, actuator=actuator)
    specs = []
    for param in ("duty_factor", "phase_shift", "stride_duration"):
        g = tm.get(param)
        if g is None:
            continue
        n = round((float(g.stop) - float(g.start)) / float(g.step))
        for i in range(n + 1):
            x = round(float(g.start) + float(g.step) * i, 6)
            gait = gait_from({**dataclasses.asdict(base.gait), param: x}, f"treadmill.{param} value {x}")
            specs.append(dataclasses.replace(base, gait=gait))
    return specs


def _one(name: str, spec: RunSpec, out: str) -> tuple[str, str]:
    target = Path(out) / name
    try:
        result = simulate(spec)
        status = "ok" if result.meta["status"] == "ok" else f"failed: {result.meta['reason']}"
    except Exception as err:
        result, status = None, f"failed: exception {err!r} {traceback.format_exc(limit=1)}"
    side = Sidecar(
        source="simulated", robot=result.meta["model"] if result else "a1_xacro_gazebo",
        mass_kg=result.meta["total_mass_kg"] if result else 12.777, belt_speed=spec.sim.belt_speed,
        duty_factor=spec.gait.duty_factor, phase_shift=spec.gait.phase_shift,
        stride_duration=spec.gait.stride_duration, date=date.today().isoformat(), dt=spec.sim.control_dt,
        contact_threshold=spec.sim.contact_threshold, status=status,
        notes=f"simulated treadmill (MuJoCo) with the actuator model {dataclasses.asdict(spec.actuator)}; run {name}",
    )  # fmt: skip
    log = result.log if result is not None else pd.DataFrame()
    rec = log[log["phase"] == PHASES.index("record")] if len(log) else log
    if not len(rec):
        rec = log.tail(200)  # a failed run: its last ticks, so the failure itself can be looked at
    tmp = Path(out) / f".tmp-{name}"
    if len(rec):
        write_recorder(tmp, recorder_table_from_simulation(rec), side)
    else:
        tmp.mkdir(parents=True, exist_ok=True)
        from pipeline.hardware import write_sidecar

        write_sidecar(tmp, side)
    if target.exists():
        import shutil

        shutil.rmtree(target)
    tmp.rename(target)
    return name, status


def run_treadmill(cfg, out: Path, workers: int) -> list[str]:
    out.mkdir(parents=True, exist_ok=True)
    named = {}
    for spec in treadmill_specs(cfg):
        named.setdefault(run_name(spec), spec)
    todo = [n for n in named if not (out / n / SIDECAR).exists()]
    print(f"treadmill: {len(named)} runs, {len(named) - len(todo)} already done, {len(todo)} to run", flush=True)
    t0, done = time.perf_counter(), 0
    if todo:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            for fut in as_completed([pool.submit(_one, n, named[n], str(out)) for n in todo]):
                name, status = fut.result()
                done += 1
                eta = (time.perf_counter() - t0) / done * (len(todo) - done)
                print(
                    f"  {done}/{len(todo)} done, {len(todo) - done} left, ~{eta:.0f} s to go: {name} {status[:70]}",
                    flush=True,
                )
    return list(named)


def ingest(roots: list[Path]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Every run directory (one with a run.yaml) under ``roots`` -> (runs, strides) tables.  A log that
    does not validate is a row with status "invalid" and the error as its reason (never dropped)."""
    runs, strides = [], []
    for root in roots:
        if not root.exists():
            continue
        for path in sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith(".")):
            row = {"run": f"{root.name}/{path.name}", "path": str(path)}
            try:
                table, side = read_run(path)
            except LogError as err:
                runs.append({**row, "status": "invalid", "reason": str(err), "source": "unknown"})
                print(f"invalid log: {err}")
                continue
            row.update(speed=side.belt_speed, duty_factor=side.duty_factor, phase_shift=side.phase_shift,
                       stride_duration=side.stride_duration, source=side.source, mass_kg=side.mass_kg,
                       x_source=table.attrs.get("x_source", ""))  # fmt: skip
            ok = side.status == "ok"
            row.update(status="ok" if ok else "failed", reason="" if ok else side.status)
            if ok:
                contact = np.column_stack([table[f"contact_{leg}"].to_numpy() for leg in LEGS])
                s = measure_bound(table["t"].to_numpy(), contact)
                e = stride_energetics(table, s, side.mass_kg, EnergySettings())
                s = pd.concat([s, e.drop(columns=["t_start", "t_end"])], axis=1)
                s = s.assign(run=row["run"], speed=side.belt_speed, source=side.source,
                             cmd_duty_factor=side.duty_factor, cmd_phase_shift=side.phase_shift,
                             cmd_stride_duration=side.stride_duration)  # fmt: skip
                strides.append(s)
                row["recorded_strides"] = len(s)
            runs.append(row)
    return pd.DataFrame(runs), (pd.concat(strides, ignore_index=True) if strides else pd.DataFrame())


def load_cfg(path: str):
    return OmegaConf.load(path)
