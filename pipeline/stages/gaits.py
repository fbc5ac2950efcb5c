"""Stage gaits: other gaits on the study's controller (params.yaml's gait_check: a pronk, a trot, a
pace and a gallop at 1.0 m/s), run folders under OUT/runs, tables OUT/{runs,strides}.csv."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from pipeline.stages import run_stage


def _body(args) -> None:
    from pipeline.study.config import load_params
    from pipeline.study.sweep import paper_sweep

    study = load_params(args.params)
    check = study.gait_check
    specs = [dataclasses.replace(study.run_spec(), speed=check.speed, gait=g) for g in check.gaits]
    paper_sweep(study, Path(args.out), specs)


def main(argv=None) -> None:
    run_stage(__doc__, ["--params", "--out"], _body, argv)


if __name__ == "__main__":
    main()
