"""Rerun recordings: the file verifies, and read back with Rerun's own API it holds the expected entities,
the right number of strides and the log's values."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

from controller.bounding import ControllerParams
from controller.protocol import ProtocolSettings
from pipeline.analysis.energetics import stride_energetics
from pipeline.report.recording import read_back, record
from pipeline.sim.simulate import RunSpec, simulate

#: the impulse law (``ControllerParams``' defaults): the cheapest closed loop, for tests of the machinery
IMPULSE = ControllerParams()

RERUN = Path(__file__).resolve().parents[1] / ".venv" / "bin" / "rerun"


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    result = simulate(
        RunSpec(
            speed=0.5,
            protocol=ProtocolSettings(hold_time=0.3, transition_strides=1, settle_strides=1, record_strides=5),
            controller=IMPULSE,
        )
    )
    energy = stride_energetics(result.log, result.strides, result.meta["total_mass_kg"], 0.3)
    log = result.log[result.log["phase"] >= 4].reset_index(drop=True)
    out = tmp_path_factory.mktemp("rec") / "run.rrd"
    cost = record(log, result.meta, result.strides, energy, out, name="test.run")
    return out, log, result.strides, energy, cost


def test_rrd_verify(recorded):
    out, *_ = recorded
    rerun = str(RERUN) if RERUN.exists() else "rerun"
    subprocess.run([rerun, "analytics", "disable"], capture_output=True)
    proc = subprocess.run([rerun, "rrd", "verify", str(out)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "verified without error" in proc.stderr + proc.stdout


def test_read_back_equals_the_log(recorded):
    out, log, strides, energy, cost = recorded
    trunk = read_back(out, "/plots/trunk/**")
    pitch = np.array([v[0] for v in trunk["/plots/trunk/pitch:Scalars:scalars"]])
    np.testing.assert_allclose(pitch, log["pitch"].to_numpy())
    t = trunk["sim_time"].dt.total_seconds().to_numpy()
    np.testing.assert_allclose(t, log["t"].to_numpy(), atol=1e-9)
    cot = read_back(out, "/plots/cot")
    assert len(cot) == len(strides) == len(energy) >= 5
    np.testing.assert_allclose([v[0] for v in cot["/plots/cot:Scalars:scalars"]], energy["cot"].to_numpy())
    power = read_back(out, "/plots/power/FR_calf")
    values = np.array([v[0] for v in power["/plots/power/FR_calf:Scalars:scalars"]])
    np.testing.assert_allclose(values, np.abs(log["tau_FR_calf"] * log["qd_FR_calf"]).to_numpy())
    world = read_back(out, "/world/**")
    names = " ".join(world.columns)
    for entity in ("/world/robot/trunk", "/world/feet", "/world/grf/measured", "/world/grf/qp", "/world/hip_reference"):
        assert entity in names, entity
    strides_seen = read_back(out, "/plots/gait/stride")
    assert len({v[0] for v in strides_seen["/plots/gait/stride:Scalars:scalars"]}) >= len(strides)
    assert cost["bytes"] > 0 and cost["sim_seconds"] > 0


@pytest.mark.integration
def test_mujoco_pictures_of_a_saved_run(tmp_path):
    """The offscreen pictures (pipeline.report.render, in a process of its own: MuJoCo's OpenGL platform
    is chosen at its first import): a GIF with a frame per tick shown and a strip of frames, each frame
    the logged state; a loaded foot is drawn in the foot colour of stance."""
    import sys

    from PIL import Image

    from pipeline.report.render import feet_on_ground
    from pipeline.study.runs import write_run

    result = simulate(
        RunSpec(
            speed=0.5,
            protocol=ProtocolSettings(hold_time=0.3, transition_strides=1, settle_strides=1, record_strides=4),
            controller=IMPULSE,
        )
    )
    run = write_run(result, tmp_path, "run", log="record")
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline.report.render", "--run", str(run), "--out", str(tmp_path / "bound")],
        capture_output=True,
        text=True,
        cwd=Path(__file__).resolve().parents[1],
        timeout=300,
    )
    if proc.returncode == 2 and "needs EGL or OSMesa" in proc.stderr:
        pytest.skip(proc.stderr.strip())
    assert proc.returncode == 0, proc.stderr
    gif = Image.open(tmp_path / "bound.gif")
    assert gif.n_frames == 24  # 2 strides x 12 frames
    frames = []
    for k in (0, 6):
        gif.seek(k)
        frames.append(np.asarray(gif.convert("RGB"), dtype=int))
    assert len(np.unique(frames[0].reshape(-1, 3), axis=0)) > 20  # a lit scene, not a blank
    assert np.abs(frames[0] - frames[1]).sum() > 0  # the robot moves between the frames
    assert (tmp_path / "bound_frames.png").stat().st_size > 10_000
    row = result.log.iloc[-1].copy()
    for leg in ("FR", "FL", "RR", "RL"):
        row[f"grf_{leg}_z"] = 0.0
    assert feet_on_ground(row) == "flight"
    row["grf_RL_z"] = 50.0
    assert feet_on_ground(row) == "RL"
