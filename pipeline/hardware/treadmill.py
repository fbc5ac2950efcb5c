"""The treadmill stage: the paper's hardware sweeps (0.5 m/s; duty factor, phase shift and stride duration
one at a time) simulated on a treadmill with the actuator model, each run written in the authors'
recorder format with its sidecar marked ``source: simulated`` (``pipeline.hardware.formats``).
"""

from __future__ import annotations

import dataclasses
import shutil
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import pandas as pd

from controller.protocol import PHASES
from pipeline.hardware.formats import SIDECAR, Sidecar, recorder_table_from_simulation, write_recorder, write_sidecar
from pipeline.sim.simulate import RunSpec, simulate
from pipeline.study.config import GAIT_PARAMETERS, grid_specs, study_from_config
from pipeline.study.runs import run_name
from robot.model import SceneSettings


def treadmill_specs(cfg) -> list[RunSpec]:
    """The one-at-a-time design of ``cfg.treadmill`` on the treadmill scene with its actuator model."""
    study = study_from_config(cfg)
    tm = study.treadmill
    scene = SceneSettings(name="treadmill", belt_speed=tm.speed, contact=study.scene.contact)
    base = study.run_spec(speed=tm.speed, scene=scene, actuator=tm.actuator)
    return grid_specs(base, {p: getattr(tm, p) for p in GAIT_PARAMETERS}, [tm.speed], "treadmill")


def _one(name: str, spec: RunSpec, out: str) -> tuple[str, str]:
    target = Path(out) / name
    try:
        result = simulate(spec)
        status = "ok" if result.meta["status"] == "ok" else f"failed: {result.meta['reason']}"
    except Exception as err:
        result, status = None, f"failed: exception {err!r} {traceback.format_exc(limit=1)}"
    side = Sidecar(
        source="simulated",
        robot=result.meta["model"] if result else "a1_xacro_gazebo",
        mass_kg=result.meta["total_mass_kg"] if result else 12.777,
        belt_speed=spec.scene.belt_speed,
        duty_factor=spec.gait.duty_factor,
        phase_shift=spec.gait.phase_shift,
        stride_duration=spec.gait.stride_duration,
        date="n/a (simulated)",
        dt=spec.sim.control_dt,
        contact_threshold=spec.sim.contact_threshold,
        status=status,
        notes=f"simulated treadmill (MuJoCo) with the actuator model {dataclasses.asdict(spec.actuator)}; run {name}",
    )
    log = result.log if result is not None else pd.DataFrame()
    rec = log[log["phase"] == PHASES.index("record")] if len(log) else log
    if not len(rec):
        rec = log.tail(200)  # a failed run: its last ticks, so the failure itself can be looked at
    tmp = Path(out) / f".tmp-{name}"
    if len(rec):
        write_recorder(tmp, recorder_table_from_simulation(rec), side)
    else:
        tmp.mkdir(parents=True, exist_ok=True)
        write_sidecar(tmp, side)
    if target.exists():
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
