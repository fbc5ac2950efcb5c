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
    # the authors' values at 0.5 m/s (controller.md table): minimum 0.28375 m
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
