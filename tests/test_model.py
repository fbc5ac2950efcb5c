"""MuJoCo and Pinocchio, built from the one description, agree with each other and with the facts."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from robot.constants import (
    FOOT_NAMES,
    JOINT_LOWER,
    JOINT_NAMES,
    JOINT_UPPER,
    STAND_POSE,
    TORQUE_LIMIT,
    TOTAL_MASS,
    VELOCITY_LIMIT,
)
from robot.model import build_mujoco_spec, reset_to_stand, stand_trunk_height


def random_state(rng, nudge_limits=True):
    qpos = np.zeros(19)
    qpos[0:3] = rng.uniform(-1, 1, 3) + [0, 0, 0.5]
    quat = rng.normal(size=4)
    qpos[3:7] = quat / np.linalg.norm(quat)
    qpos[7:] = rng.uniform(JOINT_LOWER, JOINT_UPPER)
    qvel = rng.normal(size=18)
    return qpos, qvel


def test_total_mass(mj, kin):
    model, _, _ = mj
    assert model.body_mass.sum() == pytest.approx(TOTAL_MASS, abs=1e-9)
    assert kin.mass == pytest.approx(TOTAL_MASS, abs=1e-9)


def test_limits_from_description(mj):
    model, _, index = mj
    jids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in JOINT_NAMES]
    np.testing.assert_allclose(model.jnt_range[jids], np.c_[JOINT_LOWER, JOINT_UPPER])
    np.testing.assert_allclose(model.jnt_actfrcrange[jids], [[-TORQUE_LIMIT, TORQUE_LIMIT]] * 12)
    np.testing.assert_allclose(model.actuator_ctrlrange[index.act_kd], [[-VELOCITY_LIMIT, VELOCITY_LIMIT]] * 12)
    assert model.opt.timestep <= 0.0005


def test_foot_friction_and_contact_filter(mj):
    model, _, index = mj
    for g in index.foot_geom:
        # MuJoCo takes the max of the two geoms' friction: foot-ground = 0.6
        assert max(model.geom_friction[g, 0], model.geom_friction[index.ground_geom, 0]) == 0.6
    for g in index.robot_geoms:
        assert model.geom_contype[g] & model.geom_conaffinity[index.ground_geom]
        for h in index.robot_geoms:
            assert not (model.geom_contype[g] & model.geom_conaffinity[h])


def composite_inertia_mujoco(model, data):
    """Whole-body inertia about the whole-body COM, world axes, from MuJoCo's per-body inertias."""
    mass = model.body_mass
    com = (mass[:, None] * data.xipos).sum(0) / mass.sum()
    inertia = np.zeros((3, 3))
    for b in range(1, model.nbody):
        rot = data.ximat[b].reshape(3, 3)
        r = data.xipos[b] - com
        inertia += rot @ np.diag(model.body_inertia[b]) @ rot.T + mass[b] * (r @ r * np.eye(3) - np.outer(r, r))
    return com, inertia


def test_composite_inertia_at_stand(mj, kin):
    model, data, index = mj
    reset_to_stand(model, data, index)
    com_mj, inertia_mj = composite_inertia_mujoco(model, data)
    q, v = kin.state_map.mujoco_to_pinocchio(data.qpos, data.qvel)
    pin.ccrba(kin.model, kin.data, q, v)
    np.testing.assert_allclose(kin.data.com[0], com_mj, atol=1e-9)
    np.testing.assert_allclose(kin.data.Ig.inertia, inertia_mj, atol=1e-9)
    # the lumped SRB inertia of the authors' controller is of this size (docs/sources.md, "Force distribution (QP)")
    assert np.allclose(np.diag(inertia_mj), [0.147, 0.334, 0.346], atol=0.01)


def test_feet_and_jacobians_agree_at_random_configurations(mj, kin):
    model, data, index = mj
    rng = np.random.default_rng(1)
    jacp = np.zeros((3, model.nv))
    for _ in range(60):
        qpos, qvel = random_state(rng)
        data.qpos[:] = qpos
        data.qvel[:] = qvel
        mujoco.mj_forward(model, data)
        q, v = kin.state_map.mujoco_to_pinocchio(qpos, qvel)
        kin.update(q, v)
        # the linear map qvel -> v at this configuration, to compare Jacobians in one layout
        basis = np.array([kin.state_map.mujoco_to_pinocchio(qpos, e)[1] for e in np.eye(18)]).T
        for leg in range(4):
            site = index.foot_site[leg]
            np.testing.assert_allclose(kin.positions[leg], data.site_xpos[site], atol=1e-9)
            mujoco.mj_jacSite(model, data, jacp, None, site)
            np.testing.assert_allclose(kin.jacobians[leg] @ basis, jacp, atol=1e-9)
            vel = np.zeros(6)
            mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, site, vel, 0)
            np.testing.assert_allclose(kin.velocities[leg], vel[3:], atol=1e-9)


def test_state_conversion_round_trip(kin):
    rng = np.random.default_rng(2)
    for _ in range(20):
        qpos, qvel = random_state(rng)
        q, v = kin.state_map.mujoco_to_pinocchio(qpos, qvel)
        back = kin.state_map.pinocchio_to_mujoco(q, v)
        np.testing.assert_allclose(back[0], qpos, atol=1e-12)
        np.testing.assert_allclose(back[1], qvel, atol=1e-12)
        assert kin.model.names[kin.model.joints[kin.model.getJointId("FL_hip_joint")].id] == "FL_hip_joint"


def test_foot_jacobian_matches_finite_differences(kin):
    rng = np.random.default_rng(3)
    eps = 1e-6
    for _ in range(10):
        qpos, qvel = random_state(rng)
        q, v = kin.state_map.mujoco_to_pinocchio(qpos, qvel)
        kin.update(q, v)
        jac = kin.jacobians.copy()
        numeric = np.zeros((4, 3, 18))
        for k in range(18):
            dv = np.zeros(18)
            dv[k] = eps
            kin.update(pin.integrate(kin.model, q, dv), v)
            plus = kin.positions.copy()
            kin.update(pin.integrate(kin.model, q, -dv), v)
            numeric[:, :, k] = (plus - kin.positions) / (2 * eps)
        np.testing.assert_allclose(jac, numeric, atol=1e-7)


def test_feet_are_frames(kin):
    for name in FOOT_NAMES:
        assert kin.model.existFrame(name)


def drop_and_settle(model, data, index, height, seconds):
    reset_to_stand(model, data, index, height=height)
    deepest = 0.0
    heights = []
    for _ in range(int(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)
        if data.ncon:
            deepest = max(deepest, -float(data.contact.dist[: data.ncon].min()))
        heights.append(data.qpos[2])
    return deepest, np.array(heights)


def test_drop_from_40cm_lands_and_settles(mj):
    model, data, index = mj
    deepest, heights = drop_and_settle(model, data, index, 0.4, 3.0)
    assert np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()
    assert deepest < 0.002, f"penetration {deepest * 1000:.2f} mm"
    feet_in_contact = {g for g in data.contact.geom[: data.ncon].ravel() if g in set(index.foot_geom.tolist())}
    assert feet_in_contact == set(index.foot_geom.tolist())
    assert np.linalg.norm(data.qvel) < 1e-2  # settled
    # only the feet touch the ground once settled
    assert set(data.contact.geom[: data.ncon].ravel()) <= set(index.foot_geom.tolist()) | {index.ground_geom}


def test_stand_pose_holds_height(mj):
    model, data, index = mj
    _, heights = drop_and_settle(model, data, index, None, 5.0)
    assert heights.max() - heights.min() < 0.01
    assert abs(heights[-1] - stand_trunk_height()) < 0.01
    np.testing.assert_allclose(data.qpos[index.qpos_joint], STAND_POSE, atol=0.05)


def test_bad_arguments():
    with pytest.raises(ValueError, match="timestep"):
        build_mujoco_spec(timestep=0.002)
    with pytest.raises(ValueError, match="scene"):
        build_mujoco_spec(scene="moon")
