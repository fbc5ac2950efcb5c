"""Treadmill and hardware logs: the authors' recorder format (docs/sources.md, "Recorder format"), a sidecar
with what the format does not carry, and a one-row-per-tick CSV of the robot's LowState.

Recorder format: a run is a directory of plain-text files, one per scalar signal, one value per line, one
line per control tick (500 Hz nominal), no header or time column.  Files read here:

=================  ==========================================  =====================
file               content                                     unit
=================  ==========================================  =====================
q0 .. q11          measured joint angle (joint order FR, FL,   rad
                   RR, RL x hip, thigh, calf)
dq0 .. dq11        measured joint velocity                     rad/s
tauM0 .. tauM11    the motor's torque estimate (tauEst)        N m
posTorso0          estimated forward position (leg odometry:   m
                   on a treadmill it includes the belt travel)
posTorso1, 2       pitch, height                               rad, m
posTorso7          estimated forward speed                     m/s
desPosTorso7       commanded forward speed                     m/s
simforceFeetGlobal2, 5, 8, 11   foot-force counts FR, FL, RR,  counts (uint16 casts;
                   RL                                          wrapped values zeroed)
=================  ==========================================  =====================

q*, dq* and tauM* are required; the others are optional (``desPosTorso8`` is opened but never written by
the recorder: an empty file there is expected, anywhere else it is an error).

Sidecar ``run.yaml`` (required): ``format: recorder-1``, ``source`` (hardware | simulated), ``robot``,
``mass_kg``, ``belt_speed`` (m/s), ``gait`` {duty_factor, phase_shift, stride_duration}, ``date`` (ISO),
``dt`` (s per line, 0.002), optional ``contact_threshold`` (foot-force counts; default 20), ``notes``.

LowState CSV (one file ``lowstate.csv`` beside ``run.yaml``): a header line and one row per tick with
``tick`` (microseconds), ``q_<joint>``, ``dq_<joint>``, ``tauEst_<joint>`` for the 12 joints
(``FR_hip`` ... ``RL_calf``), ``footForce_<leg>`` (counts), and optionally ``x``, ``vx``, ``speed_cmd``,
``pitch``, ``z`` (the recorder's posTorso0/7, desPosTorso7, posTorso1/2).

Ingestion never modifies the raw files; every problem raises ``LogError`` naming the file, the line and
what is wrong.  The output table has the column names of the simulation log (``t``, ``x``, ``q_<joint>``,
``qd_<joint>``, ``tau_<joint>``, ``contact_<leg>``, ...) so the same energetics code applies; units are in
``table.attrs["units"]``.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from robot.constants import JOINTS, LEGS, TORQUE_LIMIT, VELOCITY_LIMIT

SIDECAR = "run.yaml"
SIDECAR_REQUIRED = ("format", "source", "robot", "mass_kg", "belt_speed", "gait", "date")
LOWSTATE = "lowstate.csv"
FORMAT = "recorder-1"
SOURCES = ("hardware", "simulated")
WRAP_LIMIT = 10000  # counts above this are wrapped negatives (the recorder zeroes them)
FOOT_FORCE_FILES = {
    "FR": "simforceFeetGlobal2",
    "FL": "simforceFeetGlobal5",
    "RR": "simforceFeetGlobal8",
    "RL": "simforceFeetGlobal11",
}
OPTIONAL = {"x": "posTorso0", "pitch": "posTorso1", "z": "posTorso2", "vx": "posTorso7", "speed_cmd": "desPosTorso7"}
EXPECTED_EMPTY = {"desPosTorso8"}
#: a log is checked against itself (``check_log``): its joint torques within this multiple of the A1's
#: ``TORQUE_LIMIT``, joint speeds within this multiple of its ``VELOCITY_LIMIT`` (beyond them a sample is
#: not a measurement) and angles within a turn; the sidecar's belt speed against the log's own median
#: commanded speed (within ``COMMAND_TOLERANCE``) and estimated speed (``ESTIMATE_TOLERANCE``: the estimate
#: swings within a stride)
SIGNAL_MULTIPLE = 3.0
COMMAND_TOLERANCE = 0.10
ESTIMATE_TOLERANCE = 0.30
UNITS = {"t": "s", "x": "m", "pitch": "rad", "z": "m", "vx": "m/s", "speed_cmd": "m/s"}
UNITS.update(
    {f"q_{j}": "rad" for j in JOINTS} | {f"qd_{j}": "rad/s" for j in JOINTS} | {f"tau_{j}": "N m" for j in JOINTS}
)
UNITS.update({f"foot_force_{leg}": "counts" for leg in LEGS} | {f"contact_{leg}": "bool" for leg in LEGS})


class LogError(ValueError):
    """A broken log: the message names the file (and line) and the problem."""


@dataclass(frozen=True)
class Sidecar:
    source: str
    robot: str
    mass_kg: float
    belt_speed: float
    duty_factor: float
    phase_shift: float
    stride_duration: float
    date: str
    dt: float = 0.002
    contact_threshold: float = 20.0
    notes: str = ""
    status: str = "ok"  # a simulated run that failed says so ("failed: <reason>"); real runs: "ok"


def read_sidecar(run: Path) -> Sidecar:
    path = Path(run) / SIDECAR
    if not path.is_file():
        raise LogError(
            f"{path}: missing sidecar (the recorder format carries no metadata; required fields: "
            f'{", ".join(SIDECAR_REQUIRED)}; the README\'s "Treadmill logs" has the layout)'
        )
    try:
        data = yaml.safe_load(read_text(path)) or {}
    except yaml.YAMLError as err:
        raise LogError(f"{path}: not valid YAML: {err}") from None
    if not isinstance(data, dict):
        raise LogError(f"{path}: must be a mapping of fields")
    if data.get("format") != FORMAT:
        raise LogError(f"{path}: format must be {FORMAT!r}, got {data.get('format')!r}")
    required = SIDECAR_REQUIRED
    for key in required:
        if key not in data:
            raise LogError(f"{path}: field {key!r} is missing")
    gait = data["gait"]
    if not isinstance(gait, dict) or any(k not in gait for k in ("duty_factor", "phase_shift", "stride_duration")):
        raise LogError(f"{path}: gait must have duty_factor, phase_shift and stride_duration")
    known = set(required) | {"format", "dt", "contact_threshold", "notes", "status"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise LogError(f"{path}: unknown field {unknown[0]!r}")

    def number(key, value, low, high, unit=""):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise LogError(f"{path}: {key} must be a number, got {value!r}")
        if not low < value < high:
            raise LogError(f"{path}: {key} must be in ({low:g}, {high:g}){unit}, got {value!r}")
        return float(value)

    if data["source"] not in SOURCES:
        raise LogError(f"{path}: source must be one of {SOURCES}, got {data['source']!r}")
    side = Sidecar(
        source=data["source"],
        robot=str(data["robot"]),
        mass_kg=number("mass_kg", data["mass_kg"], 0.0, 1000.0, " kg"),
        belt_speed=number("belt_speed", data["belt_speed"], 0.0, 10.0, " m/s"),
        duty_factor=number("gait.duty_factor", gait["duty_factor"], 0.0, 1.0),
        phase_shift=number("gait.phase_shift", gait["phase_shift"], 0.0, 1.0),
        stride_duration=number("gait.stride_duration", gait["stride_duration"], 0.0, 10.0, " s"),
        date=str(data["date"]),
        dt=number("dt", data.get("dt", 0.002), 0.0, 1.0, " s"),
        contact_threshold=number("contact_threshold", data.get("contact_threshold", 20.0), 0.0, 65536.0, " counts"),
        notes=str(data.get("notes", "")),
        status=str(data.get("status", "ok")),
    )
    return side


def write_sidecar(run: Path, side: Sidecar) -> None:
    data = {
        "format": FORMAT,
        "source": side.source,
        "robot": side.robot,
        "mass_kg": side.mass_kg,
        "belt_speed": side.belt_speed,
        "gait": {
            "duty_factor": side.duty_factor,
            "phase_shift": side.phase_shift,
            "stride_duration": side.stride_duration,
        },
        "date": side.date,
        "dt": side.dt,
        "contact_threshold": side.contact_threshold,
        "notes": side.notes,
        "status": side.status,
    }
    (Path(run) / SIDECAR).write_text(yaml.safe_dump(data, sort_keys=False))


def _number(cell: str, where: str) -> float:
    """One finite number from a log cell; otherwise a LogError that says where (file:line[: column])."""
    try:
        v = float(cell)
    except ValueError:
        raise LogError(f"{where}: not a number: {cell!r}") from None
    if not math.isfinite(v):
        raise LogError(f"{where}: non-finite value {cell!r}")
    return v


def read_text(path: Path) -> str:
    """A log file's text (UTF-8); a byte that is not names the file, line and column."""
    data = path.read_bytes()
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        column = err.start - (data.rfind(b"\n", 0, err.start) + 1) + 1
        raise LogError(f"{path}:{line}: not UTF-8 text (byte 0x{data[err.start]:02x} at column {column})") from None


def signal_file(run: Path, name: str) -> Path:
    """The file of signal ``name`` in a recorder run: ``<name>.txt`` as the recorder writes it, or the bare
    ``<name>`` of copies that dropped the extension."""
    for candidate in (run / f"{name}.txt", run / name):
        if candidate.is_file():
            return candidate
    return run / f"{name}.txt"


def read_signal(path: Path) -> np.ndarray:
    """Values of one signal file, one per line; errors name the file and line."""
    if not path.is_file():
        raise LogError(f"{path}: missing signal file")
    text = read_text(path)
    lines = text.splitlines()
    if not lines or not text.strip():
        raise LogError(f"{path}: empty file")
    out = np.empty(len(lines))
    for i, line in enumerate(lines):
        out[i] = _number(line.strip(), f"{path}:{i + 1}")
    return out


def _check_counts(name: str, values: np.ndarray) -> None:
    bad = np.flatnonzero((values > WRAP_LIMIT) | (values < 0))
    if len(bad):
        i = int(bad[0])
        raise LogError(
            f"{name}:{i + 1}: foot-force count {values[i]:g} outside [0, {WRAP_LIMIT}]: a wrapped negative "
            f"int16 (the recorder zeroes values above {WRAP_LIMIT}); the file is not as the recorder writes it"
        )


def check_log(columns: dict[str, np.ndarray], side: Sidecar, origin: str) -> None:
    """A ``LogError`` naming the signal, the sample and both numbers where the log contradicts physics or its
    own sidecar: a torque, joint speed or angle no A1 joint can have (``SIGNAL_MULTIPLE`` of its limits), a
    non-finite sample, or a belt speed its commanded or estimated speed does not bear out."""
    bounds = {"tau": SIGNAL_MULTIPLE * TORQUE_LIMIT, "qd": SIGNAL_MULTIPLE * VELOCITY_LIMIT, "q": 2.0 * np.pi}
    for name, values in columns.items():
        bad = np.flatnonzero(~np.isfinite(values))
        if len(bad):
            raise LogError(f"{origin}: {name} sample {int(bad[0]) + 1} is {values[bad[0]]}, not a number")
        kind = name.split("_")[0]
        if kind in bounds:
            over = np.flatnonzero(np.abs(values) > bounds[kind])
            if len(over):
                i = int(over[0])
                raise LogError(
                    f"{origin}: {name} sample {i + 1} is {values[i]:g} {UNITS.get(name, '')}, beyond "
                    f"{bounds[kind]:g} (no A1 joint can: not a measurement)"
                )
    half = slice(len(next(iter(columns.values()))) // 2, None)  # after the start, where speed is held
    # the commanded speed says what the belt was set to whatever the robot did; the estimate only where there
    # is no command, and not for a run its sidecar calls failed (a robot that did not hold the speed)
    checks = [("speed_cmd", COMMAND_TOLERANCE)] if "speed_cmd" in columns else []
    if not checks and side.status == "ok":
        checks = [("vx", ESTIMATE_TOLERANCE)]
    for name, tolerance in checks:
        if name in columns:
            own = float(np.median(columns[name][half]))
            if abs(own / side.belt_speed - 1.0) > tolerance:
                raise LogError(
                    f"{origin}: the sidecar's belt_speed {side.belt_speed:g} m/s and the log's own {name} "
                    f"{own:.3g} m/s (median, second half) differ by more than {tolerance:.0%}"
                )


def _table(columns: dict[str, np.ndarray], side: Sidecar, origin: str) -> pd.DataFrame:
    check_log(columns, side, origin)
    n = len(next(iter(columns.values())))
    table = pd.DataFrame({"t": np.arange(n) * side.dt, **columns})
    if "x" not in table:
        # no odometry: the belt's travel is the distance (the body assumed to hold its place on the belt)
        table["x"] = table["t"] * side.belt_speed
        table.attrs["x_source"] = "belt travel (no posTorso0)"
    else:
        table.attrs["x_source"] = "odometry (relative to the belt)"
    for leg in LEGS:
        table[f"contact_{leg}"] = table[f"foot_force_{leg}"] > side.contact_threshold
    table.attrs.update(
        {
            "units": {k: v for k, v in UNITS.items() if k in table},
            "source": side.source,
            "origin": origin,
            "sidecar": side.__dict__,
        }
    )
    return table


def read_recorder(run: str | Path) -> tuple[pd.DataFrame, Sidecar]:
    """Validated, aligned table of a recorder-format run directory, and its sidecar."""
    run = Path(run)
    if not run.is_dir():
        raise LogError(f"{run}: not a directory")
    side = read_sidecar(run)
    columns: dict[str, np.ndarray] = {}
    lengths: dict[str, int] = {}
    for k, j in enumerate(JOINTS):
        for prefix, column in (("q", "q"), ("dq", "qd"), ("tauM", "tau")):
            values = read_signal(signal_file(run, f"{prefix}{k}"))
            columns[f"{column}_{j}"] = values
            lengths[f"{prefix}{k}"] = len(values)
    for leg, name in FOOT_FORCE_FILES.items():
        path = signal_file(run, name)
        if not path.exists():
            raise LogError(f"{path}: missing signal file (foot-force counts of {leg}, needed for the strides)")
        values = read_signal(path)
        _check_counts(str(path), values)
        columns[f"foot_force_{leg}"] = values
        lengths[name] = len(values)
    for column, name in OPTIONAL.items():
        if signal_file(run, name).exists():
            columns[column] = read_signal(signal_file(run, name))
            lengths[name] = len(columns[column])
    for name in EXPECTED_EMPTY:
        path = signal_file(run, name)
        if path.exists() and read_text(path).strip():
            raise LogError(f"{path}: expected empty (the recorder never writes it), has data")
    reference = lengths["q0"]
    for name, n in lengths.items():
        if n != reference:
            raise LogError(
                f"{signal_file(run, name)}: {n} lines, but q0 has {reference}: every signal must have one line per tick"
            )
    return _table(columns, side, f"recorder:{run}"), side


def write_recorder(run: str | Path, table: pd.DataFrame, side: Sidecar) -> None:
    """Write a table (the simulation log's column names) in the recorder format, with its sidecar.
    Values as the recorder writes them: ``std::ofstream`` default formatting, 6 significant digits."""
    run = Path(run)
    run.mkdir(parents=True, exist_ok=True)

    def put(name: str, values) -> None:
        (run / f"{name}.txt").write_text("".join(f"{v:.6g}\n" for v in np.asarray(values, dtype=float)))

    for k, j in enumerate(JOINTS):
        put(f"q{k}", table[f"q_{j}"])
        put(f"dq{k}", table[f"qd_{j}"])
        put(f"tauM{k}", table[f"tau_{j}"])
    for leg, name in FOOT_FORCE_FILES.items():
        counts = np.clip(np.round(table[f"foot_force_{leg}"].to_numpy()), 0, WRAP_LIMIT)
        (run / f"{name}.txt").write_text("".join(f"{int(c)}\n" for c in counts))
    for column, name in OPTIONAL.items():
        if column in table:
            put(name, table[column])
    (run / "desPosTorso8.txt").write_text("")
    write_sidecar(run, side)


def read_lowstate(run: str | Path) -> tuple[pd.DataFrame, Sidecar]:
    """Validated table of a LowState CSV run (``lowstate.csv`` + ``run.yaml``)."""
    run = Path(run)
    side = read_sidecar(run)
    path = run / LOWSTATE
    if not path.is_file():
        raise LogError(f"{path}: missing LowState CSV")
    required = (
        ["tick"] + [f"{p}_{j}" for p in ("q", "dq", "tauEst") for j in JOINTS] + [f"footForce_{leg}" for leg in LEGS]
    )
    optional = ["x", "vx", "speed_cmd", "pitch", "z"]
    with path.open(newline="") as f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration:
            raise LogError(f"{path}: empty file") from None
        missing = [c for c in required if c not in header]
        if missing:
            raise LogError(f"{path}:1: column {missing[0]!r} is missing")
        keep = [c for c in header if c in required or c in optional]
        where = {c: header.index(c) for c in keep}
        rows = []
        for line, row in enumerate(reader, start=2):
            if len(row) != len(header):
                raise LogError(f"{path}:{line}: {len(row)} fields, the header has {len(header)}")
            values = []
            for c in keep:
                values.append(_number(row[where[c]].strip(), f"{path}:{line}: column {c}"))
            rows.append(values)
    if not rows:
        raise LogError(f"{path}: no data rows")
    data = np.array(rows)
    col = {c: data[:, i] for i, c in enumerate(keep)}
    ticks = col["tick"]
    steps = np.diff(ticks)
    if len(steps) and np.any(steps <= 0):
        i = int(np.flatnonzero(steps <= 0)[0])
        raise LogError(f"{path}:{i + 3}: tick {ticks[i + 1]:g} does not increase (previous {ticks[i]:g})")
    if len(steps):
        # time is the sample count times dt: the ticks must advance by one step, a counter's 1 or dt in ms or
        # in us (a step of another size contradicts dt), and a longer step is a gap that would shift every
        # sample after it
        step = float(np.median(steps))
        units = {1.0: "a counter", round(side.dt * 1e3, 9): "ms", round(side.dt * 1e6, 9): "us"}
        if not any(np.isclose(step, u) for u in units):
            raise LogError(
                f"{path}: the ticks advance by {step:g}, which is neither 1 (a counter) nor the sidecar's dt "
                f"{side.dt:g} s in ms ({side.dt * 1e3:g}) or us ({side.dt * 1e6:g})"
            )
        gaps = np.flatnonzero(steps > 1.5 * step)
        if len(gaps):
            i = int(gaps[0])
            missing = int(np.sum(np.round(steps[gaps] / step) - 1))
            raise LogError(
                f"{path}:{i + 3}: tick {ticks[i + 1]:g} after {ticks[i]:g}: {len(gaps)} gap(s) in the ticks, "
                f"{missing} samples missing in all"
            )
    columns = {}
    for j in JOINTS:
        columns[f"q_{j}"], columns[f"qd_{j}"], columns[f"tau_{j}"] = col[f"q_{j}"], col[f"dq_{j}"], col[f"tauEst_{j}"]
    for leg in LEGS:
        _check_counts(f"{path} column footForce_{leg}", col[f"footForce_{leg}"])
        columns[f"foot_force_{leg}"] = col[f"footForce_{leg}"]
    for c in optional:
        if c in col:
            columns[c] = col[c]
    return _table(columns, side, f"lowstate:{path}"), side


def read_run(run: str | Path) -> tuple[pd.DataFrame, Sidecar]:
    """Either layout: LowState CSV if ``lowstate.csv`` is there, else the recorder's files."""
    run = Path(run)
    return read_lowstate(run) if (run / LOWSTATE).exists() else read_recorder(run)


def recorder_table_from_simulation(log: pd.DataFrame) -> pd.DataFrame:
    """The columns the recorder would hold, from a simulation log: tauM = the torque estimate (tauEst),
    foot-force counts = the foot sensors' normal force in N (1 count = 1 N in simulated logs), x = the
    position in the belt's frame (what leg odometry measures on a treadmill)."""
    table = pd.DataFrame(
        {"x": log["x"], "pitch": log["pitch"], "z": log["z"], "vx": log["vx"], "speed_cmd": log["speed_cmd"]}
    )
    for j in JOINTS:
        table[f"q_{j}"] = log[f"q_{j}"]
        table[f"qd_{j}"] = log[f"qd_{j}"]
        table[f"tau_{j}"] = log[f"tau_est_{j}"] if f"tau_est_{j}" in log else log[f"tau_{j}"]
    for leg in LEGS:
        table[f"foot_force_{leg}"] = log[f"grf_{leg}_z"].clip(lower=0.0)
    return table.reset_index(drop=True)
