"""Per-stride inspection in Rerun: a recording (.rrd) of any run, from its per-tick log.

    python -m pipeline.report.recording --run data/sim/runs/<name> --out reports/recordings/<name>.rrd
    python -m pipeline.run run.record=true            # record the run just simulated
    rerun reports/recordings/<name>.rrd               # open it

Contents (timelines ``sim_time`` (s) and ``stride`` (index of the stride, so a user can jump to stride k)):

* ``/world/robot/<body>``: the bodies of the MuJoCo model as primitive shapes (logged once, static), moved
  per tick by transforms computed from the log's base pose and joint angles (MuJoCo forward kinematics);
* ``/world/feet``: foot positions; ``/world/foot_paths``: each foot's path over the recording;
* ``/world/grf/measured`` and ``/world/grf/qp``: measured and commanded ground reaction forces as arrows at
  the feet (1 m per 500 N); ``/world/hip_reference``: the stance hip's reference (paper eq. 2);
* ``/plots/power/<joint>``, ``/plots/torque/<joint>``, ``/plots/velocity/<joint>``: per joint;
  ``/plots/trunk/{pitch,height}``, ``/plots/speed/{commanded,measured}``, ``/plots/gait/{stride,phase}``,
  ``/plots/cot``: COT of each recorded stride, at the stride's end.

A fresh ``RecordingStream`` is made per call (never the global one), so runs sharing a worker process do
not mix.  Recordings open in the Rerun viewer of the pinned ``rerun-sdk`` version (0.41).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd
import rerun as rr
import rerun.blueprint as rrb

from pipeline.analysis.energetics import joint_power
from pipeline.study.runs import read_energy, read_log, read_meta, read_strides
from robot.constants import JOINTS, LEGS
from robot.model import build_mujoco_model

FORCE_SCALE = 1.0 / 500.0  # m of arrow per N
_SHAPE = {
    mujoco.mjtGeom.mjGEOM_BOX: "box",
    mujoco.mjtGeom.mjGEOM_CYLINDER: "cylinder",
    mujoco.mjtGeom.mjGEOM_SPHERE: "sphere",
}


def blueprint() -> rrb.Blueprint:
    return rrb.Blueprint(
        rrb.Horizontal(
            # the view follows the trunk: the robot stays in sight while the world moves past it
            rrb.Spatial3DView(name="robot (following the trunk)", origin="/world/robot/trunk", contents="/world/**"),
            rrb.Vertical(
                rrb.TimeSeriesView(name="joint power (W)", origin="/plots/power"),
                rrb.TimeSeriesView(name="trunk pitch (rad) and height (m)", origin="/plots/trunk"),
                rrb.TimeSeriesView(name="speed (m/s)", origin="/plots/speed"),
                rrb.TimeSeriesView(name="COT per stride", origin="/plots/cot"),
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline="sim_time"),
        collapse_panels=False,
    )


def _xyzw(wxyz: np.ndarray) -> np.ndarray:
    return np.concatenate([wxyz[..., 1:], wxyz[..., :1]], axis=-1)


def body_poses(log: pd.DataFrame, model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """World positions (n, nbody, 3) and quaternions w,x,y,z (n, nbody, 4) of every body, per log row."""
    data = mujoco.MjData(model)
    qpos = np.column_stack(
        [log[["x", "y", "z", "qw", "qx", "qy", "qz"]].to_numpy(), log[[f"q_{j}" for j in JOINTS]].to_numpy()]
    )
    n = len(log)
    pos = np.zeros((n, model.nbody, 3))
    quat = np.zeros((n, model.nbody, 4))
    for i in range(n):
        data.qpos[:] = qpos[i]
        mujoco.mj_kinematics(model, data)
        pos[i] = data.xpos
        quat[i] = data.xquat
    return pos, quat


def _log_geometry(rec: rr.RecordingStream, model: mujoco.MjModel) -> list[int]:
    """Static shapes of the robot's geoms under their bodies; returns the ids of the bodies with shapes."""
    bodies = []
    for g in range(model.ngeom):
        b = int(model.geom_bodyid[g])
        kind = _SHAPE.get(int(model.geom_type[g]))
        if b == 0 or kind is None:
            continue
        body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b)
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
        path = f"/world/robot/{body}/{name}"
        size = model.geom_size[g]
        rec.log(path, rr.Transform3D(translation=model.geom_pos[g], quaternion=_xyzw(model.geom_quat[g])), static=True)
        color = [230, 180, 40] if "foot" in name else [90, 110, 140]
        if kind == "box":
            rec.log(path, rr.Boxes3D(half_sizes=[size], colors=[color]), static=True)
        elif kind == "cylinder":
            rec.log(path, rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], colors=[color]), static=True)
        else:
            rec.log(path, rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=[color]), static=True)
        bodies.append(b)
    rec.log(
        "/world/ground",
        rr.Boxes3D(centers=[[0, 0, -0.005]], half_sizes=[[50, 1.0, 0.005]], colors=[[200, 200, 200]]),
        static=True,
    )
    return sorted(set(bodies))


def record(
    log: pd.DataFrame,
    meta: dict,
    strides: pd.DataFrame,
    energy: pd.DataFrame | None,
    out: str | Path,
    name: str = "run",
    model: mujoco.MjModel | None = None,
) -> dict:
    """Write the recording of a run's per-tick ``log`` to ``out``; returns {seconds, bytes, sim_seconds}."""
    t0 = time.perf_counter()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if log.empty:
        raise ValueError("the run has no per-tick log to record")
    model = model or build_mujoco_model()
    rec = rr.RecordingStream(application_id="gait_energetics", recording_id=name.replace(".", "-"))
    rec.save(out, default_blueprint=blueprint())
    rec.send_property(
        "run",
        rr.AnyValues(
            status=meta.get("status", ""),
            reason=meta.get("reason", ""),
            model=meta.get("model", ""),
            mass_kg=meta.get("total_mass_kg", 0.0),
        ),
    )
    t = log["t"].to_numpy()
    stride = np.nan_to_num(log["stride"].to_numpy(), nan=-1).astype(np.int64)
    times = [rr.TimeColumn("sim_time", duration=t), rr.TimeColumn("stride", sequence=stride)]
    n = len(log)

    bodies = _log_geometry(rec, model)
    x0, x1 = float(log["x"].min()) - 0.5, float(log["x"].max()) + 0.5
    rec.log(
        "/world/ground",
        rr.Boxes3D(
            centers=[[(x0 + x1) / 2, 0, -0.005]], half_sizes=[[(x1 - x0) / 2, 0.5, 0.005]], colors=[[200, 200, 200]]
        ),
        static=True,
    )
    pos, quat = body_poses(log, model)
    for b in bodies:
        body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b)
        rec.send_columns(
            f"/world/robot/{body}",
            indexes=times,
            columns=rr.Transform3D.columns(translation=pos[:, b], quaternion=_xyzw(quat[:, b])),
        )

    feet = np.stack([log[[f"foot_{leg}_{a}" for a in "xyz"]].to_numpy() for leg in LEGS], axis=1)  # (n, 4, 3)
    rec.send_columns(
        "/world/feet", indexes=times, columns=rr.Points3D.columns(positions=feet.reshape(-1, 3)).partition([4] * n)
    )
    rec.log("/world/foot_paths", rr.LineStrips3D([feet[:, i] for i in range(4)], labels=list(LEGS)), static=True)
    for kind, prefix in (("measured", "grf"), ("qp", "qp_force")):
        f = np.stack([log[[f"{prefix}_{leg}_{a}" for a in "xyz"]].to_numpy() for leg in LEGS], axis=1)
        f = np.nan_to_num(f) * FORCE_SCALE
        rec.send_columns(
            f"/world/grf/{kind}",
            indexes=times,
            columns=rr.Arrows3D.columns(origins=feet.reshape(-1, 3), vectors=f.reshape(-1, 3)).partition([4] * n),
        )
    hip = np.nan_to_num(log[["hip_ref_x", "hip_ref_y", "hip_ref_z"]].to_numpy(), nan=0.0)
    rec.send_columns("/world/hip_reference", indexes=times, columns=rr.Points3D.columns(positions=hip))

    power = joint_power(log)
    for j in JOINTS:
        for group, values in (("power", power[j]), ("torque", log[f"tau_{j}"]), ("velocity", log[f"qd_{j}"])):
            rec.send_columns(
                f"/plots/{group}/{j}", indexes=times, columns=rr.Scalars.columns(scalars=values.to_numpy())
            )
    series = {
        "/plots/trunk/pitch": log["pitch"],
        "/plots/trunk/height": log["z"],
        "/plots/speed/commanded": log["speed_cmd"],
        "/plots/speed/measured": log["vx"],
        "/plots/gait/stride": log["stride"].fillna(-1),
        "/plots/gait/phase": log["stride_phase"].fillna(0.0),
    }
    for path, values in series.items():
        rec.send_columns(path, indexes=times, columns=rr.Scalars.columns(scalars=values.to_numpy()))
    if energy is not None and len(energy):
        ends = energy["t_end"].to_numpy()
        idx = np.clip(np.searchsorted(t, ends), 0, n - 1)
        rec.send_columns(
            "/plots/cot",
            indexes=[rr.TimeColumn("sim_time", duration=ends), rr.TimeColumn("stride", sequence=stride[idx])],
            columns=rr.Scalars.columns(scalars=energy["cot"].to_numpy()),
        )
    rec.flush()
    del rec
    return {"seconds": time.perf_counter() - t0, "bytes": out.stat().st_size, "sim_seconds": float(t[-1] - t[0])}


def read_back(path: str | Path, contents: str = "/plots/**") -> pd.DataFrame:
    """Query a recording with Rerun's own dataframe API (local catalog server), index ``sim_time``."""
    server = rr.server.Server(datasets={"run": [str(path)]})
    client = rr.catalog.CatalogClient(server.url())
    return client.get_dataset("run").filter_contents(contents).reader(index="sim_time").to_pandas()


def record_folder(run: Path, out: Path) -> dict:
    """Record a saved run (a folder written by ``pipeline.study.runs``, with its log) to ``out``."""
    if not (run / "log.parquet").exists():
        raise FileNotFoundError(f"{run} has no log.parquet: rerun it with run.save_log=true (or sweep.keep_logs=all)")
    return record(read_log(run), read_meta(run), read_strides(run), read_energy(run), out, name=run.name)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Record a saved run to a Rerun .rrd file")
    parser.add_argument("--run", required=True, type=Path)
    parser.add_argument("--out", required=True, type=Path)
    args = parser.parse_args(argv)
    try:
        cost = record_folder(args.run, args.out)
    except FileNotFoundError as err:
        sys.exit(str(err))
    per = cost["sim_seconds"]
    print(
        f"recorded {args.out}: {cost['bytes'] / 1e6:.1f} MB, {cost['seconds']:.1f} s for {per:.1f} s simulated "
        f"({cost['bytes'] / 1e6 / per:.2f} MB and {cost['seconds'] / per:.2f} s per simulated second)"
    )


if __name__ == "__main__":
    main()
