"""A tracked stride, stride by stride: where and when the closed loop leaves its reference.

``python -m pipeline.trajopt.trace --params P --folder F`` runs the solve folder ``F`` of a library
(``OUT/<measure>/<plant>/<gait>/<solve>``) closed loop in MuJoCo with the tracker of ``P``'s
``trajopt.tracking`` (compose one with ``./run params --out P KEY=VALUE ...`` to try other gains), prints
the faithful test's verdict and one row per reference stride, and with ``--csv`` writes the rows.

Per stride k of the reference (from the run's start; frames: world, z up; SI units but where named):

* ``td_<leg>`` / ``lo_<leg>``: the foot's sensed touchdown and lift-off (physics-step contacts, the log's
  ``contact_<leg>``) minus the reference's, in ms, positive late; NaN where none was sensed within a quarter
  stride of the reference's;
* ``pitch_rms`` / ``pitch_max``: the trunk's pitch minus the reference's, deg (RMS and the largest in size,
  signed; positive nose down, the Z-Y-X Euler angle about the trunk's y);
* ``roll_max``, ``z_max`` (cm), ``x_end`` (cm, at the stride's end: positive ahead of the reference);
* ``speed``: the stride's mean forward speed, m/s.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from robot.constants import LEGS

TRACE_COLUMNS = [
    "stride",
    *(f"td_{leg}" for leg in LEGS),
    *(f"lo_{leg}" for leg in LEGS),
    "pitch_rms",
    "pitch_max",
    "roll_max",
    "z_max",
    "x_end",
    "speed",
]  # fmt: skip


def _edges(contact: np.ndarray, t: np.ndarray, rising: bool) -> np.ndarray:
    """The times at which ``contact`` (bool per sample) switches on (``rising``) or off."""
    c = contact.astype(bool)
    idx = np.flatnonzero(c[1:] & ~c[:-1]) + 1 if rising else np.flatnonzero(~c[1:] & c[:-1]) + 1
    return t[idx]


def _nearest(events: np.ndarray, at: float, window: float) -> float:
    """The event of ``events`` nearest ``at`` minus ``at``, or NaN where none lies within ``window``."""
    if not len(events):
        return math.nan
    d = events - at
    i = int(np.argmin(np.abs(d)))
    return float(d[i]) if abs(d[i]) <= window else math.nan


def trace(log: pd.DataFrame, stride, start: float) -> pd.DataFrame:
    """``TRACE_COLUMNS`` per complete reference stride of a closed loop's ``log`` (``track.closed_loop``:
    one row per control tick, its ``t`` from the run's start, which is the reference's time ``start``)."""
    from pipeline.trajopt.track import Reference

    ref = Reference(stride)
    T = ref.T
    if not len(log):
        return pd.DataFrame(columns=TRACE_COLUMNS)
    t = log["t"].to_numpy() + start  # the reference's time of each tick's state
    samples = [ref.at(float(x)) for x in t]
    q = np.array([s.q for s in samples])
    pitch_err = np.degrees(log["pitch"].to_numpy() - q[:, 4])
    roll_err = np.degrees(log["roll"].to_numpy() - q[:, 5])
    z_err = 100.0 * (log["z"].to_numpy() - q[:, 2])
    x_err = 100.0 * (log["x"].to_numpy() - q[:, 0])
    x = log["x"].to_numpy()
    contact = {leg: log[f"contact_{leg}"].to_numpy() > 0.5 for leg in LEGS}
    down = {leg: _edges(contact[leg], t, True) for leg in LEGS}
    up = {leg: _edges(contact[leg], t, False) for leg in LEGS}
    rows = []
    # the strides the log holds whole (a stride's every lift-off and touchdown lies within it, taken modulo T)
    for k in range(math.ceil(t[0] / T - 1e-9), int(t[-1] // T)):
        a, b = k * T, (k + 1) * T
        inside = (t >= a) & (t < b)
        if not inside.any():
            continue
        row: dict = {"stride": k}
        for i, leg in enumerate(LEGS):
            spans = ref.swings[i]
            lift, land = (spans[0][0] % T, spans[0][1] % T) if spans else (math.nan, math.nan)
            row[f"td_{leg}"] = 1000.0 * _nearest(down[leg], a + land, 0.25 * T) if spans else math.nan
            row[f"lo_{leg}"] = 1000.0 * _nearest(up[leg], a + lift, 0.25 * T) if spans else math.nan
        p = pitch_err[inside]
        row["pitch_rms"] = float(np.sqrt(np.mean(p**2)))
        row["pitch_max"] = float(p[np.argmax(np.abs(p))])
        r = roll_err[inside]
        row["roll_max"] = float(r[np.argmax(np.abs(r))])
        z = z_err[inside]
        row["z_max"] = float(z[np.argmax(np.abs(z))])
        row["x_end"] = float(x_err[inside][-1])
        ti = t[inside]
        row["speed"] = float((x[inside][-1] - x[inside][0]) / (ti[-1] - ti[0])) if len(ti) > 1 else math.nan
        rows.append(row)
    return pd.DataFrame(rows, columns=TRACE_COLUMNS)


def main(argv=None) -> None:
    from pipeline.stages import run_stage

    flags = [
        "--params",
        ("--folder", dict(required=True, help="a solve folder: OUT/<measure>/<plant>/<gait>/<solve>")),
        ("--csv", dict(default=None, help="write the trace to this CSV file")),
    ]
    run_stage(__doc__, flags, _body, argv)


def _body(args) -> None:
    from pipeline.study.config import load_params
    from pipeline.trajopt.library import chains, load
    from pipeline.trajopt.track import stride_gait, track
    from robot.model import SceneSettings
    from robot.schema import ConfigError

    study = load_params(args.params)
    folder = Path(args.folder)
    if not folder.is_dir():
        raise ConfigError(f"--folder {folder}: not a folder")
    measure, plant, gait = folder.parts[-4:-1] if len(folder.parts) >= 4 else ("", "", "")
    design = study.trajopt
    every = chains(design, study.actuator, study.ideal_plant.actuator, study.protocol.failure.min_height)
    match = [c for c in every if (c.measure, c.plant, c.gait) == (measure, plant, gait)]
    if not match:
        raise ConfigError(
            f"--folder {folder}: not a solve of this configuration's library (OUT/<measure>/<plant>/<gait>/<solve>; "
            f"measure {measure!r}, plant {plant!r}, gait {gait!r})"
        )
    stride, _ = load(folder, match[0], design)
    settings = design.tracking
    scene = study.scene if study.scene.name == "flat" else SceneSettings(contact=study.scene.contact)
    actuator = study.actuator if plant == "realistic" else study.ideal_plant.actuator
    result = track(stride, settings, study.sim, scene, actuator, study.protocol.failure, study.faithful)
    rows = trace(result.log, stride, 0.5 * float(stride.durations[0]))
    gait_of = stride_gait(stride)
    print(
        f"{gait} {stride.problem.speed:.2f} m/s, T {stride.stride_duration * 1000:.0f} ms, duty "
        + " ".join(f"{d:.3f}" for d in gait_of.duty_factors)
        + f": {result.verdict['status']}"
        + (f" ({result.meta['reason'] or result.verdict['checks']})" if result.verdict["status"] != "faithful" else "")
    )
    with pd.option_context("display.width", 200, "display.max_rows", 500):
        print(rows.round(1).to_string(index=False))
    if args.csv:
        rows.to_csv(args.csv, index=False)


if __name__ == "__main__":
    main(sys.argv[1:])
