"""Stage gait_map (gaitmap/dvc.yaml, outside the default pipeline): every gait of ``gait_map.gaits``
optimised at every speed of ``gait_map.speeds`` (pipeline/optimise/gaitmap.py) into OUT (run folders and
the Optuna journal, so an interrupted map resumes), the tables OUT/optima.csv, OUT/trials.csv,
OUT/slices.csv, OUT/edges.csv (the runs past the search box's edges) and reports/gait_map.csv, the report,
three figures and the metrics."""

from __future__ import annotations

import json
from pathlib import Path

from pipeline.stages import run_stage

FLAGS = [
    "--params",
    "--out",
    "--sweep",
    ("--report", dict(required=True)),
    ("--figures", dict(required=True)),
    ("--metrics", dict(required=True)),
]


def _body(args) -> None:
    import pandas as pd

    from pipeline.optimise.gaitmap import gait_map
    from pipeline.report import gaitmap as report
    from pipeline.study.config import load_params

    study = load_params(args.params)
    out, figures = Path(args.out), Path(args.figures)
    sweep = pd.read_csv(Path(args.sweep) / "runs.csv")
    result = gait_map(study, out, sweep)
    result.optima.to_csv(out / "optima.csv", index=False)
    result.trials.to_csv(out / "trials.csv", index=False)
    result.slices.to_csv(out / "slices.csv", index=False)
    result.edges.to_csv(out / "edges.csv", index=False)
    Path(args.report).parent.mkdir(parents=True, exist_ok=True)
    result.optima.round(5).to_csv(Path(args.report).with_suffix(".csv"), index=False)
    Path(args.report).write_text(
        report.report(
            result.optima,
            result.slices,
            sweep,
            study.gait_map,
            study.sim.control_dt,
            study.controller.swing,
            result.edges,
        )
    )
    figures.mkdir(parents=True, exist_ok=True)
    report.figure_cot(result.optima, sweep, figures / "fig_gait_map.png")
    report.figure_timing(result.optima, figures / "fig_gait_map_timing.png")
    report.figure_slices(result.slices, result.optima, figures / "fig_gait_map_slices.png", study.sim.control_dt)
    Path(args.metrics).write_text(json.dumps(report.metrics(result.optima, sweep, result.edges), indent=2) + "\n")
    print(
        f"gait map ({result.wall_s / 60:.1f} min) written to {args.report}, {figures}/fig_gait_map*.png, {args.metrics}"
    )


def main(argv=None) -> None:
    run_stage(__doc__, FLAGS, _body, argv)


if __name__ == "__main__":
    main()
