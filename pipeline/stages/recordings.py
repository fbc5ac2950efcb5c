"""Stage recordings: Rerun recordings of the Fig. 4 runs (failed runs too: their log ends at the failure)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from types import SimpleNamespace as _Sections

import pandas as pd

from controller.gait import BoundingGait
from pipeline.stages import load_sections, run_stage
from pipeline.study.design import SweepSpec


def _args(p) -> None:
    p.add_argument("--params", default="params.yaml")
    p.add_argument("--sweep", required=True)
    p.add_argument("--out", required=True)


def _body(args) -> None:
    from pipeline.analysis.sweeps import find_run
    from pipeline.report.recording import record_folder
    from pipeline.study.runs import run_folder

    study = _Sections(**load_sections(args.params, gait=BoundingGait, sweep=SweepSpec))
    defaults = dataclasses.asdict(study.gait)
    sweep_dir = Path(args.sweep)
    runs = pd.read_csv(sweep_dir / "runs.csv")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    v = study.sweep.power_speed
    for T in study.sweep.power_stride_durations:
        row = find_run(runs, v, {**defaults, "stride_duration": T})
        if row is None:
            print(f"T = {T}: not in the sweep")
            continue
        target = out / f"v{v:g}_T{T:.2f}.rrd"
        try:
            cost = record_folder(run_folder(sweep_dir, row), target)
        except FileNotFoundError as err:
            print(f"T = {T}: {err}")
            continue
        print(
            f"{target}: {row['status']}, {cost['bytes'] / 1e6:.1f} MB, {cost['seconds']:.1f} s for "
            f"{cost['sim_seconds']:.1f} s simulated"
        )


def main(argv=None) -> None:
    run_stage(__doc__, _args, _body, argv)


if __name__ == "__main__":
    main()
