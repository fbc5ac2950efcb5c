"""Hardware logs: the recorder format and the LowState CSV ingest faithfully; every kind of broken log is
reported with its file, line and problem; a simulated treadmill run written in the recorder format gives
back the COT computed from the simulation's own log."""

from __future__ import annotations

import shutil

import numpy as np
import pandas as pd
import pytest

from controller.bounding import ControllerParams
from controller.protocol import PHASES, ProtocolSettings
from pipeline.analysis.energetics import EnergySettings, stride_energetics
from pipeline.analysis.gait import measure_gait
from pipeline.hardware.formats import (
    FOOT_FORCE_FILES,
    LogError,
    Sidecar,
    read_lowstate,
    read_recorder,
    read_run,
    recorder_table_from_simulation,
    write_recorder,
    write_sidecar,
)
from pipeline.sim.simulate import RunSpec, simulate
from robot.actuator import ActuatorSettings
from robot.constants import JOINTS, LEGS
from robot.model import SceneSettings

#: the impulse law (``ControllerParams``' defaults): the cheapest closed loop, for tests of the machinery
IMPULSE = ControllerParams()

SIDE = Sidecar(
    source="simulated",
    robot="a1",
    mass_kg=12.777,
    belt_speed=0.5,
    duty_factor=0.22,
    phase_shift=0.5,
    stride_duration=0.22,
    date="2026-12-13",
    contact_threshold=1.0,
)


@pytest.fixture(scope="module")
def treadmill_run(tmp_path_factory):
    spec = RunSpec(
        speed=0.5,
        scene=SceneSettings(name="treadmill", belt_speed=0.5),
        actuator=ActuatorSettings(torque_noise=0.2),
        protocol=ProtocolSettings(hold_time=0.4, transition_strides=1, settle_strides=2, record_strides=6),
        controller=IMPULSE,
    )
    result = simulate(spec)
    assert result.meta["status"] == "ok", result.meta["reason"]
    log = result.log[result.log["phase"] == PHASES.index("record")].reset_index(drop=True)
    root = tmp_path_factory.mktemp("hw")
    write_recorder(root / "run", recorder_table_from_simulation(log), SIDE)
    return root / "run", log


def contacts(frame, threshold):
    return np.column_stack([frame[f"foot_force_{leg}"].to_numpy() > threshold for leg in LEGS])


def test_treadmill_holds_the_robot_in_place(treadmill_run):
    _, log = treadmill_run
    world = log["x"] + log["belt_x"]
    assert abs(world.iloc[-1] - world.iloc[0]) < 0.05  # the body stays over the same spot of the room
    assert (log["x"].iloc[-1] - log["x"].iloc[0]) / (log["t"].iloc[-1] - log["t"].iloc[0]) == pytest.approx(
        0.5, rel=0.1
    )


def test_round_trip_gives_the_same_cot(treadmill_run):
    path, log = treadmill_run
    table, side = read_recorder(path)
    assert side == SIDE and len(table) == len(log)
    assert table.attrs["units"]["tau_FR_calf"] == "N m"
    direct = recorder_table_from_simulation(log).assign(t=log["t"] - log["t"].iloc[0])
    s_direct = measure_gait(direct["t"].to_numpy(), contacts(direct, 1.0))
    s_read = measure_gait(table["t"].to_numpy(), contacts(table, side.contact_threshold))
    assert len(s_read) == len(s_direct) >= 4
    e_direct = stride_energetics(direct, s_direct, 12.777, 0.3, EnergySettings())
    e_read = stride_energetics(table, s_read, side.mass_kg, 0.3, EnergySettings())
    # the recorder's 6 significant digits and integer force counts are the only difference
    np.testing.assert_allclose(e_read["cot"], e_direct["cot"], rtol=1e-4)
    np.testing.assert_allclose(e_read["distance"], e_direct["distance"], rtol=1e-4)


def test_lowstate_csv_ingests_to_the_same_table(treadmill_run, tmp_path):
    path, _ = treadmill_run
    table, side = read_recorder(path)
    rows = {"tick": (table["t"] * 1e6).round().astype(int)}
    for j in JOINTS:
        rows[f"q_{j}"], rows[f"dq_{j}"], rows[f"tauEst_{j}"] = table[f"q_{j}"], table[f"qd_{j}"], table[f"tau_{j}"]
    for leg in LEGS:
        rows[f"footForce_{leg}"] = table[f"foot_force_{leg}"]
    for c in ("x", "vx", "speed_cmd", "pitch", "z"):
        rows[c] = table[c]
    run = tmp_path / "lowstate_run"
    run.mkdir()
    pd.DataFrame(rows).to_csv(run / "lowstate.csv", index=False, float_format="%.6g")
    write_sidecar(run, side)
    other, _ = read_run(run)
    pd.testing.assert_frame_equal(other[table.columns], table, check_exact=False, rtol=1e-5)


def broken(path, tmp_path, change):
    copy = tmp_path / "broken"
    shutil.copytree(path, copy)
    change(copy)
    return copy


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda p: (p / "tauM3.txt").unlink(), "tauM3.txt: missing signal file"),
        (
            lambda p: (p / "dq5.txt").write_text((p / "dq5.txt").read_text().rsplit("\n", 2)[0] + "\n"),
            "dq5.txt: .* lines, but q0 has",
        ),
        (lambda p: (p / "q7.txt").write_text(""), "q7.txt: empty file"),
        (
            lambda p: (p / "q2.txt").write_text((p / "q2.txt").read_text().replace("\n", "\nabc\n", 1)),
            "q2.txt:2: not a number: 'abc'",
        ),
        (
            lambda p: (p / "tauM0.txt").write_text("nan\n" + (p / "tauM0.txt").read_text().split("\n", 1)[1]),
            "tauM0.txt:1: non-finite",
        ),
        (
            lambda p: (p / (FOOT_FORCE_FILES["RR"] + ".txt")).write_text(
                "65530\n" + (p / (FOOT_FORCE_FILES["RR"] + ".txt")).read_text().split("\n", 1)[1]
            ),
            "simforceFeetGlobal8.txt:1: foot-force count 65530 .* wrapped",
        ),
        (lambda p: (p / "run.yaml").unlink(), "run.yaml: missing sidecar"),
        (
            lambda p: (p / "run.yaml").write_text(
                (p / "run.yaml").read_text().replace("mass_kg: 12.777", "mass_kg: -1")
            ),
            "run.yaml: mass_kg must be in",
        ),
        (
            lambda p: (p / "run.yaml").write_text(
                (p / "run.yaml").read_text().replace("duty_factor: 0.22", "duty_factor: 1.5")
            ),
            "gait.duty_factor must be in",
        ),
        (
            lambda p: (p / "run.yaml").write_text(
                (p / "run.yaml").read_text().replace("source: simulated", "source: guess")
            ),
            "source must be one of",
        ),
        # checked against physics and against itself
        (
            lambda p: (p / "tauM4.txt").write_text("1e308\n" + (p / "tauM4.txt").read_text().split("\n", 1)[1]),
            "tau_FL_thigh sample 1 is 1e\\+308 N m, beyond 100.5",
        ),
        (
            lambda p: (p / "dq2.txt").write_text("99\n" + (p / "dq2.txt").read_text().split("\n", 1)[1]),
            "qd_FR_calf sample 1 is 99 rad/s, beyond 63",
        ),
        (
            lambda p: (p / "run.yaml").write_text(
                (p / "run.yaml").read_text().replace("belt_speed: 0.5", "belt_speed: 1.0")
            ),
            "the sidecar's belt_speed 1 m/s and the log's own speed_cmd 0.5 m/s .* differ by more than 10%",
        ),
        (
            lambda p: (p / "run.yaml").write_text(
                (p / "run.yaml").read_text().replace("belt_speed: 0.5", "belt_speed: 0")
            ),
            "belt_speed must be in \\(0, 10\\) m/s, got 0",
        ),
    ],
)
def test_broken_logs_are_reported(treadmill_run, tmp_path, change, message):
    path, _ = treadmill_run
    before = {f.name: f.read_bytes() for f in path.iterdir()}
    copy = broken(path, tmp_path, change)
    with pytest.raises(LogError, match=message):
        read_recorder(copy)
    assert {f.name: f.read_bytes() for f in path.iterdir()} == before  # raw data never modified


def test_broken_lowstate(tmp_path):
    run = tmp_path / "ls"
    run.mkdir()
    write_sidecar(run, SIDE)
    header = (
        ["tick"] + [f"{p}_{j}" for p in ("q", "dq", "tauEst") for j in JOINTS] + [f"footForce_{leg}" for leg in LEGS]
    )
    good = ",".join(["0"] + ["0.1"] * (len(header) - 1))
    (run / "lowstate.csv").write_text(",".join(header) + "\n" + good + "\n" + good.replace("0.1", "x", 1) + "\n")
    with pytest.raises(LogError, match="lowstate.csv:3: column q_FR_hip: not a number: 'x'"):
        read_lowstate(run)
    (run / "lowstate.csv").write_text(",".join(header[:-1]) + "\n")
    with pytest.raises(LogError, match="lowstate.csv:1: column 'footForce_RL' is missing"):
        read_lowstate(run)


def test_the_recorders_file_names_and_bare_copies_are_read(treadmill_run, tmp_path):
    """The recorder writes <signal>.txt (q0.txt, tauM0.txt, ...); copies that dropped the extension read the same."""
    path, _ = treadmill_run
    assert (path / "q0.txt").is_file() and (path / "simforceFeetGlobal2.txt").is_file()
    bare = tmp_path / "bare"
    shutil.copytree(path, bare)
    for f in bare.glob("*.txt"):
        f.rename(f.with_suffix(""))
    a, _ = read_recorder(path)
    b, _ = read_recorder(bare)
    pd.testing.assert_frame_equal(a, b)


def test_a_byte_that_is_not_utf8_is_named_and_the_others_ingest(treadmill_run, tmp_path):
    from pipeline.hardware.ingest import ingest

    path, _ = treadmill_run
    root = tmp_path / "logs"
    shutil.copytree(path, root / "good")
    shutil.copytree(path, root / "bad")
    data = (root / "bad" / "q3.txt").read_bytes().split(b"\n")
    data[4] = data[4] + b"\xff"
    (root / "bad" / "q3.txt").write_bytes(b"\n".join(data))
    runs, strides = ingest([root])
    bad = runs.set_index("run").loc["logs/bad"]
    assert bad["status"] == "invalid" and "q3.txt:5: not UTF-8 text (byte 0xff" in bad["reason"]
    assert runs.set_index("run").loc["logs/good", "status"] in ("faithful", "unfaithful")
    assert len(strides) and set(strides["run"]) == {"logs/good"}


def test_odometry_that_stalls_makes_its_strides_invalid(treadmill_run, tmp_path):
    from pipeline.hardware.ingest import ingest

    path, _ = treadmill_run
    run = tmp_path / "logs" / "stalled"
    shutil.copytree(path, run)
    n = len((run / "posTorso0.txt").read_text().splitlines())
    (run / "posTorso0.txt").write_text("".join("1.5\n" for _ in range(n)))  # the estimator froze
    slow = tmp_path / "logs" / "slow"
    shutil.copytree(path, slow)
    (slow / "posTorso0.txt").write_text("".join(f"{1e-4 * i:.6g}\n" for i in range(n)))  # a tenth of the belt
    runs, strides = ingest([tmp_path / "logs"])
    assert len(strides) and not strides["valid"].astype(bool).any()
    assert not np.isfinite(strides["cot"]).any()  # no COT of 1e15 from a distance near 0
    frozen = strides[strides["run"] == "logs/stalled"]["note"]
    assert frozen.str.contains("no forward travel").all()
    tenth = strides[strides["run"] == "logs/slow"]["note"]
    assert tenth.str.contains("over the stride, the belt .* differ by more than 25%").all()


def test_a_missing_log_folder_is_an_error(tmp_path):
    import subprocess
    import sys

    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pipeline.stages.ingest",
            "--logs",
            str(tmp_path / "nowhere"),
            "--out",
            str(tmp_path / "out"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and "no such log folder" in proc.stderr and "Traceback" not in proc.stderr


def test_no_valid_run_still_gives_a_figure_and_claims(tmp_path):
    from pipeline.report.claims import hardware_report
    from pipeline.report.figures import message_figure

    runs = pd.DataFrame([{"run": "logs/a", "status": "invalid", "reason": "q0.txt: empty file", "source": "hardware"}])
    text = hardware_report(
        runs, pd.DataFrame(), runs, pd.DataFrame(), {"duty_factor": 0.22, "phase_shift": 0.5, "stride_duration": 0.22}
    )
    assert "No valid treadmill run" in text
    message_figure(tmp_path / "f.png", "no valid treadmill run", runs)
    assert (tmp_path / "f.png").stat().st_size > 1000


def test_every_entry_of_a_logs_root_is_listed_and_links_out_are_refused(treadmill_run, tmp_path):
    from pipeline.hardware.ingest import ingest

    path, _ = treadmill_run
    root = tmp_path / "logs"
    root.mkdir()
    shutil.copytree(path, root / "good")
    secret = tmp_path / "secret.txt"
    secret.write_text("password\n")
    (root / "out").symlink_to(path)  # a run folder, but a link out of the root
    shutil.copytree(path, root / "linked")
    (root / "linked" / "q0.txt").unlink()
    (root / "linked" / "q0.txt").symlink_to(secret)  # a file inside a run that links out
    (root / "dangling").symlink_to(tmp_path / "nothing")
    (root / ".hidden").mkdir()
    (root / "notes.txt").write_text("stray\n")
    (root / "empty").mkdir()
    runs, _ = ingest([root])
    status = dict(zip(runs["run"].str.split("/").str[1], runs["status"], strict=True))
    reason = dict(zip(runs["run"].str.split("/").str[1], runs["reason"], strict=True))
    assert status["good"] in ("faithful", "unfaithful")
    assert status["out"] == "invalid" and "a link out of the logs root" in reason["out"]
    assert status["linked"] == "invalid" and "q0.txt links out of the logs root" in reason["linked"]
    assert status["dangling"] == "invalid" and status["empty"] == "invalid"
    assert status[".hidden"] == "skipped" and status["notes.txt"] == "skipped"
    assert not runs["reason"].astype(str).str.contains("password").any()  # nothing of the linked file quoted


def test_two_roots_with_one_run_id_are_an_error(treadmill_run, tmp_path):
    from pipeline.hardware.ingest import ingest

    path, _ = treadmill_run
    for side in ("a", "b"):
        shutil.copytree(path, tmp_path / side / "logs" / "run1")
    with pytest.raises(LogError, match="two runs have the ID logs/run1"):
        ingest([tmp_path / "a" / "logs", tmp_path / "b" / "logs"])


def test_lowstate_ticks_with_a_gap_or_another_unit_are_refused(treadmill_run, tmp_path):
    path, _ = treadmill_run
    table, side = read_recorder(path)
    for ticks, message in (
        ((table["t"] * 1e6).round().astype(int).to_numpy(), None),
        ((table["t"] * 1e3).round().astype(int).to_numpy(), None),
        (np.arange(len(table)) * 7, "advance by 7, which is neither 1"),
        (np.r_[np.arange(10), np.arange(13, len(table) + 3)], "tick 13 after 9: 1 gap"),
    ):
        run = tmp_path / f"ls{len(list(tmp_path.iterdir()))}"
        run.mkdir()
        write_sidecar(run, side)
        rows = {"tick": ticks}
        for j in JOINTS:
            rows |= {f"q_{j}": table[f"q_{j}"], f"dq_{j}": table[f"qd_{j}"], f"tauEst_{j}": table[f"tau_{j}"]}
        rows |= {f"footForce_{leg}": table[f"foot_force_{leg}"] for leg in LEGS}
        pd.DataFrame(rows).to_csv(run / "lowstate.csv", index=False)
        if message is None:
            read_lowstate(run)
        else:
            with pytest.raises(LogError, match=message):
                read_lowstate(run)
