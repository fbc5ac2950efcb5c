"""Stage sweep: the paper's one-at-a-time sweep, run folders under OUT/runs, tables OUT/{runs,strides}.csv."""

from __future__ import annotations

from pathlib import Path

from omegaconf import OmegaConf

from pipeline.stages import run_stage


def _body(args) -> None:
    from pipeline.study.config import study_from_config
    from pipeline.study.sweep import paper_sweep

    paper_sweep(study_from_config(OmegaConf.load(args.params)), Path(args.out))


def main(argv=None) -> None:
    run_stage(__doc__, ["--params", "--out"], _body, argv)


if __name__ == "__main__":
    main()
