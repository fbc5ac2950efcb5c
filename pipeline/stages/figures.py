"""Stage figures: paper Figs. 3, 4 and 1 from the sweep's tables (and the logs of the runs they show)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from types import SimpleNamespace as _Sections

from controller.gait import BoundingGait
from pipeline.stages import load_sections, run_stage
from pipeline.study.design import SweepSpec


def _args(p) -> None:
    p.add_argument("--params", default="params.yaml")
    p.add_argument("--sweep", required=True)
    p.add_argument("--out", required=True)


def _body(args) -> None:
    from pipeline.report.figures import study_figures
    from pipeline.study.tables import read_tables

    study = _Sections(**load_sections(args.params, gait=BoundingGait, sweep=SweepSpec))
    runs, strides = read_tables(Path(args.sweep), require_runs=True)
    defaults = dataclasses.asdict(study.gait)
    sw = study.sweep
    study_figures(runs, strides, Path(args.sweep), defaults, sw.power_speed, sw.power_stride_durations, Path(args.out))
    print(f"figures written to {args.out}")


def main(argv=None) -> None:
    run_stage(__doc__, _args, _body, argv)


if __name__ == "__main__":
    main()
