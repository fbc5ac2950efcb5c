"""Stage faithful: the faithful / unfaithful / failed map of the paper's grid for the study's controller
on both plants and the paper's stance law, the default gait and other gaits measured, the paper's law diagnosed
(pipeline/report/faithful_map.py), into OUT (markdown) and OUT's .csv sibling (every run's verdict)."""

from __future__ import annotations

from pathlib import Path

from pipeline.stages import report_config, run_stage

FLAGS = [
    "--params",
    "--sweep",
    "--out",
    ("--ideal", dict(required=True, help="the study's sweep on ideal torque sources (stage sweep --study ideal)")),
    ("--paper-law", dict(required=True, help="the paper's law sweep (stage sweep --study paper_law)")),
    ("--changes", dict(required=True, help="the changes' sweeps (stage paper_law_changes)")),
    ("--gaits", dict(required=True, help="the other gaits (stage gaits)")),
    ("--figure", dict(default=None, help="the map as a chart (png)")),
]


def _body(args) -> None:
    import pandas as pd

    from pipeline.report.faithful_map import map_figure, report
    from pipeline.stages.paper_law_changes import slug
    from pipeline.study.config import PAPER_LAW_CHANGES, load_params
    from pipeline.study.tables import read_tables

    defaults, _ = report_config(args.params)
    study = load_params(args.params)
    main, _ = read_tables(Path(args.sweep), require_runs=True)
    ideal, _ = read_tables(Path(args.ideal), require_runs=True)
    paper_law, _ = read_tables(Path(args.paper_law), require_runs=True)
    gaits, _ = read_tables(Path(args.gaits), require_runs=True)
    changes = {}
    for name, (what, _) in PAPER_LAW_CHANGES.items():
        runs, _ = read_tables(Path(args.changes) / slug(name), require_runs=True)
        changes[name] = (what, runs)
    kp_z = study.paper_law.controller.pd.early_stance.kp_position[2]
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(report(main, ideal, paper_law, changes, gaits, defaults, kp_z))
    cols = ["speed", "duty_factor", "phase_shift", "stride_duration", "status", "reason"]
    table = pd.concat(
        [
            main[cols].assign(controller="study", plant="A1 actuator"),
            ideal[cols].assign(controller="study", plant="ideal"),
            paper_law[cols].assign(controller="paper's law", plant="ideal"),
        ]
    )
    table.to_csv(out.with_suffix(".csv"), index=False)
    if args.figure:
        Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
        studies = {"reference, A1 actuator": main, "reference, ideal": ideal, "paper's law, ideal": paper_law}
        map_figure(studies, defaults, Path(args.figure))
    print(f"faithful map written to {out} and {out.with_suffix('.csv')}")


def main(argv=None) -> None:
    run_stage(__doc__, FLAGS, _body, argv)


if __name__ == "__main__":
    main()
