"""Stage claims: the paper's claims beside the sweep (and the hardware tables), the metrics, the feasible region."""

from __future__ import annotations

import json
from pathlib import Path

from pipeline.stages import read_params, report_config, run_stage

EXTRA = [
    ("--metrics", dict(required=True)),
    ("--feasibility", dict(default=None, help="the feasible region")),
    ("--ideal", dict(default=None, help="the study's sweep on ideal torque sources: its claims beside")),
    ("--ideal-replicates", dict(default=None, help="the replicates' intervals of the ideal-plant sweep")),
    ("--paper-law", dict(default=None, help="the paper's law's sweep: its claims beside the study's")),
    ("--replicates", dict(default=None, help="the replicates' intervals (stage replicates)")),
    ("--headline", dict(default=None, help="the headline metrics (json)")),
    ("--measures", dict(default=None, help="the study under each energy measure and plant (markdown; a .csv beside)")),
]


def _body(args) -> None:
    import pandas as pd

    from pipeline.report import claims, feasibility
    from pipeline.study.tables import read_tables

    defaults, sweep = report_config(args.params)
    runs, strides = read_tables(Path(args.sweep), require_runs=True)

    def intervals_of(folder: str | None):
        return pd.read_csv(Path(folder) / "intervals.csv") if folder else None

    intervals = intervals_of(args.replicates)
    studies = {"reference, A1 actuator": (runs, strides, intervals)}
    if args.ideal:
        studies["reference, ideal torques"] = (
            *read_tables(Path(args.ideal), require_runs=True),
            intervals_of(args.ideal_replicates),
        )
    if args.paper_law:
        law_runs, law_strides = read_tables(Path(args.paper_law), require_runs=True)
        studies["paper's law, ideal torques"] = (law_runs, law_strides, None)
    text = claims.report(studies, defaults)
    if args.hardware:
        hw_runs, hw_strides = read_tables(Path(args.hardware))
        text += claims.hardware_report(hw_runs, hw_strides, runs, strides, defaults)
    outputs = [(args.out, text), (args.metrics, json.dumps(claims.metrics(runs, strides, defaults), indent=2) + "\n")]
    if args.headline:
        outputs.append(
            (args.headline, json.dumps(claims.headline(runs, strides, defaults, intervals), indent=2) + "\n")
        )
    if args.feasibility:
        outputs.append((args.feasibility, feasibility.report(runs, strides, defaults)))
    if args.measures:
        from pipeline.analysis.energetics import EnergySettings
        from pipeline.report import measures
        from robot.schema import validate

        data = read_params(args.params)
        regeneration = validate(EnergySettings, data.get("energetics", {}), prefix="energetics.").regeneration
        plants = {"the A1's actuator": studies["reference, A1 actuator"]}
        if args.ideal:
            plants["ideal torque sources"] = studies["reference, ideal torques"]
        outputs.append((args.measures, measures.report(plants, defaults, sweep.speeds, regeneration)))
        csv = Path(args.measures).with_suffix(".csv")
        outputs.append((csv, measures.default_gait(plants, defaults).to_csv(index=False)))
    for path, content in outputs:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(content)
    print(
        f"claims written to {args.out}, metrics to {args.metrics}"
        + (f", feasible region to {args.feasibility}" if args.feasibility else "")
    )


def main(argv=None) -> None:
    run_stage(__doc__, ["--params", "--sweep", "--hardware", "--out", *EXTRA], _body, argv)


if __name__ == "__main__":
    main()
