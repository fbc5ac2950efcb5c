"""Stage claims: the paper's claims beside the sweep (and the hardware tables), the metrics, the feasible region."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from types import SimpleNamespace as _Sections

from controller.gait import BoundingGait
from pipeline.stages import load_sections, run_stage
from pipeline.study.design import SweepSpec


def _args(p) -> None:
    p.add_argument("--params", default="params.yaml")
    p.add_argument("--sweep", required=True)
    p.add_argument("--hardware", default=None, help="ingested treadmill tables: add the hardware claims")
    p.add_argument("--out", required=True)
    p.add_argument("--metrics", required=True)
    p.add_argument("--feasibility", default=None, help="also write the feasible region here")


def _body(args) -> None:
    from pipeline.report import claims, feasibility
    from pipeline.study.tables import read_tables

    defaults = dataclasses.asdict(_Sections(**load_sections(args.params, gait=BoundingGait, sweep=SweepSpec)).gait)
    runs, strides = read_tables(Path(args.sweep), require_runs=True)
    text = claims.report(runs, strides, defaults)
    if args.hardware:
        hw_runs, hw_strides = read_tables(Path(args.hardware))
        text += claims.hardware_report(hw_runs, hw_strides, runs, strides, defaults)
    outputs = [(args.out, text), (args.metrics, json.dumps(claims.metrics(runs, strides, defaults), indent=2) + "\n")]
    if args.feasibility:
        outputs.append((args.feasibility, feasibility.report(runs, strides, defaults)))
    for path, content in outputs:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(content)
    print(f"claims written to {args.out}, metrics to {args.metrics}, feasible region to {args.feasibility}")


def main(argv=None) -> None:
    run_stage(__doc__, _args, _body, argv)


if __name__ == "__main__":
    main()
