"""Stage recordings: Rerun recordings of the Fig. 4 runs (failed runs too: their log ends at the failure),
``OUT/v<speed>_T<T>.rrd``, and ``OUT/index.json``: what each recording holds (the run, its status, the
digest of the log it was made from), the stage's DVC output.

Why the index and not the recordings are DVC's output: Rerun (0.41) gives every row and chunk of a
recording an ID made of the wall clock and a random number, so no two recordings of the same log are the
same bytes, and a hash of them would change ``dvc.lock`` on every fresh clone's repro.  The index is the
same bytes for the same logs.  A deleted recording is made again by ``.venv/bin/dvc repro -f -s recordings``
or, for any saved run, ``./run py -m pipeline.report.recording --run RUN_FOLDER --out FILE.rrd``.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pandas as pd

from pipeline.stages import report_config, run_stage


def _body(args) -> None:
    from pipeline.analysis.sweeps import figure4_runs
    from pipeline.report.recording import record_folder
    from pipeline.study.runs import run_folder

    defaults, sweep = report_config(args.params)
    sweep_dir, out = Path(args.sweep), Path(args.out)
    runs = pd.read_csv(sweep_dir / "runs.csv")
    out.mkdir(parents=True, exist_ok=True)
    index = []
    v = sweep.power_speed
    for T, row in figure4_runs(runs, defaults, v, sweep.power_stride_durations):
        if row is None:
            print(f"T = {T}: not in the sweep")
            continue
        target = out / f"v{v:g}_T{T:.2f}.rrd"
        folder = run_folder(sweep_dir, row)
        try:
            cost = record_folder(folder, target)
        except FileNotFoundError as err:
            print(f"T = {T}: {err}")
            continue
        log_digest = hashlib.sha256((folder / "log.parquet").read_bytes()).hexdigest()
        index.append(
            {
                "file": target.name,
                "run": row["run"],
                "status": row["status"],
                "log_sha256": log_digest,
                "simulated_s": round(cost["sim_seconds"], 6),
            }
        )
        print(
            f"{target}: {row['status']}, {cost['bytes'] / 1e6:.1f} MB, {cost['seconds']:.1f} s for "
            f"{cost['sim_seconds']:.1f} s simulated"
        )
    (out / "index.json").write_text(json.dumps({"recordings": index}, indent=2, sort_keys=True) + "\n")


def main(argv=None) -> None:
    run_stage(__doc__, ["--params", "--sweep", "--out"], _body, argv)


if __name__ == "__main__":
    main()
