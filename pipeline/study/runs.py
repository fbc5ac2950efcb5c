"""One run on disk: a folder named after its configuration, written atomically.

    <out_dir>/<name>/meta.json       status, reason, model and mass, solver counts, the full configuration
    <out_dir>/<name>/timing.json     wall-clock times, total and per part (not in DVC's hashes: .dvcignore)
    <out_dir>/<name>/strides.csv     the measured gait of each recorded stride
    <out_dir>/<name>/energy.csv      energetics of each recorded stride (pipeline/analysis/energetics.py)
    <out_dir>/<name>/log.parquet     the per-tick log (optional; all phases or the recording only)
    <out_dir>/<name>/complete.json   the files above but timing.json, with their sizes: the folder is whole

``name`` is readable (speed and gait) plus a hash of the whole configuration and of the code that computes
a run (``pipeline.RESULT_CODE``), so two configurations never share a folder, the same configuration with the same
code always finds its folder again (sweeps resume by it), and changed code never reuses old results.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

from controller.protocol import PHASES
from pipeline import code_digest
from robot.schema import plain

if TYPE_CHECKING:
    from pipeline.sim.simulate import RunResult, RunSpec

LOG_CHOICES = ("all", "record", "none")


def spec_digest(spec: RunSpec) -> str:
    """Hash of the whole configuration of a run (canonical JSON) and of the code that computes it."""
    text = json.dumps(plain(asdict(spec)), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256((text + code_digest()).encode()).hexdigest()[:10]


def run_name(spec: RunSpec) -> str:
    g = spec.gait
    gait = f"g{g.duty_factor:.2f}_p{g.phase_shift:.2f}_T{g.stride_duration:.3f}"
    pattern = "" if g.pattern == "bound" else f"{g.pattern}_"
    return f"{pattern}v{spec.speed:.2f}_{gait}_{spec_digest(spec)}"


def write_run(
    result: RunResult, out_dir: str | Path, name: str, log: str = "all", energy: pd.DataFrame | None = None
) -> Path:
    """Write ``result`` (and its per-stride ``energy``) to ``out_dir/name`` atomically (a temporary
    folder renamed into place)."""
    if log not in LOG_CHOICES:
        raise ValueError(f"log must be one of {LOG_CHOICES}, got {log!r}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    final = out_dir / name
    tmp = out_dir / f".tmp-{name}-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    meta = {k: v for k, v in result.meta.items() if k not in CLOCKS}
    clocks = {k: v for k, v in result.meta.items() if k in CLOCKS}
    (tmp / "meta.json").write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n")
    result.strides.to_csv(tmp / "strides.csv", index=False)
    if energy is not None:
        energy.to_csv(tmp / "energy.csv", index=False)
    if log != "none":
        frame = result.log
        if log == "record":
            frame = frame[frame["phase"] >= PHASES.index("settle")]
        frame.reset_index(drop=True).to_parquet(tmp / "log.parquet", compression="zstd", index=False)
    # the completeness marker, checked on resume; then the clocks, which it leaves out
    seal(tmp)
    (tmp / TIMING).write_text(json.dumps(clocks, indent=2, sort_keys=True) + "\n")
    if final.exists():
        shutil.rmtree(final)
    os.replace(tmp, final)
    return final


#: written into a run folder after its results: the files and their sizes
MARKER = "complete.json"
#: the run's wall-clock times (``CLOCKS``), apart from its results: they differ from machine to machine and
#: run to run, so they are kept out of ``meta.json``, the completeness marker and DVC's hashes (.dvcignore):
#: the same configuration gives the same run folder, byte for byte, everywhere
TIMING = "timing.json"
CLOCKS = ("wall_time_s", "timing_s")


def seal(folder: Path) -> None:
    """Write the completeness marker of a folder written in full: every file's size and SHA-256."""
    files = {p.name: p.stat().st_size for p in sorted(folder.iterdir())}
    digests = {p.name: _sha256(p) for p in sorted(folder.iterdir())}
    (folder / MARKER).write_text(json.dumps({"files": files, "sha256": digests}, sort_keys=True) + "\n")


def _sha256(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def incomplete(path: str | Path) -> str:
    """Why a run folder is not a complete run ("" if it is): no folder, no completeness marker (a
    folder of an older code or a write that stopped), or a file missing, of another size or with other
    content than written (truncated, corrupted or edited since: its SHA-256).  A marker without the
    files' SHA-256 (an older version's) cannot vouch for their content: that folder is run again."""
    path = Path(path)
    if not path.is_dir():
        return "not run"
    marker = path / MARKER
    if not marker.is_file():
        return f"no {MARKER}"
    try:
        written = json.loads(marker.read_text())
        files, digests = written["files"], written.get("sha256")
    except (ValueError, KeyError, OSError, AttributeError, TypeError):
        return f"{MARKER} unreadable"
    if not isinstance(digests, dict) or set(digests) != set(files):
        return f"{MARKER} holds no SHA-256 of its files (written by an older version)"
    for name, size in files.items():
        f = path / name
        if not f.is_file():
            return f"{name} missing"
        if f.stat().st_size != size:
            return f"{name} is {f.stat().st_size} bytes, {size} were written"
        if _sha256(f) != digests[name]:
            return f"{name} changed since it was written (its SHA-256)"
    return ""


def is_complete(path: str | Path) -> bool:
    """A run folder that was written completely and is intact (``incomplete``)."""
    return not incomplete(path)


def read_meta(path: str | Path) -> dict:
    """The run's ``meta.json`` with its clocks (``timing.json``) where the folder has them (a folder that
    DVC checked out has not: they are not in its hashes; a folder of an older code holds them in meta)."""
    meta = json.loads((Path(path) / "meta.json").read_text())
    timing = Path(path) / TIMING
    if timing.is_file():
        try:
            meta.update(json.loads(timing.read_text()))
        except ValueError:
            pass  # clocks only: a broken timing file loses no result
    return meta


def read_strides(path: str | Path) -> pd.DataFrame:
    try:
        return pd.read_csv(Path(path) / "strides.csv")
    except pd.errors.EmptyDataError:  # a run that failed before recording (older folders had no header)
        return pd.DataFrame()


def read_energy(path: str | Path) -> pd.DataFrame:
    try:
        return pd.read_csv(Path(path) / "energy.csv")
    except (FileNotFoundError, pd.errors.EmptyDataError):
        return pd.DataFrame()


def energy_of(result: RunResult, settings) -> pd.DataFrame:
    """Per-stride energetics of a simulated run (empty if nothing was recorded)."""
    from pipeline.analysis.energetics import STRIDE_ENERGY_COLUMNS, stride_energetics

    if result.log.empty or not len(result.strides):
        return pd.DataFrame(columns=STRIDE_ENERGY_COLUMNS)
    copper = result.meta["actuator"]["copper_coefficient"]
    return stride_energetics(result.log, result.strides, result.meta["total_mass_kg"], copper, settings)


def read_log(path: str | Path) -> pd.DataFrame:
    return pd.read_parquet(Path(path) / "log.parquet")


def summary(result: RunResult, spec: RunSpec, criteria=None) -> str:
    """A few lines a person reads at a glance: the run, its verdict (faithful / unfaithful with the
    checks it missed / failed with the reason), the gait measured against the commanded one."""
    from pipeline.analysis.faithful import FaithfulCriteria, judge

    m, s = result.meta, result.strides
    g = spec.gait
    periodic = g.periodic()
    pattern = "" if g.pattern == "bound" else f"{g.pattern}, "
    lines = [
        f"run: {pattern}v = {spec.speed} m/s, gamma = {g.duty_factor}, phi = {g.phase_shift}, "
        f"T = {g.stride_duration} s  [{m['model']}, {m['total_mass_kg']:.3f} kg, stance law "
        f"{spec.controller.stance_law}]",
    ]
    verdict = judge(
        m["status"],
        s,
        periodic,
        spec.speed,
        m.get("mean_speed"),
        criteria or FaithfulCriteria(),
        spec.protocol.record_strides,
    )
    if verdict["status"] == "failed":
        lines.append(f"verdict: failed ({m['reason']})")
    elif verdict["status"] == "unfaithful":
        lines.append(f"verdict: unfaithful: {verdict['checks']}")
    else:
        lines.append("verdict: faithful (the commanded gait, within the limits)")
    if len(s):
        flights = len(periodic.flight_phases())
        lines += [
            f"strides recorded: {len(s)}, mean speed {m['mean_speed']:.3f} m/s (target {spec.speed})",
            f"measured gait: gamma {verdict['measured_duty_factor']:.3f}, largest phase error "
            f"{verdict['measured_phase_error']:.3f}, T {s['stride_duration'].mean():.4f} s; {flights} flight "
            f"phase(s) as commanded in {verdict['measured_flight_share']:.0%} of the strides",
            f"limits: torque asked at most {verdict['measured_torque_demand']:.1f} N m, joint speed "
            f"{verdict['measured_joint_speed']:.1f} rad/s; stance hip {100 * verdict['measured_hip_height_rms']:.1f} "
            "cm RMS from eq. 2",
            f"trunk: height {m['height_mean_m']:.3f} m (peak to peak {m['height_pp_m'] * 1000:.1f} mm), "
            f"pitch {m['pitch_mean_rad']:+.3f} rad (peak to peak {m['pitch_pp_rad']:.3f} rad)",
        ]
    wall = (
        f" in {m['wall_time_s']:.2f} s wall ({m['sim_time_s'] / max(m['wall_time_s'], 1e-9):.1f}x real time)"
        if "wall_time_s" in m
        else ""
    )
    lines.append(
        f"simulated {m['sim_time_s']:.2f} s{wall}; "
        f"QP failures {m['qp_failures']}/{m['qp_solves']}"
        + (f", MPC failures {m['mpc_failures']}/{m['mpc_solves']}" if m.get("mpc_solves") else "")
    )
    return "\n".join(lines)


def run_folder(sweep_dir: Path, row) -> Path:
    """A run's folder: the sweep's ``runs/`` (DVC stages) or where an aggregated ad-hoc run lives (its
    ``path`` column)."""
    local = Path(sweep_dir) / "runs" / row["run"]
    if local.exists() or "path" not in row or not isinstance(row["path"], str):
        return local
    return Path(row["path"])
