"""The compiled per-tick code against independent computations: the chain kinematics against Pinocchio,
the contact read-out against MuJoCo's mj_contactForce, the legs kernel against the numpy swing laws,
leg IK and a LAPACK solve, the impulse wrench against its identities, the rotation log against
Rodrigues' formula, the gait kernel against PeriodicGait."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from controller import compiled
from controller.bounding import NOMINAL_FEET_XY, BoundingController, ControllerParams, JointCommand, RobotState
from controller.compiled import (
    S_COM,
    S_FOOT_POSITION,
    S_FOOT_VELOCITY,
    S_LEG_JACOBIAN,
    S_OMEGA,
    S_ROTATION,
    S_VELOCITY,
    gait_state,
    legs_command,
    rotation_log,
)
from controller.gait import BoundingGait, PeriodicGait
from controller.kinematics import ChainKinematics, leg_ik, quat_wxyz_to_matrix
from controller.reference import ImpulsePlan
from controller.swing import cycloid, raibert_foothold
from pipeline.plant import Plant
from pipeline.simulate import stand_command
from robot.constants import FOOT_GEOM_NAMES, FOOT_RADIUS, HIP_OFFSETS, LEG_SIDE, STAND_POSE
from robot.model import build_mujoco_model, build_pinocchio_model, reset_to_stand, set_joint_gains


def random_state(rng):
    qpos = np.zeros(19)
    qpos[:3] = rng.normal(size=3)
    quat = rng.normal(size=4)
    qpos[3:7] = quat / np.linalg.norm(quat)
    qpos[7:] = STAND_POSE + rng.uniform(-0.6, 0.6, 12)
    return qpos, rng.normal(size=18)


@pytest.fixture(scope="module")
def chain():
    return ChainKinematics(build_pinocchio_model())


def test_chain_kinematics_equals_pinocchio(chain, kin):
    rng = np.random.default_rng(11)
    assert chain.mass == pytest.approx(kin.mass, abs=1e-12)
    for _ in range(50):
        qpos, qvel = random_state(rng)
        x, finite = chain.state(qpos, qvel)
        assert finite
        q, v = kin.state_map.mujoco_to_pinocchio(qpos, qvel)
        kin.update(q, v)
        rot = quat_wxyz_to_matrix(qpos[3:7])
        np.testing.assert_allclose(x[S_ROTATION].reshape(3, 3), rot, atol=1e-14)
        np.testing.assert_allclose(x[S_OMEGA], rot @ qvel[3:6], atol=1e-12)
        np.testing.assert_allclose(x[S_FOOT_POSITION].reshape(4, 3), kin.positions, atol=1e-12)
        np.testing.assert_allclose(x[S_FOOT_VELOCITY].reshape(4, 3), kin.velocities, atol=1e-12)
        np.testing.assert_allclose(x[S_LEG_JACOBIAN].reshape(4, 3, 3), kin.leg_jacobians, atol=1e-12)
        np.testing.assert_allclose(x[S_COM], kin.com, atol=1e-12)
        s = RobotState(0.0, x)
        np.testing.assert_array_equal(s.joint_position, qpos[7:])
        np.testing.assert_array_equal(s.joint_velocity, qvel[6:])
    # on a treadmill: positions and velocities along x in the belt's frame, nothing else moves
    belt, _ = chain.state(qpos, qvel, 0.7, -1.5)
    shifted = x.copy()
    for part, delta in ((slice(0, 1), 0.7), (S_COM, 0.7), (S_VELOCITY, -1.5)):
        shifted[part.start] -= delta
    shifted[S_FOOT_POSITION.start : S_FOOT_POSITION.stop : 3] -= 0.7
    shifted[S_FOOT_VELOCITY.start : S_FOOT_VELOCITY.stop : 3] += 1.5
    np.testing.assert_allclose(belt, shifted, atol=1e-14)
    qpos[9] = math.nan
    assert not chain.state(qpos, qvel)[1]


def test_chain_kinematics_rejects_other_trees():
    model = build_pinocchio_model()
    model.names[3] = "a_renamed_joint"  # the FL thigh
    with pytest.raises(ValueError, match="FL_foot: expected the chain"):
        ChainKinematics(model)


def test_contact_forces_equal_mj_contact_force():
    model = build_mujoco_model()
    plant = Plant(model)
    reset_to_stand(model, plant.data, plant.index, height=0.4)
    seen, deepest_seen = 0, 0.0
    for _ in range(400):  # a drop onto the feet: impacts, sliding, settling
        plant.apply(stand_command())
        plant.advance(0.002)
        m, d = plant.model, plant.data
        expected = np.zeros((4, 3))
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            if plant.index.ground_geom not in (g1, g2):
                continue
            other, sign = (g2, 1.0) if g1 == plant.index.ground_geom else (g1, -1.0)
            leg = list(plant.index.foot_geom).index(other)
            mujoco.mj_contactForce(m, d, i, f6)
            expected[leg] += sign * (c.frame.reshape(3, 3).T @ f6[:3])
        forces, body, deepest, finite = plant.contact_forces()
        np.testing.assert_allclose(forces, expected, atol=1e-9)
        # the physics tick's read-out (MuJoCo's contact sensors) is the same
        np.testing.assert_allclose(plant.foot_force, expected, atol=1e-9)
        assert body == "" and finite
        assert plant.body_contact == "" and plant.finite
        if d.ncon:
            assert deepest == pytest.approx(max(0.0, -d.contact.dist[: d.ncon].min()))
            deepest_seen = max(deepest_seen, deepest)
            assert plant.max_penetration == pytest.approx(deepest_seen)
            seen += 1
    assert seen > 300
    assert plant.foot_force[:, 2].sum() == pytest.approx(9.81 * 12.777, rel=0.05)  # standing: the weight
    # limp joints: the robot folds until something other than a foot is on the ground
    limp = JointCommand(np.zeros(12), STAND_POSE, np.zeros(12), np.zeros(12), np.zeros(12))
    for _ in range(1000):
        plant.apply(limp)
        plant.advance(0.002)
        if plant.body_contact:
            break
    assert plant.body_contact and plant.body_contact == plant.contact_forces()[1]
    assert plant.body_contact not in FOOT_GEOM_NAMES


def test_legs_kernel_equals_the_numpy_laws(chain):
    """Every output of ``legs_command`` recomputed with the readable numpy laws (swing.cycloid,
    swing.raibert_foothold, kinematics.leg_ik, np.linalg.solve)."""
    rng = np.random.default_rng(5)
    p = ControllerParams()
    gait = BoundingGait(0.22, 0.5, 0.22).periodic(0.002)
    ctrl = BoundingController(p, gait, 0.002, foot_plane_height=FOOT_RADIUS)
    duty = np.asarray(gait.duty_factors)
    for _ in range(40):
        qpos, qvel = random_state(rng)
        qpos[3:7] = [1.0, 0.0, rng.normal(0, 0.05), rng.normal(0, 0.1)]
        qpos[3:7] /= np.linalg.norm(qpos[3:7])
        x, _ = chain.state(qpos, qvel)
        s = RobotState(0.0, x)
        contact = rng.uniform(size=4) < 0.5
        phase = rng.uniform(size=4)
        sensor = rng.uniform(size=4) < 0.5
        forces = rng.normal(size=(4, 3)) * 50
        yaw = rng.normal(0, 0.2)
        heading = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1.0]])
        v_cmd = heading[:, 0] * 1.5
        ticks0, was0, start0 = rng.integers(0, 30, 4), rng.uniform(size=4) < 0.5, rng.normal(size=(4, 3))
        ticks, was, start = ticks0.copy(), was0.copy(), start0.copy()
        out = np.empty(compiled.LEGS_OUT_SIZE)
        legs_command(
            contact, phase, forces, heading, v_cmd, x, sensor, True, duty, 0.22, 0.002,
            ticks, was, start, ctrl._legs_const, ctrl._legs_prm, out,
        )  # fmt: skip
        tau, q_des, qd_des, kp, kd = (out[12 * k : 12 * k + 12].reshape(4, 3) for k in range(5))
        targets = out[60:72].reshape(4, 3)
        # independent: the numpy laws, leg by leg
        jac, feet = s.leg_jacobian, s.foot_position
        stance_time, swing_time = duty * 0.22, (1 - duty) * 0.22
        exp_ticks = np.where(contact, np.where(was0, ticks0 + 1, 1), 0)
        np.testing.assert_array_equal(ticks, exp_ticks)
        np.testing.assert_array_equal(was, contact)
        exp_start = np.where((~contact & was0)[:, None], feet, start0)
        np.testing.assert_allclose(start, exp_start)
        offsets = np.array([p.swing.foothold_offset_front] * 2 + [p.swing.foothold_offset_rear] * 2)
        neutral = np.column_stack([NOMINAL_FEET_XY[:, 0] + offsets, NOMINAL_FEET_XY[:, 1], np.zeros(4)])
        k_fwd = np.array([p.swing.k_forward_front] * 2 + [p.swing.k_forward_rear] * 2)
        for leg in range(4):
            swing = not contact[leg] and not (sensor[leg] and phase[leg] >= p.early_contact_phase)
            j = jac[leg]
            if contact[leg]:
                ramp = math.tanh(p.force_ramp * exp_ticks[leg] * 0.002 / stance_time[leg])
                np.testing.assert_allclose(tau[leg], -j.T @ forces[leg] * ramp, atol=1e-10)
            if not swing:
                if not contact[leg]:
                    np.testing.assert_array_equal(tau[leg], 0.0)
                np.testing.assert_array_equal(q_des[leg], qpos[7 + 3 * leg : 10 + 3 * leg])
                np.testing.assert_array_equal(kp[leg], p.stance_joint_kp)
                np.testing.assert_array_equal(qd_des[leg], 0.0)
                np.testing.assert_array_equal(targets[leg], feet[leg])
                continue
            end = raibert_foothold(
                s.position + heading @ neutral[leg],
                s.velocity,
                v_cmd,
                (1 - phase[leg]) * swing_time[leg],
                stance_time[leg],
                k_fwd[leg],
                p.swing.k_lateral,
                FOOT_RADIUS + p.swing.touchdown_height,
            )
            goal, goal_vel = cycloid(exp_start[leg], end, phase[leg], swing_time[leg], p.swing.step_height)
            f = p.swing_kp_cartesian * (goal - feet[leg]) + p.swing_kd_cartesian * (goal_vel - s.foot_velocity[leg])
            np.testing.assert_allclose(targets[leg], goal, atol=1e-12)
            np.testing.assert_allclose(tau[leg], j.T @ f, atol=1e-9)
            rel = goal_vel - s.velocity - np.cross(s.angular_velocity, feet[leg] - s.position)
            rates = np.linalg.solve(j.T @ j + 1e-6 * np.eye(3), j.T @ rel)
            np.testing.assert_allclose(qd_des[leg], rates, rtol=1e-7, atol=1e-7)
            body = s.rotation.T @ (goal - s.position) - HIP_OFFSETS[leg]
            np.testing.assert_allclose(q_des[leg], leg_ik(body, LEG_SIDE[leg], clamp=True), atol=1e-12)
            np.testing.assert_array_equal(kp[leg], p.swing_joint_kp)
            np.testing.assert_array_equal(kd[leg], p.swing_joint_kd)


@pytest.mark.parametrize("rear", [False, True])
def test_impulse_wrench_identities(chain, rear):
    """At zero tracking errors the impulse law asks for exactly the planned vertical force at the pair's
    feet: force (0, 0, F_plan), moment lever x force (c = 1: no balancing horizontal force)."""
    qpos = np.zeros(19)
    qpos[:3] = [0.3, 0.0, 0.3]
    qpos[3:7] = [math.cos(0.05), 0.0, math.sin(0.05), 0.0]  # pitched 0.1 rad
    qpos[7:] = STAND_POSE
    qvel = np.zeros(18)
    qvel[0], qvel[4] = 0.5, 0.3
    x, _ = chain.state(qpos, qvel)
    s = RobotState(0.0, x)
    rot, omega = s.rotation, s.angular_velocity
    plan = ImpulsePlan(0.22, 0.22, 0.5, 0.22, 12.777, 0.3475, 0.0, 0.1805, profile_exponent=0.5)
    contact = np.array([not rear, not rear, rear, rear])
    a = 2 if rear else 0
    hip_body = (-1 if rear else 1) * 0.1805 * rot[:, 0]
    prm = np.zeros(compiled.WP_SIZE)
    prm[compiled.WP_MASS], prm[compiled.WP_PITCH_INERTIA] = 12.777, 0.3475
    prm[compiled.WP_PITCH_FORCE_KP], prm[compiled.WP_PITCH_FORCE_KD] = 100.0, 10.0
    prm[compiled.WP_SHARE_GAIN], prm[compiled.WP_SHARE_MAX] = 1.5, 0.3
    prm[compiled.WP_SHARE_FRONT], prm[compiled.WP_SHARE_REAR] = plan.share_front, plan.share_rear
    prm[compiled.WP_DUTY_FRONT], prm[compiled.WP_DUTY_REAR] = plan.duty
    prm[compiled.WP_STRIDE], prm[compiled.WP_PROFILE_MEAN], prm[compiled.WP_EXPONENT] = 0.22, plan.profile_mean, 0.5
    prm[compiled.WP_BALANCE] = 0.0
    prm[compiled.WP_PITCH_REF] = math.asin(-rot[2, 0])
    prm[compiled.WP_PITCH_RATE_REF] = omega[1]
    prm[compiled.WP_TIME_IN_STANCE] = 0.02
    gains = np.array([[70, 70, 70], [20, 20, 20], [400, 100, 400], [50, 10, 50]], dtype=float)
    limits = np.array([[70, 50, 90], [160, 660, 160], [0.132, 0.3475, 0.3775]], dtype=float)
    wrench = compiled.impulse_wrench(
        x, contact, rear, np.eye(3), s.position + hip_body, s.velocity + np.cross(omega, hip_body),
        s.velocity.copy(), gains, limits, rot.copy(), omega.copy(), prm,
    )  # fmt: skip
    fz = plan.vertical_force("rear" if rear else "front", 0.02)
    assert fz > 12.777 * 9.81  # carries more than the weight while half the stride is in flight
    np.testing.assert_allclose(wrench[:3], [0.0, 0.0, fz], atol=1e-9)
    lever = (s.foot_position[a] + s.foot_position[a + 1]) / 2 - s.com
    np.testing.assert_allclose(wrench[3:], np.cross(lever, wrench[:3]), atol=1e-9)


def test_rotation_log_inverts_rodrigues():
    rng = np.random.default_rng(3)
    for angle in [1e-8, 1e-3, 0.5, 2.0, 3.0, math.pi - 1e-7]:
        for _ in range(5):
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
            r = np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k
            w = rotation_log(r)
            if angle > math.pi - 1e-6:  # the axis's sign is undetermined at pi
                w = w if w @ axis > 0 else -w
            np.testing.assert_allclose(w, angle * axis, atol=1e-6 if angle > 3 else 1e-10)


def test_gait_kernel_equals_periodic_gait():
    rng = np.random.default_rng(4)
    gait = PeriodicGait((0.3, 0.25, 0.4, 0.35), (0.0, 0.1, 0.55, 0.6), 0.24)
    offsets, duty = np.asarray(gait.offsets), np.asarray(gait.duty_factors)
    contact, phase = np.empty(4, dtype=bool), np.empty(4)
    for t in rng.uniform(0, 10, 500):
        stride_phase, mask = gait_state(t, gait.stride_duration, offsets, duty, contact, phase)
        assert stride_phase == pytest.approx(gait.stride_phase(t), abs=1e-12)
        for leg in range(4):
            c, ph = gait.leg_state(leg, t)
            assert contact[leg] == c and bool(mask >> leg & 1) == c
            assert phase[leg] == pytest.approx(ph, abs=1e-12)


def test_tick_references():
    yaw, pitch = 0.3, -0.2
    rot = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1.0]])
    x = np.zeros(compiled.S_SIZE)
    x[S_ROTATION] = rot.ravel()
    x[0:3] = [1.0, 2.0, 0.3]
    targets = np.zeros((2, 2))
    out = np.zeros((3, 3)), np.zeros(3), np.zeros((3, 3)), np.zeros(3)
    compiled.tick_references(x, 1.5, 0.002, pitch, 0.7, 0.05, 0.05, 0.1805, True, targets, *out)
    heading, v_cmd, rot_des, omega_des = out
    np.testing.assert_allclose(heading, rot, atol=1e-15)
    np.testing.assert_allclose(v_cmd, 1.5 * rot[:, 0])
    ry = np.array([[math.cos(pitch), 0, math.sin(pitch)], [0, 1, 0], [-math.sin(pitch), 0, math.cos(pitch)]])
    np.testing.assert_allclose(rot_des, rot @ ry, atol=1e-15)
    np.testing.assert_allclose(omega_des, 0.7 * rot[:, 1])
    hips = np.array([1.0, 2.0]) + np.outer([1, -1], 0.1805 * rot[:2, 0])
    np.testing.assert_allclose(targets, hips + 0.002 * v_cmd[:2])
    # the targets integrate the command but stay within the window of the measured hips
    for _ in range(100):
        compiled.tick_references(x, 1.5, 0.002, pitch, 0.7, 0.05, 0.05, 0.1805, False, targets, *out)
    np.testing.assert_allclose(targets - hips, np.tile(np.clip(0.2 * v_cmd[:2], -0.05, 0.05), (2, 1)))


def test_fused_gait_kernel_is_its_parts(chain):
    """``tick_gait`` = ``gait_state``, the plan's pitch (times the scale) and ``tick_references``."""
    rng = np.random.default_rng(9)
    plan = ImpulsePlan(0.22, 0.22, 0.5, 0.22, 12.777, 0.3475, 0.0, 0.1805, profile_exponent=0.5)
    gait = BoundingGait(0.22, 0.5, 0.22).periodic(0.002)
    offsets, duty = np.asarray(gait.offsets), np.asarray(gait.duty_factors)
    for _ in range(20):
        x, _ = chain.state(*random_state(rng))
        t, speed = rng.uniform(0, 3), rng.uniform(0.3, 2.5)
        targets = rng.normal(size=(2, 2))
        refs, d = np.zeros((3, 3, 3)), np.zeros(compiled.D_SIZE)
        contact, phase = np.empty(4, dtype=bool), np.empty(4)
        fused_targets = targets.copy()
        stride_phase, mask, pitch, rate = compiled.tick_gait(
            x, t, 0.22, offsets, duty, speed, 0.002, *plan.samples, 0.8, math.nan, 0.06, 0.05, False,
            fused_targets, contact, phase, refs, d,
        )  # fmt: skip
        c2, p2 = np.empty(4, dtype=bool), np.empty(4)
        assert (stride_phase, mask) == gait_state(t, 0.22, offsets, duty, c2, p2)
        np.testing.assert_array_equal(contact, c2)
        np.testing.assert_array_equal(phase, p2)
        angle, angle_rate = plan.pitch(stride_phase)
        assert (pitch, rate) == pytest.approx((0.8 * angle, 0.8 * angle_rate), abs=1e-15)
        out = np.zeros((3, 3)), np.zeros(3), np.zeros((3, 3)), np.zeros(3)
        compiled.tick_references(x, speed, 0.002, pitch, rate, 0.06, 0.05, 0.1805, False, targets, *out)
        np.testing.assert_array_equal(fused_targets, targets)
        for got, want in zip((refs[0], refs[2, 0], refs[1], refs[2, 1]), out, strict=True):
            np.testing.assert_array_equal(got, want)
        assert d[compiled.D_PITCH] == pitch and d[compiled.D_STRIDE_PHASE] == stride_phase
        np.testing.assert_array_equal(d[compiled.D_CONTACT : compiled.D_CONTACT + 4], contact.astype(float))
        assert math.isnan(d[compiled.D_HIP_HEIGHT]) and not d[compiled.D_WRENCH : compiled.D_WRENCH + 6].any()


def impulse_setup(duty_factor: float):
    """(params, gait, controller, phase offsets, duty factors, impulse plan) of a bound at ``duty_factor``,
    phase shift 0.5, T = 0.24 s, under the default parameters."""
    p = ControllerParams()
    gait = BoundingGait(duty_factor, 0.5, 0.24).periodic(0.002)
    ctrl = BoundingController(p, gait, 0.002, foot_plane_height=FOOT_RADIUS)
    offsets, duty = np.asarray(gait.offsets), np.asarray(gait.duty_factors)
    plan = ImpulsePlan(duty_factor, duty_factor, 0.5, 0.24, p.mass, p.inertia[1], 0.0, 0.1805, profile_exponent=0.5)
    return p, gait, ctrl, offsets, duty, plan


@pytest.mark.parametrize("rear", [False, True])
def test_fused_stance_kernel_is_its_parts(chain, rear):
    """``impulse_stance`` = paper eq. 2 over the pair's hip target (written out here), the gain case of
    the pair's trailing leg, and ``impulse_wrench``."""
    rng = np.random.default_rng(12 + rear)
    p, gait, ctrl, offsets, duty, plan = impulse_setup(0.3)
    a = 2 if rear else 0
    checked = 0
    for t in rng.uniform(0, 3, 400):
        contact, phase = np.empty(4, dtype=bool), np.empty(4)
        gait_state(t, 0.24, offsets, duty, contact, phase)
        if not (contact[a] or contact[a + 1]) or (not rear and contact[2:].any() and not contact[:2].any()):
            continue
        x, _ = chain.state(*random_state(rng))
        refs = rng.normal(size=(3, 3, 3))
        targets = rng.normal(size=(2, 2))
        speed, speed_rate = rng.uniform(0.3, 2.5), rng.normal()
        w = ctrl._impulse_prm(plan).copy()
        w[compiled.WP_SPEED], w[compiled.WP_SPEED_RATE] = speed, speed_rate
        w[compiled.WP_PITCH_REF], w[compiled.WP_PITCH_RATE_REF] = rng.normal(0, 0.2, 2)
        d = np.zeros(compiled.D_SIZE)
        compiled.impulse_stance(
            x, contact, phase, rear, t, offsets, duty, refs, targets, ctrl._gain_table, ctrl._limits, w, d
        )
        lead = a if contact[a] else a + 1
        t_stance = ((t / 0.24 - offsets[lead]) % 1.0) * 0.24
        frac = min(max(t_stance / (duty[lead] * 0.24), 0.0), 1.0)
        c = p.slip
        z = -(c.a1 + c.a2 * speed) * math.sin(math.pi * frac) + (c.a3 - c.a4 * speed)
        zd = -(c.a1 + c.a2 * speed) * math.pi / (duty[lead] * 0.24) * math.cos(math.pi * frac) if frac < 1 else 0.0
        hip_des = np.array([*targets[1 if rear else 0], z + FOOT_RADIUS])
        hip_vel_des = np.array([refs[2, 0, 0], refs[2, 0, 1], zd])
        late = phase[a if rear else a + 1] > p.late_stance_phase
        gains = np.array(
            [
                [*getattr(g, f)]
                for g in [(p.rear_late_stance if rear else p.front_late_stance) if late else p.early_stance]
                for f in ("kp_position", "kd_position", "kp_orientation", "kd_orientation")
            ],
            dtype=float,
        )
        w2 = w.copy()
        w2[compiled.WP_TIME_IN_STANCE] = t_stance
        w2[compiled.WP_SPEED_RATE_ACC] = speed_rate / max(2.0 * duty[lead] * 0.24 / 0.24, 0.05)
        wrench = compiled.impulse_wrench(
            x, contact, rear, refs[0], hip_des, hip_vel_des, refs[2, 0], gains, ctrl._limits, refs[1], refs[2, 1], w2
        )
        assert d[compiled.D_HIP_HEIGHT] == pytest.approx(z, abs=1e-15)
        np.testing.assert_allclose(d[compiled.D_HIP : compiled.D_HIP + 3], hip_des, atol=1e-15)
        np.testing.assert_allclose(d[compiled.D_WRENCH : compiled.D_WRENCH + 6], wrench, rtol=1e-12, atol=1e-9)
        checked += 1
    assert checked > 50


@pytest.mark.parametrize("impulse", [True, False])
def test_fused_controller_kernel_is_its_parts(chain, impulse):
    """``controller_tick`` = ``tick_gait``, the stride count of ``PeriodicGait.stride_index``, the stance
    pair, and under the impulse law on a stance pair ``impulse_stance`` with the tick's entries."""
    rng = np.random.default_rng(21 + impulse)
    _, gait, ctrl, offsets, duty, plan = impulse_setup(0.26)
    pairs = set()
    for t in rng.uniform(0, 3, 200):
        x, _ = chain.state(*random_state(rng))
        speed, rate, base = rng.uniform(0.3, 2.5), rng.normal(), int(rng.integers(0, 50))
        targets = rng.normal(size=(2, 2))
        w = ctrl._impulse_prm(plan).copy()
        fused = [np.empty(4, dtype=bool), np.empty(4), np.zeros((3, 3, 3)), np.zeros(compiled.D_SIZE)]
        fused_targets, fused_w = targets.copy(), w.copy()
        args = (x, t, 0.24, offsets, duty, speed)
        common = (*plan.samples, 0.8, math.nan, 0.06, 0.05, False)
        mask, pitch, pitch_rate = compiled.controller_tick(
            *args, rate, 0.002, *common, fused_targets, *fused[:3], base, impulse, ctrl._gain_table,
            ctrl._limits, fused_w, fused[3],
        )  # fmt: skip
        parts = [np.empty(4, dtype=bool), np.empty(4), np.zeros((3, 3, 3)), np.zeros(compiled.D_SIZE)]
        _, mask2, pitch2, rate2 = compiled.tick_gait(*args, 0.002, *common, targets, *parts)
        assert (mask, pitch, pitch_rate) == (mask2, pitch2, rate2)
        pair = 1 if mask & 3 else (2 if mask & 12 else 0)
        d = parts[3]
        d[compiled.D_STRIDE], d[compiled.D_PAIR] = base + gait.stride_index(t), pair
        if impulse and pair:
            w[compiled.WP_SPEED], w[compiled.WP_SPEED_RATE] = speed, rate
            w[compiled.WP_PITCH_REF], w[compiled.WP_PITCH_RATE_REF] = pitch, pitch_rate
            compiled.impulse_stance(
                x, parts[0], parts[1], pair == 2, t, offsets, duty, parts[2], targets, ctrl._gain_table,
                ctrl._limits, w, d,
            )  # fmt: skip
        for got, want in zip(fused, parts, strict=True):
            np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(fused_targets, targets)
        np.testing.assert_array_equal(fused_w, w)
        pairs.add(pair)
    assert pairs == {0, 1, 2}


def test_physics_tick_equals_mujoco_steps_from_python():
    """The compiled physics tick (mj_step called from compiled code) against the bindings' mj_step in a
    Python loop with the accounting written out: the same states, bit for bit, and the same sums."""
    rng = np.random.default_rng(11)
    plant = Plant(build_mujoco_model())
    model = build_mujoco_model()
    data = mujoco.MjData(model)
    index = plant.index
    reset_to_stand(plant.model, plant.data, index, height=0.35)
    reset_to_stand(model, data, index, height=0.35)
    for tick in range(300):
        cmd = JointCommand(
            rng.normal(0.0, 5.0, 12), STAND_POSE + rng.normal(0.0, 0.1, 12), rng.normal(0.0, 1.0, 12),
            rng.uniform(20.0, 60.0, 12), rng.uniform(0.5, 2.0, 12),
        )  # fmt: skip
        plant.apply(cmd)
        plant.advance(0.002)
        data.ctrl[index.act_tau], data.ctrl[index.act_kp], data.ctrl[index.act_kd] = cmd.tau_ff, cmd.q_des, cmd.qd_des
        set_joint_gains(model, index, cmd.kp, cmd.kd)
        work, normal, applied = np.zeros(12), np.zeros(4), None
        for _ in range(4):
            v = data.qvel[6:18].copy()
            mujoco.mj_step(model, data)
            work += np.abs(data.qfrc_actuator[6:18] * v) * model.opt.timestep
            normal += data.sensordata[index.foot_touch] / 4
            applied = data.qfrc_actuator[6:18].copy() if applied is None else applied
        assert np.array_equal(plant.data.qpos, data.qpos) and np.array_equal(plant.data.qvel, data.qvel), tick
        # the state the tick ended in: the controller's view of MuJoCo's data, computed in the tick
        np.testing.assert_array_equal(plant.state_vector, plant.read_state().vector)
        np.testing.assert_allclose(plant.tick_abs_work, work, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(plant.foot_normal_force, normal, rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(plant.applied_torque, applied)
    assert plant.data.time == pytest.approx(0.6)
    assert np.abs(applied).max() > 1.0 and normal.sum() > 0.0  # the check saw torques and contacts


def test_a_state_mujoco_resets_is_not_finite(tmp_path, monkeypatch):
    """MuJoCo answers a huge joint rate by resetting the simulation (with a warning, logged to
    MUJOCO_LOG.TXT in the working directory): the plant reports the state as not finite."""
    monkeypatch.chdir(tmp_path)
    plant = Plant(build_mujoco_model())
    reset_to_stand(plant.model, plant.data, plant.index)
    plant.apply(stand_command())
    for _ in range(100):
        plant.advance(0.002)
    assert plant.finite
    plant.data.qvel[7] = 1e30
    plant.advance(0.002)
    assert not plant.finite and plant.data.time < 0.2


def test_physics_tick_state_on_the_treadmill_is_in_the_belt_frame():
    plant = Plant(build_mujoco_model("treadmill"), belt_speed=1.0)
    reset_to_stand(plant.model, plant.data, plant.index)
    plant.start_belt()
    plant.apply(stand_command())
    for _ in range(200):
        plant.advance(0.002)
    np.testing.assert_array_equal(plant.state_vector, plant.read_state().vector)
    belt_x = plant.belt_x
    assert belt_x < -0.3  # the belt ran towards -x, the robot stood on it
    base = plant.kin.state(plant.data.qpos, plant.data.qvel)[0]  # world frame
    assert plant.state_vector[0] == pytest.approx(base[0] - belt_x, abs=1e-12)
