"""Does the gait map's order of gaits hold at a finer physics step?  Each gait's optimum in
``reports/gait_map.csv`` at the given speeds, run once (the study's start phase) at the study's physics
step and at ``--step``, on 2 workers; prints each run's verdict and median COT (paper eq. 3), the change,
and the order of the gaits at each step.

    ./run py tools/map_physics_step.py                       # 0.25 ms against 0.5 ms at 0.5, 1.5, 2.5 m/s
    ./run py tools/map_physics_step.py --step 0.000125 --speeds 1.0 2.0

The runs go to ``--out`` (default ``data/sim/physics_step``; read back when complete, like every run
folder).  A check of one point per gait, not a new map: each gait's optimum is the 0.5 ms map's.
"""

from __future__ import annotations

import argparse
from pathlib import Path

# before numpy (pipeline pins OpenBLAS and keys numba's cache)
import pipeline  # noqa: F401

# isort: split
import numpy as np
import pandas as pd


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--step", type=float, default=0.00025, help="the finer physics step, s")
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.5, 1.5, 2.5], help="map speeds, m/s")
    parser.add_argument("--map", default="reports/gait_map.csv", help="the gait map's optima table")
    parser.add_argument("--out", default="data/sim/physics_step")
    args = parser.parse_args(argv)

    from pipeline.optimise.gaitmap import point_of
    from pipeline.optimise.gaits import run_points
    from pipeline.study.config import ConfigError, study_from_config
    from pipeline.study.params import composed

    optima = pd.read_csv(args.map)
    base = study_from_config(composed())
    steps = (base.sim.timestep, args.step)
    rows = []
    for dt in steps:
        try:
            study = study_from_config(composed([f"sim.timestep={dt}"]))
        except ConfigError as err:
            raise SystemExit(f"--step {dt}: {err}") from None
        for speed in args.speeds:
            at = study.gait_map_study(speed)
            here = optima[np.isclose(optima["speed"], speed) & np.isfinite(optima["cot"])]
            if here.empty:
                raise SystemExit(f"--speeds: the map {args.map} has no optimum at {speed:g} m/s")
            for _, r in here.iterrows():
                point = point_of(r.to_dict(), r["gait"], study.gait_map)
                runs, _ = run_points(at, speed, r["gait"], [point], Path(args.out), at.gait_map.workers)
                rows.append(
                    {
                        "step_ms": dt * 1e3,
                        "speed": speed,
                        "gait": r["gait"],
                        "status": runs["status"].iloc[0],
                        "cot": runs["median_cot"].iloc[0],
                    }
                )
    table = pd.DataFrame(rows)
    coarse, fine = (s * 1e3 for s in steps)
    wide = table.pivot_table(index=["speed", "gait"], columns="step_ms", values="cot")
    wide["change %"] = 100 * (wide[fine] / wide[coarse] - 1)
    verdicts = table.pivot_table(index=["speed", "gait"], columns="step_ms", values="status", aggfunc="first")
    print(f"each gait's map optimum, median COT at the {coarse:g} ms and the {fine:g} ms physics step:")
    verdicts.columns = [f"{c:g} ms verdict" for c in verdicts.columns]
    print(pd.concat([wide.round(3), verdicts], axis=1).to_string())
    for speed in args.speeds:
        for step in (coarse, fine):
            order = wide.loc[speed][step].dropna().sort_values()
            print(f"{speed:g} m/s, {step:g} ms: " + " < ".join(f"{g} {c:.3f}" for g, c in order.items()))


if __name__ == "__main__":
    main()
