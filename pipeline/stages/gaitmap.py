"""Stage gait_map (gaitmap/dvc.yaml, outside the default pipeline): every gait of ``gait_map.gaits``
optimised at every speed of ``gait_map.speeds`` (pipeline/optimise/gaitmap.py) for ``--measure`` (default
``gait_map.measure``) on ``gait_map.plant`` into OUT (run folders and the Optuna journal, so an interrupted
map resumes), the tables OUT/optima.csv, OUT/trials.csv, OUT/slices.csv, OUT/edges.csv (the runs past the
search box's edges), OUT/local.csv (every optimum against its neighbours), OUT/noise.csv (the searches
from other seeds), OUT/hips.csv (the two cheapest gaits under a level hip reference) and the report's .csv
sibling, the report, three figures named after it and the metrics."""

from __future__ import annotations

import json
from pathlib import Path

from pipeline.stages import run_stage

FLAGS = [
    "--params",
    (
        "--measure",
        dict(
            default=None,
            choices=("cot", "cot_positive", "cot_electrical"),
            help="the COT measure the searches minimise (gait_map.measure unless given)",
        ),
    ),
    "--out",
    "--sweep",
    ("--report", dict(required=True)),
    ("--figures", dict(required=True)),
    ("--metrics", dict(required=True)),
]


def _body(args) -> None:
    import dataclasses

    import pandas as pd

    from pipeline.optimise.gaitmap import gait_map, timing_bands
    from pipeline.report import gaitmap as report
    from pipeline.study.config import load_params

    study = load_params(args.params)
    if args.measure is not None:
        study = dataclasses.replace(study, gait_map=dataclasses.replace(study.gait_map, measure=args.measure))
    out, figures = Path(args.out), Path(args.figures)
    sweep = pd.read_csv(Path(args.sweep) / "runs.csv")
    result = gait_map(study, out, sweep)
    result.optima.to_csv(out / "optima.csv", index=False)
    result.trials.to_csv(out / "trials.csv", index=False)
    result.slices.to_csv(out / "slices.csv", index=False)
    result.edges.to_csv(out / "edges.csv", index=False)
    result.local.to_csv(out / "local.csv", index=False)
    result.noise.to_csv(out / "noise.csv", index=False)
    result.hips.to_csv(out / "hips.csv", index=False)
    Path(args.report).parent.mkdir(parents=True, exist_ok=True)
    result.optima.round(5).to_csv(Path(args.report).with_suffix(".csv"), index=False)
    Path(args.report).write_text(
        report.report(
            result.optima,
            result.slices,
            sweep,
            study.gait_map,
            study.sim.control_dt,
            study.gait_map_study(study.gait_map.speeds[0]).controller.swing,
            result.edges,
            result.local,
            result.noise,
            result.hips,
        )
    )
    figures.mkdir(parents=True, exist_ok=True)
    stem = Path(args.report).stem  # the figures named after the report (gait_map_eq3.md: fig_gait_map_eq3*.png)
    report.figure_cot(result.optima, sweep, figures / f"fig_{stem}.png", study.gait_map)
    bands = timing_bands(result.optima, result.trials, study.sim.control_dt)
    report.figure_timing(result.optima, figures / f"fig_{stem}_timing.png", bands)
    report.figure_slices(result.slices, result.optima, figures / f"fig_{stem}_slices.png", study.sim.control_dt)
    metrics = report.metrics(result.optima, sweep, result.edges, result.local, result.noise, result.hips)
    Path(args.metrics).write_text(json.dumps(metrics, indent=2) + "\n")
    print(
        f"gait map ({result.wall_s / 60:.1f} min) written to {args.report}, {figures}/fig_gait_map*.png, {args.metrics}"
    )


def main(argv=None) -> None:
    run_stage(__doc__, FLAGS, _body, argv)


if __name__ == "__main__":
    main()
