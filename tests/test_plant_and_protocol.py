"""The plant applies the A1's limits; the protocol and the failure criteria do what they say."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from controller.bounding import joint_command
from controller.protocol import FailureCriteria, FailureMonitor, Protocol, ProtocolSettings
from pipeline.sim.plant import Plant
from robot.constants import STAND_POSE, TORQUE_LIMIT
from robot.model import build_mujoco_model, reset_to_stand


def test_torque_and_velocity_limits_hold():
    model = build_mujoco_model()
    plant = Plant(model)
    reset_to_stand(model, plant.data, plant.index, height=1.0)  # in the air: nothing resists
    for tau_ff, kp, target in (
        (100.0, 0.0, STAND_POSE),
        (0.0, 500.0, STAND_POSE + 2.0),
        (20.0, 300.0, STAND_POSE - 2.0),
    ):
        plant.apply(joint_command(np.full(12, tau_ff), target, np.full(12, 50.0), np.full(12, kp), np.full(12, 5.0)))
        plant.advance(0.002)
        assert np.all(np.abs(applied(plant)) <= TORQUE_LIMIT + 1e-9)
    # a large feed-forward torque is applied at (not beyond) the limit
    plant.apply(joint_command(np.full(12, 100.0), STAND_POSE, np.zeros(12), np.zeros(12), np.zeros(12)))
    plant.advance(0.002)
    np.testing.assert_allclose(applied(plant), TORQUE_LIMIT)
    # the joint-velocity target is clamped to +-21 rad/s: from rest, kd = 1 gives 21 N m, not 50
    reset_to_stand(model, plant.data, plant.index, height=1.0)
    plant.apply(joint_command(np.zeros(12), STAND_POSE, np.full(12, 50.0), np.zeros(12), np.ones(12)))
    plant.advance(0.002)
    np.testing.assert_allclose(applied(plant), 21.0, rtol=1e-6)


def applied(plant):
    return plant.physics[0]["applied_torque"]


def test_tick_work_is_the_physics_rate_integral():
    """The tick's work against the same physics stepped by hand: sum over the physics steps of
    |tau qd| dt with tau MuJoCo's clamped actuator torque and qd the rate each step starts from."""
    model = build_mujoco_model()
    plant = Plant(model)
    reset_to_stand(model, plant.data, plant.index, height=1.0)
    twin = mujoco.MjData(model)
    mujoco.mj_copyData(twin, model, plant.data)
    plant.apply(joint_command(np.full(12, 2.0), STAND_POSE + 0.3, np.zeros(12), np.full(12, 20.0), np.ones(12)))
    plant.advance(0.002)
    twin.ctrl[:] = plant.data.ctrl
    work = np.zeros(12)
    for _ in range(4):
        rate = twin.qvel[6:18].copy()
        mujoco.mj_step(model, twin)
        work += np.abs(twin.qfrc_actuator[6:18] * rate) * model.opt.timestep
    np.testing.assert_array_equal(twin.qpos, plant.data.qpos)
    np.testing.assert_allclose(plant.physics[0]["abs_work"], work, rtol=1e-12, atol=1e-15)
    assert np.all(plant.physics[0]["abs_work"] > 0)


def test_protocol_phases_and_speed():
    p = Protocol(
        ProtocolSettings(stand_time=0.5, ramp_acceleration=0.5, hold_time=1.0, settle_strides=2, record_strides=3),
        1.0,
    )
    assert p.update(0.0, 0, False) == "stand" and p.speed(0.0) == 0.0
    assert p.update(0.5, 0, False) == "ramp"
    assert p.speed(1.0) == pytest.approx(0.1 + 0.5 * 0.5)
    assert p.update(0.5 + p.ramp_duration, 5, False) == "hold"
    assert p.speed(3.0) == 1.0
    t = 0.5 + p.ramp_duration + 1.0
    assert p.update(t, 9, False) == "switch"
    assert p.update(t + 0.1, 10, True) == "settle"
    assert p.update(t + 0.2, 12, True) == "record"
    assert p.update(t + 0.3, 14, True) == "record"
    assert p.update(t + 0.4, 15, True) == "done"
    with pytest.raises(ValueError, match="target speed must be > 0"):
        Protocol(ProtocolSettings(), -0.5)


def test_failure_reasons():
    ok = dict(
        height=0.3,
        uprightness=1.0,
        forward_speed=0.5,
        finite=True,
        body_contact="",
        qp_failures_in_a_row=0,
        commanded_speed=0.5,
        speed_is_held=True,
    )
    mon = FailureMonitor(FailureCriteria(speed_window=0.004), 0.002)
    assert mon.check(**ok) is None
    assert "tilt beyond 60" in mon.check(**{**ok, "uprightness": math.cos(math.radians(70))})
    assert "trunk below" in mon.check(**{**ok, "height": 0.1})
    assert "FR_thigh_box touched" in mon.check(**{**ok, "body_contact": "FR_thigh_box"})
    assert "QP failed 10 ticks" in mon.check(**{**ok, "qp_failures_in_a_row": 10})
    assert "non-finite" in mon.check(**{**ok, "finite": False})
    slow = FailureMonitor(FailureCriteria(speed_window=0.004), 0.002)
    slow.check(**{**ok, "forward_speed": 0.1})
    assert "speed not held" in slow.check(**{**ok, "forward_speed": 0.1})


def test_speed_window_is_the_mean_of_the_last_second():
    """The running window of the speed check against the plain mean of the last N speeds: the first
    failing tick is the first tick whose window mean misses the command by more than the tolerance."""
    rng = np.random.default_rng(3)
    n = 50  # 0.1 s of 2 ms ticks
    speeds = 1.5 + 0.05 * rng.normal(size=3000) + np.concatenate([np.zeros(2000), np.linspace(0, -1.0, 1000)])
    tol = max(0.3 * 1.5, 0.2)
    means = np.array([speeds[k - n + 1 : k + 1].mean() if k >= n - 1 else np.nan for k in range(len(speeds))])
    expected = int(np.argmax(np.abs(means - 1.5) > tol))
    assert expected > 2000
    mon = FailureMonitor(FailureCriteria(speed_window=0.1), 0.002)
    reasons = (mon.check(0.3, 1.0, v, True, "", 0, 1.5, True) for v in speeds)
    first, why = next((k, why) for k, why in enumerate(reasons) if why is not None)
    assert first == expected and "speed not held" in why


def test_the_push_is_its_impulse_over_the_settle_phases_start():
    """``Protocol.push_force``: the impulse over ``push_duration`` from the start of the settle phase, none
    before or after; in the plant a force on the trunk of a robot in the air (no contact, joints unforced)
    changes its whole momentum by exactly the impulse (Newton's second law, gravity only along z)."""
    settings = ProtocolSettings(stand_time=0.0, hold_time=0.0, settle_strides=5, push=(1.0, -2.0), push_duration=0.1)
    p = Protocol(settings, 0.5)
    p.update(0.0, 0, False)
    assert p.push_force(0.0) == (0.0, 0.0)
    p._enter("settle", 3.0)
    assert p.push_force(3.0) == pytest.approx((10.0, -20.0)) and p.push_force(3.099) == pytest.approx((10.0, -20.0))
    assert p.push_force(3.1) == (0.0, 0.0) and p.push_force(3.5) == (0.0, 0.0)

    model = build_mujoco_model()
    plant = Plant(model)
    reset_to_stand(model, plant.data, plant.index, height=1.0)
    plant.apply(joint_command(np.zeros(12), STAND_POSE, np.zeros(12), np.zeros(12), np.zeros(12)))
    mass = float(model.body_subtreemass[plant.index.trunk_body])

    def momentum():  # of the state now (after a step, MuJoCo's derived quantities are the step's start's)
        mujoco.mj_forward(model, plant.data)
        mujoco.mj_subtreeVel(model, plant.data)
        return mass * plant.data.subtree_linvel[plant.index.trunk_body].copy()

    before = momentum()
    for k in range(50):  # 0.1 s of 2 ms ticks
        plant.push(*p.push_force(3.0 + k * 0.002))
        plant.advance(0.002)
    plant.push(*p.push_force(3.1))
    plant.advance(0.002)
    change = momentum() - before
    # to parts per million: the push also turns the legs about the trunk, and MuJoCo's implicit-fast
    # integration conserves momentum through that only so far (unpushed, the drift is 1e-16 N s)
    np.testing.assert_allclose(change[:2], (1.0, -2.0), rtol=1e-5, atol=1e-9)
    assert change[2] == pytest.approx(-mass * 9.81 * 0.102, rel=1e-5)  # gravity's, over the 51 ticks
