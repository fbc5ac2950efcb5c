"""Stage figures: paper Figs. 3, 4 and 1 from the sweep's tables (and the logs of the runs they show)."""

from __future__ import annotations

from pathlib import Path

from pipeline.stages import report_config, run_stage


def _body(args) -> None:
    from pipeline.report.figures import study_figures
    from pipeline.study.tables import read_tables

    defaults, sweep = report_config(args.params)
    runs, strides = read_tables(Path(args.sweep), require_runs=True)
    fig4 = (sweep.power_speed, sweep.power_stride_durations)
    study_figures(runs, strides, Path(args.sweep), defaults, *fig4, Path(args.out))
    print(f"figures written to {args.out}")


def main(argv=None) -> None:
    run_stage(__doc__, ["--params", "--sweep", "--out"], _body, argv)


if __name__ == "__main__":
    main()
