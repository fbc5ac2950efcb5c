"""Stage sensitivity (sensitivity/dvc.yaml, outside the default pipeline): every factor level of
pipeline/study/sensitivity.py run into OUT/<level>/, the table OUT/sensitivity.csv, the report and the
figure."""

from __future__ import annotations

from pathlib import Path

from pipeline.stages import report_config, run_stage

FLAGS = [
    "--params",
    "--out",
    ("--report", dict(required=True)),
    ("--figure", dict(required=True)),
    ("--map", dict(default=None, help="the gait map's optima (reports/gait_map.csv): their ranking re-run per level")),
]


def slug(level: str) -> str:
    """A folder name for a factor level ("robot mass +10 %" -> "robot_mass_plus10pct")."""
    text = level.replace("+", "plus").replace("-", "minus").replace("%", "pct").replace("'", "")
    return "_".join("".join(ch if ch.isalnum() or ch == "." else " " for ch in text).split())


def _body(args) -> None:
    import pandas as pd

    from pipeline.report import sensitivity as report
    from pipeline.study.config import load_params
    from pipeline.study.sensitivity import (
        FACTORS,
        MEASURE_LEVELS,
        RANKING_LEVELS,
        design,
        level_study,
        ranking_picks,
        ranking_specs,
    )
    from pipeline.study.sweep import paper_sweep
    from pipeline.study.tables import read_map_table

    defaults, _ = report_config(args.params)
    study = load_params(args.params)
    out = Path(args.out)
    levels = {}
    for level in FACTORS:
        changed = level_study(study, level)
        print(f"sensitivity: {level}")
        levels[level] = paper_sweep(changed, out / slug(level), design(changed))
    tables = {}
    for measure in ("cot", "cot_electrical"):
        table = report.summarise(levels, defaults, measure=measure)
        extra = [
            report.measure_row(*levels["baseline"], defaults, name, column, measure)
            for name, column in MEASURE_LEVELS.items()
        ]
        tables[measure] = pd.concat([table, pd.DataFrame(extra)], ignore_index=True)
        tables[measure].to_csv(out / f"sensitivity_{measure}.csv", index=False)
    ranking = None
    if args.map:
        picks = ranking_picks(read_map_table(Path(args.map)))
        results = {}
        for level in RANKING_LEVELS:
            print(f"sensitivity, the gait map's ranking: {level}")
            changed = level_study(study, level)
            results[level] = paper_sweep(changed, out / "ranking" / slug(level), ranking_specs(changed, picks))
        ranking = report.ranking(picks, results)
        ranking.to_csv(out / "ranking.csv", index=False)
    Path(args.report).parent.mkdir(parents=True, exist_ok=True)
    Path(args.report).write_text(report.report(tables, ranking))
    Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
    report.figure(tables["cot"], Path(args.figure))
    print(f"sensitivity written to {args.report}, {args.figure}, {out}/sensitivity_*.csv")


def main(argv=None) -> None:
    run_stage(__doc__, FLAGS, _body, argv)


if __name__ == "__main__":
    main()
