"""Closed-form leg kinematics: IK inverts FK, the Jacobian is the derivative, and both agree with
Pinocchio's full model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controller.linalg import quaternion_matrix
from robot.constants import HIP_OFFSETS, JOINT_LOWER_LEG, JOINT_UPPER_LEG, LEG_SIDE, STAND_POSE_LEG
from robot.legs import UnreachableError, leg_fk, leg_ik, leg_jacobian


def sample_branch(rng, n):
    """Joint samples inside the limits on the knee-backward branch with the foot below the abduction
    axis (the workspace the controller uses)."""
    out = []
    while len(out) < n:
        q = rng.uniform(JOINT_LOWER_LEG, JOINT_UPPER_LEG)
        if -math.cos(q[1]) - math.cos(q[1] + q[2]) < -1e-3:
            out.append(q)
    return out


@pytest.mark.parametrize("side", [-1, 1])
def test_ik_inverts_fk(side):
    rng = np.random.default_rng(side + 5)
    for q in sample_branch(rng, 2000):
        np.testing.assert_allclose(leg_ik(leg_fk(q, side), side), q, atol=1e-9)


@pytest.mark.parametrize("side", [-1, 1])
def test_fk_of_ik_is_identity_on_reachable_points(side):
    rng = np.random.default_rng(side + 7)
    n = 0
    while n < 2000:
        p = rng.uniform([-0.4, -0.4, -0.45], [0.4, 0.4, 0.1])
        try:
            q = leg_ik(p, side)
        except UnreachableError:
            continue
        n += 1
        np.testing.assert_allclose(leg_fk(q, side), p, atol=1e-10)


@pytest.mark.parametrize("side", [-1, 1])
def test_jacobian_is_derivative(side):
    rng = np.random.default_rng(11)
    eps = 1e-6
    for q in sample_branch(rng, 200):
        numeric = np.stack([(leg_fk(q + eps * e, side) - leg_fk(q - eps * e, side)) / (2 * eps) for e in np.eye(3)], 1)
        np.testing.assert_allclose(leg_jacobian(q, side), numeric, atol=1e-8)


def test_unreachable_points():
    for p in ([0.0, 0.0, -0.5], [0.3, 0.1, -0.35], [0.0, 0.0, 0.0]):
        with pytest.raises(UnreachableError, match="m"):
            leg_ik(np.array(p), 1)
        q = leg_ik(np.array(p), 1, clamp=True)
        assert np.isfinite(q).all()
    with pytest.raises(UnreachableError, match="finite"):
        leg_ik(np.array([np.nan, 0, -0.3]), 1)
    # the clamp stretches the leg towards the point
    q = leg_ik(np.array([0.0, 0.0838, -0.5]), 1, clamp=True)
    np.testing.assert_allclose(leg_fk(q, 1), [0.0, 0.0838, -0.4], atol=1e-12)


def test_stand_pose_foot_position():
    # docs/sources.md, "Start-up and stand": the foot-sphere centre is 0.2904 m below and 0.0246 m ahead of the hip
    p = leg_fk(STAND_POSE_LEG, 1)
    assert p[0] == pytest.approx(0.0246, abs=1e-4)
    assert p[2] == pytest.approx(-0.2904, abs=1e-4)


def test_closed_form_matches_pinocchio(kin):
    rng = np.random.default_rng(13)
    for _ in range(50):
        qpos = np.zeros(19)
        qpos[0:3] = rng.normal(size=3)
        quat = rng.normal(size=4)
        qpos[3:7] = quat / np.linalg.norm(quat)
        qpos[7:] = rng.uniform(np.tile(JOINT_LOWER_LEG, 4), np.tile(JOINT_UPPER_LEG, 4))
        q, v = kin.state_map.mujoco_to_pinocchio(qpos, np.zeros(18))
        kin.update(q, v)
        rot = quaternion_matrix(qpos[3:7])
        for leg in range(4):
            qleg = qpos[7 + 3 * leg : 10 + 3 * leg]
            p_body = rot.T @ (kin.positions[leg] - qpos[0:3]) - HIP_OFFSETS[leg]
            np.testing.assert_allclose(leg_fk(qleg, LEG_SIDE[leg]), p_body, atol=1e-12)
            np.testing.assert_allclose(rot @ leg_jacobian(qleg, LEG_SIDE[leg]), kin.leg_jacobians[leg], atol=1e-12)
