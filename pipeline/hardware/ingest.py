"""Ingestion: every recorder run (real or simulated) under the given folders into the tables the figures and
claims read, through the same gait measurement and energetics as simulation.  Never imports the simulator.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from controller.gait import Gait
from pipeline.analysis.energetics import EnergySettings, stride_energetics
from pipeline.analysis.faithful import FaithfulCriteria, judge
from pipeline.analysis.gait import measure_gait
from pipeline.hardware.formats import LogError, read_run
from robot.actuator import ActuatorSettings
from robot.constants import LEGS

#: a stride's odometry distance may differ from the belt's travel by this share before its COT is invalid
ODOMETRY_TOLERANCE = 0.25

#: the electrical energy of a hardware log is counted with the A1 motor's copper loss (robot.actuator)
A1_COPPER = ActuatorSettings().copper_coefficient


def check_odometry(energy: pd.DataFrame, belt_speed: float, x_source: str) -> pd.DataFrame:
    """The strides whose odometry distance (the leg odometry's travel relative to the belt) disagrees with
    the belt's travel over the stride by more than ``ODOMETRY_TOLERANCE`` made invalid with the reason (a
    stalled estimator gives a distance near 0 and a COT of 1e15); nothing to check without odometry."""
    if not x_source.startswith("odometry") or belt_speed <= 0:
        return energy
    e = energy.copy()
    belt = belt_speed * e["duration"]
    off = (e["distance"] / belt - 1.0).abs() > ODOMETRY_TOLERANCE
    bad = off & e["valid"].astype(bool)
    e.loc[bad, "valid"] = False
    e.loc[bad, "cot"] = np.nan
    e.loc[bad, "note"] = [
        f"odometry {d:.3f} m over the stride, the belt {b:.3f} m: differ by more than {ODOMETRY_TOLERANCE:.0%}"
        for d, b in zip(e.loc[bad, "distance"], belt[bad], strict=True)
    ]
    return e


def entries(root: Path) -> list[tuple[Path, str]]:
    """Every entry under ``root``, each with "" (a run folder to read) or why it is not read: a link that
    leaves the root (or dangles), a folder or file inside a run that links out of it, a hidden entry, a
    stray file, a folder without a sidecar.  The keep file of an empty root (``.gitkeep``) is not listed."""
    top = root.resolve()
    out = []
    for path in sorted(root.iterdir()):
        if path.name == ".gitkeep":
            continue
        if path.is_symlink():
            target = path.resolve()
            if not target.exists():
                out.append((path, "a dangling link"))
                continue
            if not target.is_relative_to(top):
                out.append((path, f"a link out of the logs root (to {target}): refused"))
                continue
        if path.name.startswith("."):
            out.append((path, "skipped: a hidden entry"))
        elif not path.is_dir():
            out.append((path, "skipped: a file, not a run folder"))
        elif not (path / "run.yaml").exists():
            out.append((path, "a folder without a run.yaml sidecar"))
        else:
            leaving = [f for f in sorted(path.rglob("*")) if f.is_symlink() and not f.resolve().is_relative_to(top)]
            out.append((path, f"{leaving[0].name} links out of the logs root: refused" if leaving else ""))
    return out


def ingest(roots: list[Path], criteria: FaithfulCriteria | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Every run directory (one with a run.yaml) under ``roots`` -> (runs, strides) tables.  Every entry is
    a row (``entries``): a log that does not validate, or an entry that is not a run, is "invalid" or
    "skipped" with the reason (never dropped); two runs with one ID are an error; a valid
    one's status is its verdict (``pipeline.analysis.faithful``: the gait measured from the foot-force
    contacts against the sidecar's, the speed; faithful, unfaithful with the missed checks, or failed)."""
    criteria = criteria or FaithfulCriteria()
    runs, strides = [], []
    missing = [str(r) for r in roots if not r.is_dir()]
    if missing:
        raise LogError(f"no such log folder: {', '.join(missing)}")
    seen: dict[str, Path] = {}
    for root in roots:
        for path, why in entries(root):
            row = {"run": f"{root.name}/{path.name}", "path": str(path)}
            if why:  # not a run: listed with the reason, never silently passed over
                runs.append(
                    {
                        **row,
                        "status": "skipped" if why.startswith("skipped") else "invalid",
                        "reason": why,
                        "source": "unknown",
                    }
                )
                if not why.startswith("skipped"):
                    print(f"invalid log: {path}: {why}")
                continue
            if row["run"] in seen:
                raise LogError(f"two runs have the ID {row['run']}: {seen[row['run']]} and {path} (rename a root)")
            seen[row["run"]] = path
            try:
                table, side = read_run(path)
            except LogError as err:
                runs.append({**row, "status": "invalid", "reason": str(err), "source": "unknown"})
                print(f"invalid log: {err}")
                continue
            row.update(
                speed=side.belt_speed,
                duty_factor=side.duty_factor,
                phase_shift=side.phase_shift,
                stride_duration=side.stride_duration,
                source=side.source,
                mass_kg=side.mass_kg,
                x_source=table.attrs.get("x_source", ""),
            )
            ok = side.status == "ok"
            row.update(status="ok" if ok else "failed", reason="" if ok else side.status)
            if ok:
                contact = np.column_stack([table[f"contact_{leg}"].to_numpy() for leg in LEGS])
                s = measure_gait(table["t"].to_numpy(), contact)
                e = stride_energetics(table, s, side.mass_kg, A1_COPPER, EnergySettings())
                e = check_odometry(e, side.belt_speed, table.attrs.get("x_source", ""))
                s = pd.concat([s, e.drop(columns=["t_start", "t_end"])], axis=1)
                s = s.assign(
                    run=row["run"],
                    speed=side.belt_speed,
                    source=side.source,
                    cmd_duty_factor=side.duty_factor,
                    cmd_phase_shift=side.phase_shift,
                    cmd_stride_duration=side.stride_duration,
                )
                strides.append(s)
                row["recorded_strides"] = len(s)
                valid = e["valid"].astype(bool)
                mean_speed = (
                    float(e.loc[valid, "distance"].sum() / e.loc[valid, "duration"].sum()) if valid.any() else None
                )
                gait = Gait(side.duty_factor, side.phase_shift, side.stride_duration).periodic()
                verdict = judge("ok", s, gait, side.belt_speed, mean_speed, criteria, len(s))
                row.update(status=verdict["status"], reason=verdict["checks"], mean_speed=mean_speed)
                row.update({k: v for k, v in verdict.items() if k.startswith("measured_")})
                row["median_cot"] = float(e.loc[valid, "cot"].median()) if valid.any() else np.nan
            runs.append(row)
    return pd.DataFrame(runs), (pd.concat(strides, ignore_index=True) if strides else pd.DataFrame())
