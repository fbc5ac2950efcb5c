"""Stage sweep: the paper's one-at-a-time sweep, run folders under OUT/runs, tables OUT/{runs,strides}.csv.

--study main         the study's controller (params.yaml's controller: the reference controller) on the
                     A1's actuator (params.yaml's actuator)
--study ideal        the same controller on the paper's plant, ideal torque sources (params.yaml's ideal_plant)
--study paper_law    the paper's stance law (params.yaml's paper_law), ramped on the authors' gait, on the
                     paper's plant
"""

from __future__ import annotations

from pathlib import Path

from pipeline.stages import run_stage

STUDY = (
    "--study",
    dict(choices=("main", "ideal", "paper_law"), default="main", help="whose controller, on which plant"),
)


def _body(args) -> None:
    from pipeline.study.config import load_params
    from pipeline.study.sweep import paper_sweep

    study = load_params(args.params)
    if args.study == "paper_law":
        study = study.paper_law_study()
    elif args.study == "ideal":
        study = study.plant_study("ideal")
    paper_sweep(study, Path(args.out))


def main(argv=None) -> None:
    run_stage(__doc__, ["--params", "--out", STUDY], _body, argv)


if __name__ == "__main__":
    main()
