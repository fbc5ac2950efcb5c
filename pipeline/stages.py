"""DVC stage entry points (dvc.yaml): sweep -> figures -> claims.  Each reads params.yaml and writes the
paths given on its command line.

    python -m pipeline.stages sweep   --params params.yaml --out data/sim/paper
    python -m pipeline.stages figures --params params.yaml --sweep data/sim/paper --out reports/figures
    python -m pipeline.stages claims  --params params.yaml --sweep data/sim/paper --out reports/claims.md \
                                      --metrics reports/metrics.json
    python -m pipeline.stages recordings --params params.yaml --sweep data/sim/paper --out reports/recordings
    python -m pipeline.stages aggregate --runs data/sim/runs --out data/sim/adhoc   # any run folders,
                                      # e.g. a Hydra multirun's, into the tables the figures read
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import OmegaConf

from pipeline import claims, feasibility, figures
from pipeline.config import ConfigError, energy_settings_from_config, spec_from_config, sweep_specs_from_config
from pipeline.runs import is_complete, read_log
from pipeline.sweep import aggregate, run_many


def _defaults(cfg) -> dict[str, float]:
    base = spec_from_config(cfg).gait
    return {"duty_factor": base.duty_factor, "phase_shift": base.phase_shift, "stride_duration": base.stride_duration}


def _tables(path: Path, require_runs: bool = False) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(runs, strides) of a table folder; an empty file reads as an empty frame.  With ``require_runs``
    a missing or empty runs.csv is an error that names the file."""

    def read(name: str) -> pd.DataFrame:
        f = path / name
        if not f.exists():
            raise SystemExit(f"error: {f} is missing (run the stage that writes it first)")
        return pd.read_csv(f) if f.stat().st_size > 1 else pd.DataFrame()

    runs, strides = read("runs.csv"), read("strides.csv")
    if require_runs and runs.empty:
        raise SystemExit(f"error: {path / 'runs.csv'} holds no runs")
    return runs, strides


def write_tables(runs: pd.DataFrame, strides: pd.DataFrame, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    runs.to_csv(out / "runs.csv", index=False)
    strides.to_csv(out / "strides.csv", index=False)


def stage_sweep(args) -> None:
    cfg = OmegaConf.load(args.params)
    specs = sweep_specs_from_config(cfg)
    sweep = cfg.sweep
    base = spec_from_config(cfg)
    power_T = [float(x) for x in sweep.power_stride_durations]

    def keep(spec) -> str:
        if sweep.keep_logs in ("all", "none"):
            return "record" if sweep.keep_logs == "all" else "none"
        g, b = spec.gait, base.gait
        same = np.isclose(g.duty_factor, b.duty_factor) and np.isclose(g.phase_shift, b.phase_shift)
        fig4 = (
            np.isclose(spec.speed, float(sweep.power_speed)) and same and np.any(np.isclose(g.stride_duration, power_T))
        )
        default = same and np.isclose(g.stride_duration, b.stride_duration)
        return "record" if (fig4 or default) else "none"

    out = Path(args.out)
    t0 = time.perf_counter()
    names = run_many(
        specs, out / "runs", workers=int(sweep.workers), log=keep, energy_settings=energy_settings_from_config(cfg)
    )
    runs, strides = aggregate(out / "runs", names)
    write_tables(runs, strides, out)
    stale = prune_runs(out / "runs", names)
    if stale:
        print(f"sweep: removed {stale} run folders of an earlier code or configuration from {out / 'runs'}")
    size = sum(p.stat().st_size for n in names for p in (out / "runs" / n).rglob("*") if p.is_file())
    print(
        f"sweep: {len(runs)} runs, {int((runs['status'] == 'ok').sum())} steady, "
        f"{int((runs['status'] != 'ok').sum())} failed; {time.perf_counter() - t0:.0f} s; "
        f"{size / 1e6:.1f} MB in {out / 'runs'} ({size / max(len(runs), 1) / 1e3:.0f} kB per run)"
    )


def prune_runs(root: Path, keep: list[str]) -> int:
    """Remove the complete run folders under ``root`` (the sweep stage's own output) that are not the
    runs ``keep`` of the sweep just finished: runs of an earlier code or configuration (a run's name
    carries its digest), which no table reads.  Returns how many were removed."""
    wanted = set(keep)
    stale = [p for p in root.iterdir() if p.name not in wanted and is_complete(p)]
    for p in stale:
        shutil.rmtree(p)
    return len(stale)


def stage_aggregate(args) -> None:
    root = Path(args.runs)
    names = sorted(p.name for p in root.iterdir() if is_complete(p))
    if not names:
        sys.exit(f"no complete run folders under {root}")
    runs, strides = aggregate(root, names)
    write_tables(runs, strides, Path(args.out))
    print(f"aggregated {len(runs)} runs from {root} into {args.out}")


def _folder(sweep_dir: Path, row: pd.Series) -> Path:
    """A run's folder: the sweep's runs/ (DVC stages) or where an aggregated ad-hoc run lives."""
    local = sweep_dir / "runs" / row["run"]
    if local.exists() or "path" not in row or not isinstance(row["path"], str):
        return local
    return Path(row["path"])


def _find(runs: pd.DataFrame, speed: float, gait: dict[str, float]) -> pd.Series | None:
    sel = np.isclose(runs["speed"], speed)
    for k, v in gait.items():
        sel &= np.isclose(runs[k], v)
    hits = runs[sel]
    return hits.iloc[0] if len(hits) else None


def stage_figures(args) -> None:
    cfg = OmegaConf.load(args.params)
    defaults = _defaults(cfg)
    sweep_dir = Path(args.sweep)
    runs, strides = _tables(sweep_dir, require_runs=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    figures.figure3(runs, strides, out / "fig3_cot.png", defaults)
    power_speed = float(cfg.sweep.power_speed)
    cases = []
    for T in cfg.sweep.power_stride_durations:
        row = _find(runs, power_speed, {**defaults, "stride_duration": float(T)})
        if row is None:
            cases.append((float(T), None, None, "not in the sweep"))
            continue
        path = _folder(sweep_dir, row)
        if row["status"] != "ok" or not (path / "log.parquet").exists():
            cases.append((float(T), None, None, f"{row['status']}: {str(row['reason'])[:60]}"))
            continue
        cases.append((float(T), read_log(path), strides[strides["run"] == row["run"]].reset_index(drop=True), "ok"))
    figures.figure4(cases, power_speed, out / "fig4_power.png")
    row = _find(runs, power_speed, defaults)
    path = _folder(sweep_dir, row) if row is not None else None
    if row is not None and row["status"] == "ok" and (path / "log.parquet").exists():
        default_strides = strides[strides["run"] == row["run"]].reset_index(drop=True)
        figures.figure1(read_log(path), default_strides, out / "fig1_footfall.png")
    else:
        status = "not in the sweep" if row is None else f"{row['status']}: {str(row['reason'])[:70]}"
        figures.figure1(None, None, out / "fig1_footfall.png", status=status)
    print(f"figures written to {out}")


def stage_recordings(args) -> None:
    """Rerun recordings of the Fig. 4 cases (failed runs too: their log ends at the failure)."""
    from pipeline.record import record_folder

    cfg = OmegaConf.load(args.params)
    defaults = _defaults(cfg)
    sweep_dir = Path(args.sweep)
    runs = pd.read_csv(sweep_dir / "runs.csv")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for T in cfg.sweep.power_stride_durations:
        row = _find(runs, float(cfg.sweep.power_speed), {**defaults, "stride_duration": float(T)})
        if row is None:
            print(f"T = {T}: not in the sweep")
            continue
        target = out / f"v{float(cfg.sweep.power_speed):g}_T{float(T):.2f}.rrd"
        try:
            cost = record_folder(_folder(sweep_dir, row), target)
        except FileNotFoundError as err:
            print(f"T = {T}: {err}")
            continue
        print(
            f"{target}: {row['status']}, {cost['bytes'] / 1e6:.1f} MB, {cost['seconds']:.1f} s for "
            f"{cost['sim_seconds']:.1f} s simulated"
        )


def stage_treadmill(args) -> None:
    from pipeline.treadmill import run_treadmill

    cfg = OmegaConf.load(args.params)
    run_treadmill(cfg, Path(args.out), int(cfg.treadmill.workers))


def stage_ingest(args) -> None:
    from pipeline.treadmill import ingest

    runs, strides = ingest([Path(p) for p in args.logs])
    write_tables(runs, strides, Path(args.out))
    counts = runs["status"].value_counts().to_dict() if len(runs) else {}
    print(f"ingested {len(runs)} runs from {', '.join(args.logs)}: {counts}")


def stage_fig5(args) -> None:
    cfg = OmegaConf.load(args.params)
    runs, strides = _tables(Path(args.hardware))
    real = runs[runs.get("source", pd.Series(dtype=str)) == "hardware"] if len(runs) else runs
    use = real if len(real) else runs[runs["status"] != "invalid"] if len(runs) else runs
    label = "hardware logs" if len(real) else "SIMULATED treadmill\n(actuator model; no hardware logs yet)"
    s = strides[strides["run"].isin(use["run"])] if len(strides) else strides
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    figures.figure3(use, s, Path(args.out), _defaults(cfg), title=f"Treadmill COT, 0.5 m/s:\n{label}")
    print(f"Fig. 5 written to {args.out} ({label.splitlines()[0]})")


def stage_claims(args) -> None:
    cfg = OmegaConf.load(args.params)
    defaults = _defaults(cfg)
    sweep_dir = Path(args.sweep)
    runs, strides = _tables(sweep_dir, require_runs=True)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(claims.report(runs, strides, defaults=defaults))
    Path(args.metrics).write_text(json.dumps(claims.metrics(runs, strides, defaults), indent=2) + "\n")
    if args.feasibility:
        Path(args.feasibility).write_text(feasibility.report(runs, strides, defaults))
    if args.hardware:
        hw_runs, hw_strides = _tables(Path(args.hardware))
        with Path(args.out).open("a") as f:
            f.write(claims.hardware_report(hw_runs, hw_strides, runs, strides, defaults))
    print(f"claims written to {args.out}, metrics to {args.metrics}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="pipeline stages")
    sub = parser.add_subparsers(dest="stage", required=True)
    p = sub.add_parser("sweep")
    p.add_argument("--params", default="params.yaml")
    p.add_argument("--out", required=True)
    p = sub.add_parser("treadmill")
    p.add_argument("--params", default="params.yaml")
    p.add_argument("--out", required=True)
    p = sub.add_parser("ingest")
    p.add_argument("--logs", nargs="+", required=True, help="folders holding one recorder/LowState run per subfolder")
    p.add_argument("--out", required=True)
    p = sub.add_parser("fig5")
    p.add_argument("--params", default="params.yaml")
    p.add_argument("--hardware", required=True)
    p.add_argument("--out", required=True)
    p = sub.add_parser("aggregate")
    p.add_argument("--runs", required=True)
    p.add_argument("--out", required=True)
    for name in ("figures", "claims", "recordings"):
        p = sub.add_parser(name)
        p.add_argument("--params", default="params.yaml")
        p.add_argument("--sweep", required=True)
        p.add_argument("--out", required=True)
        if name == "claims":
            p.add_argument("--metrics", required=True)
            p.add_argument("--feasibility", default=None, help="also write the feasibility table here")
            p.add_argument("--hardware", default=None, help="ingested treadmill tables: add the hardware claims")
    args = parser.parse_args(argv)
    try:
        stage = {
            "sweep": stage_sweep,
            "aggregate": stage_aggregate,
            "figures": stage_figures,
            "claims": stage_claims,
            "recordings": stage_recordings,
            "treadmill": stage_treadmill,
            "ingest": stage_ingest,
            "fig5": stage_fig5,
        }[args.stage]
        stage(args)
    except ConfigError as err:
        sys.exit(f"configuration error: {err}")


if __name__ == "__main__":
    main()
