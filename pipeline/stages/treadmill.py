"""Stage treadmill: the paper's hardware sweeps simulated on a treadmill, written in the recorder format."""

from __future__ import annotations

from pathlib import Path

from omegaconf import OmegaConf

from pipeline.stages import run_stage


def _body(args) -> None:
    from pipeline.hardware.treadmill import run_treadmill

    cfg = OmegaConf.load(args.params)
    run_treadmill(cfg, Path(args.out), int(cfg.treadmill.workers))


def main(argv=None) -> None:
    run_stage(__doc__, ["--params", "--out"], _body, argv)


if __name__ == "__main__":
    main()
