"""Warm starts (pipeline.sim.simulate.snapshot, pipeline.study.warmstart): a run continued from the saved
state at the end of its hold is the cold run, bitwise; the snapshot is the cold run's state at that tick;
runs share a snapshot exactly when they share everything up to the hold."""

from __future__ import annotations

import dataclasses
import pickle
import zlib

import numpy as np
import pandas as pd
import pytest

from controller.bounding import ControllerParams
from controller.gait import Gait
from controller.protocol import PHASES, ProtocolSettings
from pipeline.sim.log import log_frame
from pipeline.sim.simulate import RunSpec, prefix_spec, simulate, snapshot
from pipeline.study import warmstart
from pipeline.study.runs import read_energy, read_meta, read_strides
from pipeline.study.sweep import run_many

#: the impulse law (``ControllerParams``' defaults): the cheapest closed loop, for tests of the machinery
IMPULSE = ControllerParams()

SHORT = ProtocolSettings(hold_time=0.3, transition_strides=2, settle_strides=1, record_strides=3)
#: meta fields that are wall-clock times or say where the run started: the rest must be equal
CLOCKS = ("wall_time_s", "timing_s", "warm_start_s")


def same_run(a, b) -> None:
    pd.testing.assert_frame_equal(a.log, b.log, check_exact=True)
    pd.testing.assert_frame_equal(a.strides, b.strides, check_exact=True)
    assert {k: v for k, v in a.meta.items() if k not in CLOCKS} == {k: v for k, v in b.meta.items() if k not in CLOCKS}


@pytest.mark.parametrize(
    "gait, protocol",
    [
        (Gait(duty_factor=0.30, phase_shift=0.44, stride_duration=0.24), SHORT),
        (
            Gait(pattern="trot", duty_factor=0.45, phase_shift=0.5, stride_duration=0.3),
            ProtocolSettings(settle_strides=2, record_strides=3),
        ),
    ],
    ids=["bound", "trot"],
)
def test_a_warm_run_is_the_cold_run_bitwise(gait, protocol):
    from pipeline.study.config import study_from_config
    from pipeline.study.params import composed

    study = study_from_config(composed())  # the reference controller (MPC stance law, its PIQP solvers)
    spec = study.run_spec(speed=1.0, gait=gait, protocol=protocol)
    cold = simulate(spec)
    assert cold.meta["status"] == "ok", cold.meta["reason"]
    warm = simulate(spec, start=snapshot(spec))
    same_run(cold, warm)
    assert cold.meta["warm_start_s"] == 0.0
    # the warm run simulated only what follows the hold
    hold_end = cold.log.loc[cold.log["phase"] == PHASES.index("switch"), "t"].iloc[0]
    assert warm.meta["warm_start_s"] == pytest.approx(hold_end)


def test_the_snapshot_is_the_cold_runs_state_at_the_end_of_the_hold():
    spec = RunSpec(speed=0.5, protocol=SHORT, controller=IMPULSE)
    data = snapshot(spec)
    assert snapshot(spec) == data  # deterministic, byte for byte
    run = pickle.loads(data)
    cold = simulate(spec).log
    row = cold.index[cold["phase"] == PHASES.index("switch")][0]  # the first tick of the gait change
    assert run.n == row
    tick = cold.loc[row]
    assert run.plant.data.time == tick["t"]
    s = run.state[0]
    np.testing.assert_array_equal(s["position"], tick[["x", "y", "z"]].to_numpy(float))
    np.testing.assert_array_equal(s["velocity"], tick[["vx", "vy", "vz"]].to_numpy(float))
    q = [c for c in cold.columns if c.startswith("q_")]
    assert len(q) == 12
    np.testing.assert_array_equal(s["joint_position"], tick[q].to_numpy(float))
    np.testing.assert_array_equal(run.plant.data.qpos[7:19], tick[q].to_numpy(float))
    # the log up to the snapshot is the cold run's
    pd.testing.assert_frame_equal(log_frame(run.log[: run.n]), cold.iloc[:row], check_exact=True)


def test_runs_share_a_snapshot_when_they_share_everything_up_to_the_hold():
    base = RunSpec(speed=0.5, controller=IMPULSE)
    key = warmstart.warm_key(base)
    other_gait = dataclasses.replace(
        base,
        gait=Gait(duty_factor=0.5, phase_shift=0.4, stride_duration=0.3),
        protocol=dataclasses.replace(base.protocol, settle_strides=3, record_strides=7, transition_strides=2),
    )
    assert warmstart.warm_key(other_gait) == key
    assert prefix_spec(other_gait) == prefix_spec(base)
    for changed in (
        dataclasses.replace(base, speed=0.6),
        dataclasses.replace(base, protocol=dataclasses.replace(base.protocol, hold_time=1.0)),
        dataclasses.replace(base, protocol=dataclasses.replace(base.protocol, start_phase=0.63)),
        dataclasses.replace(base, sim=dataclasses.replace(base.sim, mass_scale=1.1)),
    ):
        assert warmstart.warm_key(changed) != key
    with pytest.raises(ValueError, match="prefix"):
        simulate(dataclasses.replace(base, speed=0.6), start=snapshot(base))


def test_the_cache_writes_once_and_recomputes_a_broken_snapshot(tmp_path, monkeypatch):
    spec = RunSpec(speed=0.5, protocol=SHORT, controller=IMPULSE)
    made = []
    real = warmstart.snapshot
    monkeypatch.setattr(warmstart, "snapshot", lambda s: made.append(s) or real(s))
    monkeypatch.setattr(warmstart, "_MEMO", warmstart.OrderedDict())
    data = warmstart.warm_start(spec, tmp_path)
    (path,) = tmp_path.glob("*.snapshot")
    head = len(warmstart.MAGIC) + 32  # the tag and the HMAC, then the compressed pickle
    assert zlib.decompress(path.read_bytes()[head:]) == data and len(made) == 1
    warmstart._MEMO.clear()
    assert warmstart.warm_start(spec, tmp_path) == data and len(made) == 1  # read back
    path.write_bytes(path.read_bytes()[:1000])  # truncated
    warmstart._MEMO.clear()
    assert warmstart.warm_start(spec, tmp_path) == data and len(made) == 2


def test_a_sweep_with_warm_starts_gives_the_cold_sweeps_numbers(tmp_path):
    specs = [RunSpec(speed=0.5, gait=Gait(duty_factor=g), protocol=SHORT, controller=IMPULSE) for g in (0.22, 0.26)]
    cold = run_many(specs, tmp_path / "cold", workers=2, log="none", quiet=True, warm=False)
    warm = run_many(specs, tmp_path / "warm", workers=2, log="none", quiet=True, warm=tmp_path / "snapshots")
    assert cold == warm
    assert len(list((tmp_path / "snapshots").glob("*.snapshot"))) == 1  # one for both runs
    for name in cold:
        a, b = read_meta(tmp_path / "cold" / name), read_meta(tmp_path / "warm" / name)
        assert a["status"] == b["status"] == "ok"
        assert a["warm_start_s"] == 0.0 and b["warm_start_s"] > 0.0
        pd.testing.assert_frame_equal(read_strides(tmp_path / "cold" / name), read_strides(tmp_path / "warm" / name))
        pd.testing.assert_frame_equal(read_energy(tmp_path / "cold" / name), read_energy(tmp_path / "warm" / name))
