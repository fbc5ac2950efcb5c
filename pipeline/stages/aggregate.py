"""Aggregate any run folders (e.g. a Hydra multirun's) into the tables the figures read."""

from __future__ import annotations

import sys
from pathlib import Path

from pipeline.stages import run_stage

RUNS = ("--runs", dict(required=True, help="a folder of run folders"))


def _body(args) -> None:
    from pipeline.study.runs import is_complete
    from pipeline.study.sweep import aggregate
    from pipeline.study.tables import write_tables

    root = Path(args.runs)
    names = sorted(p.name for p in root.iterdir() if is_complete(p)) if root.is_dir() else []
    if not names:
        sys.exit(f"no complete run folders under {root}")
    runs, strides = aggregate(root, names)
    write_tables(runs, strides, Path(args.out))
    print(f"aggregated {len(runs)} runs from {root} into {args.out}")


def main(argv=None) -> None:
    run_stage(__doc__, [RUNS, "--out"], _body, argv)


if __name__ == "__main__":
    main()
