"""A sweep's aggregated tables on disk: ``runs.csv`` (one row per run) and ``strides.csv`` (one per stride)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd


def write_tables(runs: pd.DataFrame, strides: pd.DataFrame, out: Path) -> None:
    """A sweep's aggregated tables: ``out/runs.csv`` and ``out/strides.csv``."""
    out.mkdir(parents=True, exist_ok=True)
    runs.to_csv(out / "runs.csv", index=False)
    strides.to_csv(out / "strides.csv", index=False)


def read_tables(path: Path, require_runs: bool = False) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(runs, strides) of a table folder; an empty file reads as an empty frame.  A missing file, or with
    ``require_runs`` an empty runs.csv, is an error that names the file."""

    def read(name: str) -> pd.DataFrame:
        f = path / name
        if not f.exists():
            raise SystemExit(f"error: {f} is missing (run the stage that writes it first)")
        return pd.read_csv(f) if f.stat().st_size > 1 else pd.DataFrame()

    runs, strides = read("runs.csv"), read("strides.csv")
    if require_runs and runs.empty:
        raise SystemExit(f"error: {path / 'runs.csv'} holds no runs")
    return runs, strides
