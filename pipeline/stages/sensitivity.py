"""Stage sensitivity (sensitivity/dvc.yaml, outside the default pipeline): every factor level of
pipeline/study/sensitivity.py run into OUT/<level>/, the table OUT/sensitivity.csv, the report and the
figure."""

from __future__ import annotations

from pathlib import Path

from pipeline.stages import report_config, run_stage

FLAGS = ["--params", "--out", ("--report", dict(required=True)), ("--figure", dict(required=True))]


def slug(level: str) -> str:
    """A folder name for a factor level ("robot mass +10 %" -> "robot_mass_plus10pct")."""
    text = level.replace("+", "plus").replace("-", "minus").replace("%", "pct").replace("'", "")
    return "_".join("".join(ch if ch.isalnum() or ch == "." else " " for ch in text).split())


def _body(args) -> None:
    import pandas as pd
    from omegaconf import OmegaConf

    from pipeline.report import sensitivity as report
    from pipeline.study.config import study_from_config
    from pipeline.study.sensitivity import FACTORS, design, level_study
    from pipeline.study.sweep import paper_sweep

    defaults, _ = report_config(args.params)
    study = study_from_config(OmegaConf.load(args.params))
    levels = {}
    for level in FACTORS:
        changed = level_study(study, level)
        print(f"sensitivity: {level}")
        levels[level] = paper_sweep(changed, Path(args.out) / slug(level), design(changed))
    table = report.summarise(levels, defaults)
    table = pd.concat([table, pd.DataFrame([report.estimator_row(*levels["baseline"], defaults)])], ignore_index=True)
    out = Path(args.out)
    table.to_csv(out / "sensitivity.csv", index=False)
    Path(args.report).parent.mkdir(parents=True, exist_ok=True)
    Path(args.report).write_text(report.report(table))
    Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
    report.figure(table, Path(args.figure))
    print(f"sensitivity written to {args.report}, {args.figure}, {out / 'sensitivity.csv'}")


def main(argv=None) -> None:
    run_stage(__doc__, FLAGS, _body, argv)


if __name__ == "__main__":
    main()
