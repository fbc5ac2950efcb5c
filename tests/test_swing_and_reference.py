"""Swing trajectory, foot placement, the SLIP hip law (paper eq. 2) and the impulse plan."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controller.stance import ImpulsePlan, SlipCoefficients, hip_height_reference
from controller.swing import cycloid, foothold


def test_cycloid_endpoints_and_velocities():
    start, end = np.array([0.1, -0.13, 0.02]), np.array([0.35, -0.12, 0.023])
    p0, v0 = cycloid(start, end, 0.0, 0.17, 0.08)
    p1, v1 = cycloid(start, end, 1.0, 0.17, 0.08)
    np.testing.assert_allclose(p0, start, atol=1e-12)
    np.testing.assert_allclose(p1, end, atol=1e-12)
    np.testing.assert_allclose(v0, 0.0, atol=1e-12)
    np.testing.assert_allclose(v1, 0.0, atol=1e-9)
    pm, _ = cycloid(start, end, 0.5, 0.17, 0.08)
    assert pm[2] == pytest.approx((start[2] + end[2]) / 2 + 0.08)
    # velocity is the derivative of position along the swing
    for ph in (0.1, 0.37, 0.8):
        dp = (cycloid(start, end, ph + 1e-6, 0.17, 0.08)[0] - cycloid(start, end, ph - 1e-6, 0.17, 0.08)[0]) / (
            2e-6 * 0.17
        )
        np.testing.assert_allclose(cycloid(start, end, ph, 0.17, 0.08)[1], dp, rtol=1e-5, atol=1e-7)


def test_raibert_neutral_point():
    """At the commanded speed the foot lands where the neutral point (trunk origin plus its offset in the
    heading frame) will be after the rest of the swing plus half a stance."""
    trunk = np.array([1.0, 0.0, 0.3])
    v = np.array([0.5, 0.0, 0.0])
    yaw = 0.2
    heading = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1.0]])
    neutral = np.array([0.18, 0.13, 0.0])
    lead = 0.05 + 0.024
    p = foothold(trunk, v, v, heading, neutral, 0.005, 0.005, lead, 0.02)
    np.testing.assert_allclose(p, [*(trunk[:2] + (heading @ neutral)[:2] + v[:2] * lead), 0.02], atol=1e-12)
    faster = foothold(trunk, np.array([0.7, 0, 0]), v, heading, neutral, 0.1, 0.005, lead, 0.02)
    assert faster[0] > p[0] + 0.2 * lead  # too fast: the foot goes further ahead


def test_slip_law_matches_eq2():
    c = SlipCoefficients()
    for v in (0.5, 1.5, 2.5):
        z_mid, zd_mid = hip_height_reference(0.0242, 0.0484, v, c)
        assert z_mid == pytest.approx(-(c.a1 + c.a2 * v) + (c.a3 - c.a4 * v))
        assert zd_mid == pytest.approx(0.0, abs=1e-12)
        z0, _ = hip_height_reference(0.0, 0.0484, v, c)
        assert z0 == pytest.approx(c.a3 - c.a4 * v)
        h = 1e-7
        num = (hip_height_reference(0.01 + h, 0.0484, v, c)[0] - hip_height_reference(0.01 - h, 0.0484, v, c)[0]) / (
            2 * h
        )
        assert hip_height_reference(0.01, 0.0484, v, c)[1] == pytest.approx(num, rel=1e-6)
    # the authors' values at 0.5 m/s (docs/sources.md, "Hip-height law (eq. 2)"): minimum 0.28375 m
    assert hip_height_reference(0.0242, 0.0484, 0.5, c)[0] == pytest.approx(0.28375)


@pytest.mark.parametrize("exponent", [0.5, 1.0])
@pytest.mark.parametrize("gamma, rear_offset", [(0.22, 0.5), (0.3, 0.36)])
def test_impulse_plan_carries_the_weight_and_balances_pitch(exponent, gamma, rear_offset):
    m, T = 12.777, 0.22
    plan = ImpulsePlan(gamma, gamma, rear_offset, T, m, 0.3475, -0.0078, 0.1805, 0.02, exponent)
    n = 20000
    t = (np.arange(n) + 0.5) / n * gamma * T
    dt = gamma * T / n
    front = sum(plan.vertical_force("front", ti) for ti in t) * dt
    rear = sum(plan.vertical_force("rear", ti) for ti in t) * dt
    assert front + rear == pytest.approx(m * 9.81 * T, rel=1e-4)
    assert front * plan.d_front == pytest.approx(rear * plan.d_rear, rel=1e-4)
    phases = (np.arange(2000) + 0.5) / 2000
    refs = np.array([plan.pitch(ph) for ph in phases])
    assert refs[:, 1].mean() == pytest.approx(0.0, abs=1e-9)
    assert refs[:, 0].mean() == pytest.approx(0.02, abs=1e-4)
    # the pitch rate reference is the derivative of the pitch reference
    slope = np.gradient(refs[:, 0], phases * T)
    assert np.abs(slope[5:-5] - refs[5:-5, 1]).max() < 0.05 * np.abs(refs[:, 1]).max()
    assert math.isfinite(plan.pitch_amplitude) and plan.pitch_amplitude > 0


@pytest.mark.parametrize("profile", [0, 1, 2], ids=["cycloid", "cubic", "trapezoid"])
def test_swing_profiles_with_a_touchdown_speed(profile):
    """The profiles and the descent term: the ends as the cycloid's but the foot falling at the touchdown
    speed as the swing ends; velocity the derivative of position; the horizontal peak speed 2 (cycloid),
    1.5 (cubic) and 4/3 (trapezoid) times the mean, and the peak acceleration 2 pi, 6 and 16/3 mean/T."""
    from controller.swing import cycloid_point

    start, end, T, h, descent = np.array([0.1, -0.13, 0.02]), np.array([0.4, -0.12, 0.02]), 0.17, 0.08, 0.45

    def at(ph):
        p, v = np.empty(3), np.empty(3)
        cycloid_point(start, end, ph, T, h, p, v, descent, profile)
        return p, v

    p0, v0 = at(0.0)
    p1, v1 = at(1.0)
    np.testing.assert_allclose(p0, start, atol=1e-12)
    np.testing.assert_allclose(p1, end, atol=1e-12)
    np.testing.assert_allclose(v0, 0.0, atol=1e-12)
    np.testing.assert_allclose(v1[:2], 0.0, atol=1e-9)
    assert v1[2] == pytest.approx(-descent)
    for ph in (0.1, 0.37, 0.8, 0.97):
        dp = (at(ph + 1e-6)[0] - at(ph - 1e-6)[0]) / (2e-6 * T)
        np.testing.assert_allclose(at(ph)[1], dp, rtol=1e-5, atol=1e-7)
    peak = max(abs(at(ph)[1][0]) for ph in np.linspace(0, 1, 201))
    mean = (end[0] - start[0]) / T
    assert peak / mean == pytest.approx((2.0, 1.5, 4.0 / 3.0)[profile], rel=1e-3)
    phases = np.linspace(0.001, 0.999, 999)
    acceleration = max(abs(at(ph + 1e-6)[1][0] - at(ph - 1e-6)[1][0]) / (2e-6 * T) for ph in phases)
    assert acceleration / (mean / T) == pytest.approx((2 * math.pi, 6.0, 16.0 / 3.0)[profile], rel=1e-2)


@pytest.mark.parametrize("profile", [0, 1, 2], ids=["cycloid", "cubic", "trapezoid"])
def test_the_swing_acceleration_is_the_velocity_derivative(profile):
    """``cycloid_acceleration`` (the swing feed-forward's) against central differences of
    ``cycloid_point``'s velocity at phases away from the trapezoid's kinks; zero outside the swing."""
    from controller.swing import cycloid_acceleration, cycloid_point

    start, end, T, h, descent = np.array([0.1, -0.13, 0.02]), np.array([0.4, -0.12, 0.02]), 0.17, 0.08, 0.45

    def velocity(ph):
        p, v = np.empty(3), np.empty(3)
        cycloid_point(start, end, ph, T, h, p, v, descent, profile)
        return v

    a = np.empty(3)
    for ph in (0.05, 0.2, 0.37, 0.6, 0.8, 0.97):
        cycloid_acceleration(start, end, ph, T, h, a, descent, profile)
        dv = (velocity(ph + 1e-6) - velocity(ph - 1e-6)) / (2e-6 * T)
        np.testing.assert_allclose(a, dv, rtol=1e-5, atol=1e-4)
    for ph in (-0.1, 1.2):
        cycloid_acceleration(start, end, ph, T, h, a, descent, profile)
        np.testing.assert_array_equal(a, 0.0)


def test_touchdown_servo_trims_the_next_swing():
    """An early landing (sensed at 90 % of the swing) raises the leg's next swing end, a late one (sensed
    5 ticks into the stance) lowers it, by the gain times the error times the descent speed; lift-off
    chatter early in the swing is not a landing; the trim stays within its limit."""
    from controller.bounding import LEG_MEMORY, touchdown_servo
    from controller.swing import SwingParameters

    sw = SwingParameters(touchdown_speed=0.4, touchdown_servo=0.5, trim_limit=0.02).record(0.02).view(np.recarray)[0]
    mem = np.zeros(1, LEG_MEMORY).view(np.recarray)[0]
    dt, swing_time, stance_time = 0.002, 0.17, 0.05
    touchdown_servo(mem, 0, False, True, 0.1, swing_time, stance_time, dt, sw)  # chatter after lift-off
    assert mem.trim[0] == 0.0 and mem.landed[0] == 0
    touchdown_servo(mem, 0, False, True, 0.9, swing_time, stance_time, dt, sw)
    early = 0.1 * swing_time + 0.5 * dt
    assert mem.trim[0] == pytest.approx(0.5 * 0.4 * early) and mem.landed[0] == 1
    touchdown_servo(mem, 0, False, True, 0.95, swing_time, stance_time, dt, sw)  # counted once per swing
    assert mem.trim[0] == pytest.approx(0.5 * 0.4 * early)
    # next swing: lands late, seen at the 6th stance tick
    touchdown_servo(mem, 0, False, False, 0.2, swing_time, stance_time, dt, sw)
    mem.stance_ticks[0] = 6
    touchdown_servo(mem, 0, True, True, 0.1, swing_time, stance_time, dt, sw)
    assert mem.trim[0] == pytest.approx(0.5 * 0.4 * (early - (5 * dt - 0.5 * dt)))
    mem.trim[0] = 0.019
    touchdown_servo(mem, 0, False, False, 0.2, swing_time, stance_time, dt, sw)
    touchdown_servo(mem, 0, False, True, 0.6, swing_time, stance_time, dt, sw)
    assert mem.trim[0] == pytest.approx(0.02)


@pytest.mark.parametrize("swing_time", [0.08, 0.12, 0.17, 0.30])
def test_the_step_keeps_its_peak_speed_and_acceleration(swing_time):
    """The bump's height obeys both caps, measured by finite differences on the bump that ``cycloid`` draws
    with that height (a swing from a point to itself, no descent term: the bump alone, which is what the
    caps bound): peak vertical speed <= the speed cap, peak acceleration <= the acceleration cap, the
    binding cap met, and the full step kept where neither binds."""
    from controller.swing import step_height

    start = end = np.zeros(3)
    for speed_cap, accel_cap in ((0.0, 55.0), (1.5, 0.0), (1.5, 55.0), (0.0, 0.0)):
        h = step_height(0.08, speed_cap, accel_cap, swing_time)
        n = 4001
        t = np.linspace(0.0, swing_time, n)
        z = np.array([cycloid(start, end, ti / swing_time, swing_time, h)[0][2] for ti in t])
        dt = t[1] - t[0]
        v, a = np.gradient(z, dt), np.diff(z, 2) / dt**2
        if speed_cap:
            assert np.abs(v).max() <= speed_cap * (1 + 1e-4)
        if accel_cap:
            assert np.abs(a).max() <= accel_cap * (1 + 1e-4)
        binding = [np.abs(v).max() / speed_cap if speed_cap else 0.0, np.abs(a).max() / accel_cap if accel_cap else 0.0]
        assert h == pytest.approx(0.08) or max(binding) == pytest.approx(1.0, rel=1e-3)
    # 55 m/s^2 keeps the 8 cm step for swings of 0.17 s and longer only
    assert (step_height(0.08, 0.0, 55.0, swing_time) == 0.08) == (swing_time >= 0.17)


def test_the_swing_speed_governor_keeps_rate_targets_and_pushes_within_the_limit():
    """``swing.joint_speed_limit``: every rate target of a swing leg within +-limit, and a joint already faster
    than the limit gets none of the Cartesian force's torque that would speed it up; a joint below the limit
    keeps its torque.  Without the governor the same state asks for rates beyond the limit and pushes the
    fast joint further (so the check can fail)."""
    from controller.bounding import TICK
    from controller.kinematics import new_state
    from controller.swing import SwingParameters, swing_leg
    from robot.constants import HIP_OFFSETS

    leg, limit = 2, 17.0  # RR
    state = new_state()
    s = state[0]
    s["rotation"] = np.eye(3)
    s["position"] = [0.0, 0.0, 0.30]
    s["velocity"] = [-6.0, 0.0, 0.0]  # the trunk running back under a still goal: large rate targets
    s["omega"] = [0.0, -6.0, 0.0]  # pitching, as at a fast bound's rear touchdown
    foot = np.array(s["position"]) + HIP_OFFSETS[leg] + [0.05, -0.08, -0.25]
    s["foot_position"][leg] = foot
    s["foot_velocity"][leg] = [-3.0, 0.0, 1.0]
    s["leg_jacobian"][leg] = [[0.0, -0.25, -0.12], [0.25, 0.0, 0.0], [0.05, 0.1, 0.18]]

    def command(joint_speed_limit, joint_velocity):
        s["joint_velocity"][3 * leg : 3 * leg + 3] = joint_velocity
        swing = SwingParameters(joint_speed_limit=joint_speed_limit).record(0.02)
        tick = np.zeros(1, TICK)
        start = foot - [0.05, 0.0, 0.0]
        swing_leg(state, leg, start, 0.9, 0.05, 0.17, np.eye(3), np.array([2.5, 0.0, 0.0]), swing, tick)
        j = slice(3 * leg, 3 * leg + 3)
        return tick[0]["tau_ff"][j].copy(), tick[0]["qd_des"][j].copy()

    tau, rates = command(None, np.zeros(3))
    assert np.abs(rates).max() > limit and np.abs(tau).min() > 0.0
    fast = np.array([25.0 * math.copysign(1.0, tau[0]), 5.0 * math.copysign(1.0, tau[1]), 0.0])
    tau_free, _ = command(None, fast)
    assert tau_free[0] * fast[0] > 0.0  # ungoverned, the fast joint is pushed faster
    tau_gov, rates_gov = command(limit, fast)
    assert np.abs(rates_gov).max() <= limit
    np.testing.assert_allclose(rates_gov, np.clip(rates, -limit, limit))
    assert tau_gov[0] == 0.0  # beyond the limit: no push
    np.testing.assert_array_equal(tau_gov[1:], tau_free[1:])  # below it: the torque as without the governor
    # slowing a fast joint is kept: the same joint moving the other way
    tau_back, _ = command(limit, -fast)
    assert tau_back[0] == tau_free[0]
