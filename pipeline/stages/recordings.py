"""Stage recordings: Rerun recordings of the Fig. 4 runs (failed runs too: their log ends at the failure)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from pipeline.stages import report_config, run_stage


def _body(args) -> None:
    from pipeline.analysis.sweeps import figure4_runs
    from pipeline.report.recording import record_folder
    from pipeline.study.runs import run_folder

    defaults, sweep = report_config(args.params)
    sweep_dir, out = Path(args.sweep), Path(args.out)
    runs = pd.read_csv(sweep_dir / "runs.csv")
    out.mkdir(parents=True, exist_ok=True)
    v = sweep.power_speed
    for T, row in figure4_runs(runs, defaults, v, sweep.power_stride_durations):
        if row is None:
            print(f"T = {T}: not in the sweep")
            continue
        target = out / f"v{v:g}_T{T:.2f}.rrd"
        try:
            cost = record_folder(run_folder(sweep_dir, row), target)
        except FileNotFoundError as err:
            print(f"T = {T}: {err}")
            continue
        print(f"{target}: {row['status']}, {cost['bytes'] / 1e6:.1f} MB, {cost['seconds']:.1f} s for "
              f"{cost['sim_seconds']:.1f} s simulated")  # fmt: skip


def main(argv=None) -> None:
    run_stage(__doc__, ["--params", "--sweep", "--out"], _body, argv)


if __name__ == "__main__":
    main()
