"""Stage trajectory_library (trajopt/dvc.yaml, outside the default pipeline): every gait of
``trajopt.gaits`` solved at every speed of ``trajopt.speeds`` for every measure of ``trajopt.measures``
(pipeline/trajopt/library.py) into OUT (a folder per solve, so an interrupted library resumes), the tables
OUT/solves.csv (every solve of both passes), OUT/library.csv (per gait, measure and speed the stride
kept), OUT/smoothing.csv (the smoothing's effect), OUT/tracking.csv (the kept strides of
``trajopt.tracking`` run closed loop in MuJoCo, pipeline/trajopt/track.py) and OUT/timing.csv
(wall-clock solve times: these differ from machine to machine and are kept out of the report), the report
and its figure, and with --map-figure the gait map's COT figure with each gait's trajectory optimum."""

from __future__ import annotations

from pathlib import Path

from pipeline.stages import run_stage

FLAGS = [
    "--params",
    "--out",
    ("--map", dict(default=None, help="the gait map's table (reports/gait_map.csv), for the controller's optima")),
    ("--report", dict(required=True)),
    ("--figure", dict(required=True)),
    (
        "--map-figure",
        dict(default=None, help="the gait map's COT figure with each gait's trajectory optimum, where --map is given"),
    ),
    (
        "--collect",
        dict(action="store_true", help="solve nothing: tabulate and report the solves OUT already holds"),
    ),
]


def _body(args) -> None:

    from pipeline.report import trajopt as report
    from pipeline.study.config import load_params
    from pipeline.study.tables import read_map_table
    from pipeline.trajopt.run import build_library
    from pipeline.trajopt.track import track_library

    study = load_params(args.params)
    out = Path(args.out)
    result = build_library(study, out, collect=args.collect)
    result.solves.to_csv(out / "solves.csv", index=False)
    result.library.to_csv(out / "library.csv", index=False)
    result.smoothing.to_csv(out / "smoothing.csv", index=False)
    result.timing.to_csv(out / "timing.csv", index=False)
    tracking = track_library(study, result.library, out)
    tracking.to_csv(out / "tracking.csv", index=False)
    gait_map = read_map_table(Path(args.map)) if args.map and Path(args.map).is_file() else None
    Path(args.report).parent.mkdir(parents=True, exist_ok=True)
    Path(args.report).write_text(report.report(result.library, result.smoothing, study.trajopt, gait_map, tracking))
    report.figure(result.library, gait_map, Path(args.figure), tracking)
    if gait_map is not None and args.map_figure:
        report.map_figure(result.library, gait_map, study.gait_map, Path(args.map_figure))
    print(report.summary(result.library), flush=True)


def main(argv=None) -> None:
    run_stage(__doc__, FLAGS, _body, argv)


if __name__ == "__main__":
    main()
