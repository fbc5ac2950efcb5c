"""Stage fig5: paper Fig. 5 (treadmill COT against gamma, phi, T) from the ingested hardware tables."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from pipeline.stages import OPTIONS, report_config, run_stage


def _body(args) -> None:
    from pipeline.report.figures import figure3
    from pipeline.study.tables import read_tables

    defaults, _ = report_config(args.params)
    runs, strides = read_tables(Path(args.hardware))
    real = runs[runs.get("source", pd.Series(dtype=str)) == "hardware"] if len(runs) else runs
    use = real if len(real) else runs[~runs["status"].isin(["invalid", "skipped"])] if len(runs) else runs
    label = "hardware logs" if len(real) else "SIMULATED treadmill\n(actuator model; no hardware logs yet)"
    s = strides[strides["run"].isin(use["run"])] if len(strides) else strides
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    if not len(use) or not (~use["status"].isin(["invalid", "skipped"])).any():
        from pipeline.report.figures import message_figure

        label = "no valid treadmill run"
        message_figure(Path(args.out), f"Treadmill COT, 0.5 m/s: {label}", runs)
    else:
        figure3(use, s, Path(args.out), defaults, title=f"Treadmill COT, 0.5 m/s:\n{label}")
    print(f"Fig. 5 written to {args.out} ({label.splitlines()[0]})")


def main(argv=None) -> None:
    run_stage(__doc__, ["--params", ("--hardware", {**OPTIONS["--hardware"], "required": True}), "--out"], _body, argv)


if __name__ == "__main__":
    main()
