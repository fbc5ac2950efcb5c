"""A sweep's aggregated tables on disk: ``runs.csv`` (one row per run) and ``strides.csv`` (one per stride)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from robot.schema import ConfigError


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


#: the columns of the gait map's table (reports/gait_map.csv) every reader needs, and those that are numbers
MAP_COLUMNS = (
    "gait",
    "speed",
    "measure",
    "plant",
    "duty_factor",
    "stride_ticks",
    "cot",
    "cot_low",
    "cot_high",
    "robust",
)
MAP_NUMBERS = ("speed", "duty_factor", "stride_ticks", "cot", "cot_low", "cot_high")


def read_map_table(path: Path) -> pd.DataFrame:
    """The gait map's optima table (the optimiser check, the sensitivity study and the trajectory library
    read it), checked before it is believed: a missing or unreadable file, a column every reader needs
    missing, or one of its numbers not a number is one line naming the file."""
    try:
        table = pd.read_csv(path)
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file (the gait map's table, from gaitmap/dvc.yaml)") from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as err:
        reason = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise ConfigError(f"{path}: not a CSV table ({reason})") from None
    missing = [c for c in MAP_COLUMNS if c not in table.columns]
    if missing:
        raise ConfigError(f"{path}: not the gait map's table, it lacks the column(s) {', '.join(missing)}")
    for column in MAP_NUMBERS:
        values = pd.to_numeric(table[column], errors="coerce")
        bad = table.index[values.isna() & table[column].notna()]
        if len(bad):
            raise ConfigError(f"{path}:{int(bad[0]) + 2}: {column} {table[column].iloc[bad[0]]!r} is not a number")
    return table
