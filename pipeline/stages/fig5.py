"""Stage fig5: paper Fig. 5 (treadmill COT against gamma, phi, T) from the ingested hardware tables."""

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
    p.add_argument("--hardware", required=True)
    p.add_argument("--out", required=True)


def _body(args) -> None:
    from pipeline.report.figures import figure3
    from pipeline.study.tables import read_tables

    study = _Sections(**load_sections(args.params, gait=BoundingGait, sweep=SweepSpec))
    runs, strides = read_tables(Path(args.hardware))
    real = runs[runs.get("source", pd.Series(dtype=str)) == "hardware"] if len(runs) else runs
    use = real if len(real) else runs[runs["status"] != "invalid"] if len(runs) else runs
    label = "hardware logs" if len(real) else "SIMULATED treadmill\n(actuator model; no hardware logs yet)"
    s = strides[strides["run"].isin(use["run"])] if len(strides) else strides
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    title = f"Treadmill COT, 0.5 m/s:\n{label}"
    figure3(use, s, Path(args.out), dataclasses.asdict(study.gait), title=title)
    print(f"Fig. 5 written to {args.out} ({label.splitlines()[0]})")


def main(argv=None) -> None:
    run_stage(__doc__, _args, _body, argv)


if __name__ == "__main__":
    main()
