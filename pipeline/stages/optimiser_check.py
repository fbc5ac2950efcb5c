"""Stage optimiser_check (gaitmap/dvc.yaml, outside the default pipeline): the map's optimiser against dense
grids (pipeline/optimise/gridcheck.py): each gait of ``gait_map.check_gaits`` at each speed of
``gait_map.check_speeds``, into OUT (run folders, the study journal, grid.csv, best.csv, checkpoints.csv,
seeds.csv; with --map, map_optima.csv: the gait map's own optima against the grids), the report and the
figure."""

from __future__ import annotations

from pathlib import Path

from pipeline.stages import run_stage

FLAGS = [
    "--params",
    "--out",
    ("--report", dict(required=True)),
    ("--figure", dict(required=True)),
    ("--map", dict(default=None, help="the gait map's table (reports/gait_map.csv): its optima against the grids")),
]


def _body(args) -> None:

    from pipeline.optimise import gridcheck
    from pipeline.study.config import load_params
    from pipeline.study.tables import read_map_table

    study = load_params(args.params)
    out = Path(args.out)
    optima = read_map_table(Path(args.map)) if args.map else None  # checked before hours of runs
    check = gridcheck.grid_check(study, out)
    check.grid.to_csv(out / "grid.csv", index=False)
    check.best.to_csv(out / "best.csv", index=False)
    check.checkpoints.to_csv(out / "checkpoints.csv", index=False)
    check.seeds.to_csv(out / "seeds.csv", index=False)
    against = None
    if optima is not None:
        against = gridcheck.map_against_grid(check.best, optima, study.gait_map.measure, study.gait_map.plant)
        against.to_csv(out / "map_optima.csv", index=False)
    Path(args.report).parent.mkdir(parents=True, exist_ok=True)
    Path(args.report).write_text(gridcheck.report(check, study, against))
    Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
    gridcheck.figure(check, study, Path(args.figure), against)
    print(f"optimiser check written to {args.report}, {args.figure}")


def main(argv=None) -> None:
    run_stage(__doc__, FLAGS, _body, argv)


if __name__ == "__main__":
    main()
