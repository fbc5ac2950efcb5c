"""Record a saved run (a folder written by pipeline/runs.py, with its log) to a Rerun .rrd file.

python -m pipeline.record --run data/sim/runs/<name> --out reports/recordings/<name>.rrd
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pipeline.recording import record
from pipeline.runs import read_energy, read_log, read_meta, read_strides


def record_folder(run: Path, out: Path) -> dict:
    if not (run / "log.parquet").exists():
        raise FileNotFoundError(f"{run} has no log.parquet: rerun it with run.save_log=true (or sweep.keep_logs=all)")
    return record(read_log(run), read_meta(run), read_strides(run), read_energy(run), out, name=run.name)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", required=True, type=Path)
    parser.add_argument("--out", required=True, type=Path)
    args = parser.parse_args(argv)
    try:
        cost = record_folder(args.run, args.out)
    except FileNotFoundError as err:
        sys.exit(str(err))
    per = cost["sim_seconds"]
    print(
        f"recorded {args.out}: {cost['bytes'] / 1e6:.1f} MB, {cost['seconds']:.1f} s for {per:.1f} s simulated "
        f"({cost['bytes'] / 1e6 / per:.2f} MB and {cost['seconds'] / per:.2f} s per simulated second)"
    )


if __name__ == "__main__":
    main()
