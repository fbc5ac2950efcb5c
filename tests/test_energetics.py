"""Energetics against analytic cases and against an independent recomputation from a simulation log."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from controller.bounding import ControllerParams
from controller.protocol import ProtocolSettings
from pipeline.analysis.energetics import EnergySettings, joint_power, stride_energetics
from pipeline.sim.simulate import RunSpec, simulate
from robot.constants import GRAVITY as G
from robot.constants import JOINTS

#: the impulse law (``ControllerParams``' defaults): the cheapest closed loop, for tests of the machinery
IMPULSE = ControllerParams()


def synthetic(n=1000, dt=0.002, v=0.5, tau=None, qd=None):
    t = np.arange(n) * dt
    frame = pd.DataFrame({"t": t, "x": v * t})
    for j, name in enumerate(JOINTS):
        frame[f"tau_{name}"] = tau(t, j) if tau else 0.0
        frame[f"qd_{name}"] = qd(t, j) if qd else 0.0
    return frame


def strides_every(frame, period):
    t = frame["t"].to_numpy()
    starts = np.arange(0.0, t[-1] - period, period)
    return pd.DataFrame({"t_start": starts, "t_end": starts + period})


def test_constant_torque_and_speed():
    # every joint: 2 N m at 3 rad/s -> 6 W each, 72 W; body at 0.5 m/s
    frame = synthetic(tau=lambda t, j: np.full_like(t, 2.0), qd=lambda t, j: np.full_like(t, 3.0))
    e = stride_energetics(frame, strides_every(frame, 0.2), mass=12.777, copper=0.3)
    np.testing.assert_allclose(e["energy"], 72.0 * 0.2, rtol=1e-9)
    np.testing.assert_allclose(e["distance"], 0.5 * 0.2, rtol=1e-9)
    np.testing.assert_allclose(e["cot"], 72.0 / (12.777 * G * 0.5), rtol=1e-9)
    np.testing.assert_allclose(e["mean_speed"], 0.5)
    np.testing.assert_allclose(e["cot_positive"], e["cot"])
    assert e["valid"].all()


def test_joint_doing_only_negative_work():
    # one joint brakes: tau = -2, qd = +3 -> |P| = 6 W counts in eq. 3, none in the positive-work COT
    frame = synthetic(tau=lambda t, j: np.full_like(t, -2.0 if j == 4 else 0.0), qd=lambda t, j: np.full_like(t, 3.0))
    e = stride_energetics(
        frame, strides_every(frame, 0.2), mass=10.0, copper=1.0, settings=EnergySettings(regeneration="none")
    )
    np.testing.assert_allclose(e["energy"], 6.0 * 0.2)
    np.testing.assert_allclose(e["energy_positive"], 0.0)
    # electrical: -6 W mechanical + 4 W copper loss = -2 W, given back and lost -> 0; the copper loss counted
    np.testing.assert_allclose(e["energy_electrical"], 0.0)
    np.testing.assert_allclose(e["energy_copper"], 4.0 * 0.2)


def test_sinusoid_has_the_analytic_mean_absolute_power():
    w = 2 * np.pi * 5.0  # 5 Hz, strides of 0.2 s hold one period
    frame = synthetic(n=5000, dt=0.0002, tau=lambda t, j: 3.0 * np.sin(w * t), qd=lambda t, j: 4.0 * np.sin(w * t))
    e = stride_energetics(frame, strides_every(frame, 0.2), mass=12.0, copper=0.3)
    # |3 sin * 4 sin| averages 12 / 2 = 6 W per joint
    np.testing.assert_allclose(e["energy"], 12 * 6.0 * 0.2, rtol=1e-3)


def test_no_forward_travel_is_a_documented_rule():
    frame = synthetic(v=0.0, tau=lambda t, j: np.ones_like(t), qd=lambda t, j: np.ones_like(t))
    e = stride_energetics(frame, strides_every(frame, 0.2), mass=12.0, copper=0.3)
    assert (~e["valid"]).all() and e["cot"].isna().all()
    assert e["note"].str.contains("no forward travel").all()
    # with the belt speed the treadmill distance is the belt's travel
    e2 = stride_energetics(
        frame, strides_every(frame, 0.2), mass=12.0, copper=0.3, settings=EnergySettings(belt_speed=0.5)
    )
    np.testing.assert_allclose(e2["distance"], 0.1)
    assert e2["valid"].all()


def test_bad_input():
    frame = synthetic()
    with pytest.raises(ValueError, match="mass must be > 0"):
        stride_energetics(frame, strides_every(frame, 0.2), mass=0.0, copper=0.3)
    with pytest.raises(ValueError, match="no joint torque"):
        stride_energetics(frame[["t", "x"]], strides_every(frame, 0.2), mass=1.0, copper=0.3)
    with pytest.raises(ValueError, match="belt_speed"):
        EnergySettings(belt_speed=-1.0)


def test_simulation_log_against_independent_recomputation():
    spec = RunSpec(
        speed=0.5, protocol=ProtocolSettings(hold_time=0.5, settle_strides=3, record_strides=6), controller=IMPULSE
    )
    result = simulate(spec)
    assert result.meta["status"] == "ok"
    mass = result.meta["total_mass_kg"]
    copper = result.meta["actuator"]["copper_coefficient"]
    e = stride_energetics(result.log, result.strides, mass=mass, copper=copper)
    assert (e["energy_source"] == "physics-rate work").all()
    log = result.log
    t, x = log["t"].to_numpy(), log["x"].to_numpy()
    for _, row in e.iterrows():
        # recomputed here, tick by tick, from the raw columns
        sampled = exact = positive = bus = 0.0
        i0 = i1 = None
        for i in range(len(t)):
            if row["t_start"] - 1e-6 <= t[i] < row["t_end"] - 1e-6:
                i0 = i if i0 is None else i0
                i1 = i + 1
                for j in JOINTS:
                    sampled += abs(log[f"tau_{j}"].iat[i] * log[f"qd_{j}"].iat[i]) * 0.002
                    exact += log[f"abs_work_{j}"].iat[i]
                    positive += log[f"positive_work_{j}"].iat[i]
                bus += log["electrical_bus"].iat[i]
        d = x[i1] - x[i0]
        assert row["cot_sampled"] == pytest.approx(sampled / (mass * G * d), rel=1e-9)
        assert row["cot"] == pytest.approx(exact / (mass * G * d), rel=1e-9)
        assert row["cot_positive"] == pytest.approx(positive / (mass * G * d), rel=1e-9)
        assert row["cot_electrical_bus"] == pytest.approx(bus / (mass * G * d), rel=1e-9)
        # positive work never exceeds the absolute; the battery pays at least the positive work minus what
        # the joints give back to each other, and no regeneration costs at least as much as the bus
        assert row["cot_positive"] <= row["cot"] + 1e-12
        assert row["cot_electrical_none"] >= row["cot_electrical_bus"] - 1e-12
        # two estimators of one integral: 500 Hz samples against the 2 kHz physics
        assert row["cot_sampled"] == pytest.approx(row["cot"], rel=0.3)
    assert 0.3 < e["cot"].mean() < 10.0
    power = joint_power(log)
    assert list(power.columns[:12]) == list(JOINTS) and (power[list(JOINTS)].to_numpy() >= 0).all()
