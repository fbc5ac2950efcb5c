"""Stage replicates: the configurations the claims read, run again with the replicates' perturbations (the
start phase, the MPC's replanning phase, the mass, a push: pipeline/study/replicates.py) on the sweep's
plant (--plant), into OUT/runs; OUT/replicates.csv (one row per replicate, the sweep's own run the first)
and OUT/intervals.csv (each configuration's 95 % interval of its COT)."""

from __future__ import annotations

from pathlib import Path

from pipeline.stages import report_config, run_stage


def _body(args) -> None:
    import pandas as pd

    from pipeline.report.claims import CLAIMS
    from pipeline.study.config import load_params
    from pipeline.study.replicates import design, intervals, replicate_specs
    from pipeline.study.sweep import aggregate, prune_runs, run_many
    from pipeline.study.tables import read_tables

    defaults, _ = report_config(args.params)
    study = load_params(args.params).plant_study(args.plant)
    runs, strides = read_tables(Path(args.sweep), require_runs=True)
    picks = design(CLAIMS, runs, strides, defaults, study.replicates.near)
    specs = replicate_specs(study, picks, study.replicates)
    out = Path(args.out)
    print(f"replicates: {len(picks)} configurations, {len(specs)} runs beyond the sweep's")
    names = run_many(
        specs,
        out / "runs",
        workers=study.sweep.workers,
        log="none",
        energy_settings=study.energetics,
        launcher=study.sweep.launcher,
    )
    prune_runs(out / "runs", names)
    reps, _ = aggregate(out / "runs", names, study.faithful)
    keys = ["speed", "duty_factor", "phase_shift", "stride_duration"]
    first = runs.merge(pd.DataFrame([{"speed": v, **g} for v, g in picks], columns=keys), on=keys)
    table = pd.concat([first.assign(replicate=0), reps.assign(replicate=1)], ignore_index=True)
    cols = [*keys, "replicate", "run", "status", "median_cot", "reason"]
    table = table[cols].sort_values(keys + ["replicate", "run"]).reset_index(drop=True)
    out.mkdir(parents=True, exist_ok=True)
    table.to_csv(out / "replicates.csv", index=False)
    iv = intervals(table, defaults)
    iv.to_csv(out / "intervals.csv", index=False)
    spread = iv["spread"].max() if len(iv) else float("nan")
    print(f"replicates: {len(iv)} intervals; largest spread between replicates {spread:.1%}; written to {out}")


def main(argv=None) -> None:
    plant = ("--plant", dict(choices=("realistic", "ideal"), default="realistic", help="the sweep's plant"))
    run_stage(__doc__, ["--params", "--sweep", "--out", plant], _body, argv)


if __name__ == "__main__":
    main()
