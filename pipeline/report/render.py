"""Pictures of the bounding robot from a saved run, rendered with MuJoCo's offscreen renderer (headless:
EGL, or OSMesa where set).  The run is not simulated again: each frame is the logged state of a tick
(trunk position and orientation, joint angles: world frame, m and rad) put into MuJoCo's model and drawn,
so the picture shows what the robot measurably did.

    ./run py -m pipeline.report.render --run <run folder> --out reports/screenshots/bound

writes ``<out>.gif`` (``--strides`` strides of the recording in slow motion) and ``<out>_frames.png``
(one stride as a strip of frames, each titled with its time and the feet on the ground, from the measured
ground reaction forces).  The run's folder must hold its per-tick log (``log.parquet``: the sweep keeps
it for the figure runs, ``run.save_log`` for single runs).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before MuJoCo is first imported: an offscreen context

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from controller.protocol import PHASES
from robot.constants import JOINTS, LEGS

GROUND = 1.0  # N: a foot with more measured normal force is on the ground (the labels only)


def _mujoco():
    """MuJoCo, whose OpenGL platform (MUJOCO_GL, EGL unless set) was fixed when it was first imported."""
    import mujoco

    return mujoco


def joint_columns() -> list[str]:
    """The log's joint-angle columns in the model's joint order (``robot.constants.JOINTS``)."""
    return [f"q_{name}" for name in JOINTS]


def feet_on_ground(row: pd.Series) -> str:
    """Which feet carry load in ``row`` (measured ground reaction force), e.g. "FR FL" or "flight"."""
    down = [leg for leg in LEGS if row[f"grf_{leg}_z"] > GROUND]
    return " ".join(down) if down else "flight"


def render_frames(log: pd.DataFrame, rows: list[int], width: int = 400, height: int = 300) -> list[np.ndarray]:
    """RGB images (height, width, 3) of the logged states at ``rows`` (positions in ``log``), from the
    robot's left side, the camera following the trunk; a foot carrying load (measured ground reaction
    force) drawn orange."""
    mujoco = _mujoco()
    from robot.model import MujocoIndex, build_mujoco_model

    model = build_mujoco_model()
    data = mujoco.MjData(model)
    index = MujocoIndex.from_model(model)
    # a lit scene: the physics model has no lights or materials of its own
    model.vis.headlight.ambient[:] = 0.45
    model.vis.headlight.diffuse[:] = 0.75
    model.geom_rgba[:] = (0.30, 0.33, 0.40, 1.0)  # the robot
    model.geom_rgba[index.ground_geom] = (0.86, 0.86, 0.82, 1.0)
    feet = [int(g) for g in index.foot_geom]
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.distance, camera.azimuth, camera.elevation = 1.25, 90.0, -12.0
    joints = joint_columns()
    images = []
    with mujoco.Renderer(model, height, width) as renderer:
        for i in rows:
            row = log.iloc[i]
            data.qpos[0:3] = row[["x", "y", "z"]].to_numpy(float)
            data.qpos[3:7] = row[["qw", "qx", "qy", "qz"]].to_numpy(float)
            data.qpos[7:19] = row[joints].to_numpy(float)
            for leg, g in zip(LEGS, feet, strict=True):  # a loaded foot (measured force) in orange
                loaded = row[f"grf_{leg}_z"] > GROUND
                model.geom_rgba[g] = (0.95, 0.45, 0.05, 1.0) if loaded else (0.30, 0.33, 0.40, 1.0)
            mujoco.mj_forward(model, data)
            camera.lookat[:] = [data.qpos[0], data.qpos[1], 0.22]
            renderer.update_scene(data, camera)
            images.append(renderer.render().copy())
    return images


def stride_rows(log: pd.DataFrame, strides: pd.DataFrame, count: int, frames_per_stride: int) -> list[int]:
    """``frames_per_stride`` evenly spaced ticks over each of ``count`` recorded strides from the middle
    of the recording (positions in ``log``)."""
    if strides.empty:
        raise ValueError("the run has no recorded strides to show")
    first = len(strides) // 2
    chosen = strides.iloc[first : first + count]
    t = log["t"].to_numpy()
    rows = []
    for _, s in chosen.iterrows():
        for k in range(frames_per_stride):
            tk = s["t_start"] + (s["t_end"] - s["t_start"]) * k / frames_per_stride
            rows.append(int(np.searchsorted(t, tk)))
    return rows


def write_pictures(run: Path, out: Path, strides: int = 2, frames_per_stride: int = 12) -> list[Path]:
    """``out``.gif and ``out``_frames.png of the run in folder ``run``; returns the paths written."""
    import json

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from PIL import Image

    log_path = run / "log.parquet"
    if not log_path.is_file():
        raise FileNotFoundError(f"{run} has no per-tick log (log.parquet): keep it (run.save_log=record)")
    log = pd.read_parquet(log_path)
    log = log[log["phase"] >= PHASES.index("settle")].reset_index(drop=True)
    meta = json.loads((run / "meta.json").read_text())
    recorded = pd.read_csv(run / "strides.csv")
    gait = meta["spec"]["gait"]
    what = (
        f"{gait['pattern']} at {meta['spec']['speed']} m/s: duty factor {gait['duty_factor']}, phase shift "
        f"{gait['phase_shift']}, stride {gait['stride_duration']} s"
        + (f", lead {gait['lead']}" if gait.get("pattern") in ("gallop", "walk") else "")
    )
    rows = stride_rows(log, recorded, strides, frames_per_stride)
    images = render_frames(log, rows)
    out.parent.mkdir(parents=True, exist_ok=True)
    gif = out.with_name(out.name + ".gif")
    period_ms = 1000.0 * gait["stride_duration"] / frames_per_stride
    slow = 8  # slow motion
    Image.fromarray(images[0]).save(
        gif,
        save_all=True,
        append_images=[Image.fromarray(im) for im in images[1:]],
        duration=round(period_ms * slow),
        loop=0,
    )
    strip = out.with_name(out.name + "_frames.png")
    n = min(frames_per_stride, 6)
    picks = [round(k * frames_per_stride / n) for k in range(n)]
    fig, axes = plt.subplots(1, n, figsize=(2.6 * n, 2.4), constrained_layout=True)
    t0 = log["t"].iloc[rows[0]]
    for ax, k in zip(axes, picks, strict=True):
        ax.imshow(images[k])
        row = log.iloc[rows[k]]
        ax.set_title(f"t0 + {1000 * (row['t'] - t0):.0f} ms\n{feet_on_ground(row)}", fontsize=9)
        ax.axis("off")
    fig.suptitle(f"One recorded stride, MuJoCo (from the run's log): {what}", fontsize=10)
    fig.savefig(strip, dpi=110)
    plt.close(fig)
    return [gif, strip]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", required=True, help="a run folder with log.parquet")
    parser.add_argument("--out", required=True, help="path without suffix: <out>.gif, <out>_frames.png")
    parser.add_argument("--strides", type=int, default=2, help="strides in the animation")
    args = parser.parse_args(argv)
    try:
        paths = write_pictures(Path(args.run), Path(args.out), strides=args.strides)
    except (FileNotFoundError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
    except Exception as err:  # no OpenGL context (no EGL/OSMesa): say so in one line
        if "gl" in type(err).__name__.lower() or "GL" in str(err) or "EGL" in str(err):
            print(f"error: MuJoCo's offscreen renderer needs EGL or OSMesa here ({err})", file=sys.stderr)
            sys.exit(2)
        raise
    for p in paths:
        print(f"written: {p} ({p.stat().st_size / 1e3:.0f} kB)")


if __name__ == "__main__":
    main()
