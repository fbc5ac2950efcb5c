"""The per-tick code against independent computations and identities: the chain kinematics against
Pinocchio, the contact sensors against MuJoCo's mj_contactForce, the legs' commands against the inverse
of their kinematics, the impulse wrench against its identities, the rotation log against Rodrigues'
formula, the references against their definitions."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from controller.bounding import ControllerParams, joint_command, legs
from controller.gait import Gait
from controller.kinematics import STATE, ChainKinematics, new_state
from controller.linalg import quaternion_matrix, rotation_log
from controller.stance import PLAN, REFERENCE, ImpulsePlan, impulse_wrench, references
from controller.swing import SwingParameters
from pipeline.sim.plant import Plant
from pipeline.sim.simulate import stand_command
from robot.constants import FOOT_GEOM_NAMES, FOOT_RADIUS, HIP_OFFSETS, LEG_SIDE, STAND_POSE, TOTAL_MASS
from robot.legs import leg_fk
from robot.model import build_mujoco_model, build_pinocchio_model, reset_to_stand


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
        s = x[0]
        assert finite
        q, v = kin.state_map.mujoco_to_pinocchio(qpos, qvel)
        kin.update(q, v)
        rot = quaternion_matrix(qpos[3:7])
        np.testing.assert_allclose(s["rotation"], rot, atol=1e-14)
        np.testing.assert_allclose(s["omega"], rot @ qvel[3:6], atol=1e-12)
        np.testing.assert_allclose(s["foot_position"], kin.positions, atol=1e-12)
        np.testing.assert_allclose(s["foot_velocity"], kin.velocities, atol=1e-12)
        np.testing.assert_allclose(s["leg_jacobian"], kin.leg_jacobians, atol=1e-12)
        np.testing.assert_allclose(s["com"], kin.com, atol=1e-12)
        np.testing.assert_array_equal(s["joint_position"], qpos[7:])
        np.testing.assert_array_equal(s["joint_velocity"], qvel[6:])
    # on a treadmill: positions and velocities along x in the belt's frame, nothing else moves
    belt = chain.state(qpos, qvel, 0.7, -1.5)[0][0]
    world = chain.state(qpos, qvel)[0][0]
    for name in STATE.names:
        shift = np.zeros_like(world[name], dtype=float)
        if name in ("position", "com"):
            shift[0] = 0.7
        elif name == "velocity":
            shift[0] = -1.5
        elif name == "foot_position":
            shift[:, 0] = 0.7
        elif name == "foot_velocity":
            shift[:, 0] = -1.5
        np.testing.assert_allclose(belt[name], world[name] - shift, atol=1e-14, err_msg=name)
    qpos[9] = math.nan
    assert not chain.state(qpos, qvel)[1]


def test_chain_kinematics_rejects_other_trees():
    model = build_pinocchio_model()
    model.names[3] = "a_renamed_joint"  # the FL thigh
    with pytest.raises(ValueError, match="FL_foot: expected the chain"):
        ChainKinematics(model)


def test_contact_sensors_equal_mj_contact_force():
    model = build_mujoco_model()
    plant = Plant(model)
    reset_to_stand(model, plant.data, plant.index, height=0.4)
    seen, deepest_seen = 0, 0.0
    twin = mujoco.MjData(model)
    for _ in range(400):  # a drop onto the feet: impacts, sliding, settling
        mujoco.mj_copyData(twin, model, plant.data)
        plant.apply(stand_command())
        plant.advance(0.002)
        d = plant.data
        p = plant.physics[0]
        # MuJoCo's contact sensors (the tick's read-out: the mean over its steps) against the same steps
        # taken here, each step's contact list read with mj_contactForce
        twin.ctrl[:] = d.ctrl
        mean = np.zeros((4, 3))
        for _ in range(4):
            mujoco.mj_step(model, twin)
            mean += plant.contact_forces(twin) / 4
        np.testing.assert_array_equal(twin.qpos, d.qpos)
        np.testing.assert_allclose(p["grf"], mean, atol=1e-9)
        assert plant.body_contact == "" and plant.finite
        if d.ncon:
            assert p["deepest"] == pytest.approx(max(0.0, -d.contact.dist[: d.ncon].min()))
            deepest_seen = max(deepest_seen, p["deepest"])
            assert plant.max_penetration == pytest.approx(deepest_seen)
            seen += 1
    assert seen > 300
    assert p["grf"][:, 2].sum() == pytest.approx(9.81 * TOTAL_MASS, rel=0.05)  # standing: the weight
    # limp joints: the robot folds until something other than a foot is on the ground
    limp = joint_command(np.zeros(12), STAND_POSE, np.zeros(12), np.zeros(12), np.zeros(12))
    for _ in range(1000):
        plant.apply(limp)
        plant.advance(0.002)
        if plant.body_contact:
            break
    assert plant.body_contact and plant.body_contact not in FOOT_GEOM_NAMES
    assert plant.physics[0]["body_contacts"] > 0


def _legs_setup(chain, rng):
    """A random state, a bound's tick record and the controller's records for ``controller.bounding.legs``."""
    from controller.bounding import LEG_MEMORY, TICK

    qpos, qvel = random_state(rng)
    qpos[2], qpos[3:7] = 0.3, [1.0, 0.0, 0.0, 0.0]
    qpos[3:7] += 0.05 * rng.normal(size=4)
    qpos[3:7] /= np.linalg.norm(qpos[3:7])
    state, _ = chain.state(qpos, qvel)
    state[0]["has_sensor"] = 0
    gait = Gait(0.3, 0.5, 0.24).periodic()
    tick = np.zeros(1, TICK)
    tick[0]["contact"] = [1, 1, 0, 0]
    tick[0]["leg_phase"] = rng.uniform(0.05, 0.95, 4)
    memory = np.zeros(1, LEG_MEMORY)
    memory[0]["was_stance"] = [1, 1, 0, 0]
    memory[0]["stance_ticks"] = [5, 7, 0, 0]
    memory[0]["swing_start"] = state[0]["foot_position"] + rng.normal(scale=0.02, size=(4, 3))
    refs = np.zeros(1, REFERENCE)
    yaw = 0.1
    refs[0]["heading"] = [[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]]
    refs[0]["v_cmd"] = [0.5, 0.0, 0.0]
    params = ControllerParams()
    law = params.stance_record(0.002, FOOT_RADIUS)
    swing = SwingParameters().record(FOOT_RADIUS)
    return state, tick, memory, refs, params, law, swing, gait


def test_legs_commands_satisfy_their_laws(chain):
    """Stance legs: tau = -J^T lam times the force ramp, joint targets where the leg is.  Swing legs: the
    joint targets put the foot on the swing target (the IK inverts the FK), the target starts at the
    lift-off point and ends at the Raibert foothold on the touchdown plane, and the torque is J^T of
    the Cartesian PD force toward it."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        state, tick, memory, refs, params, law, swing, gait = _legs_setup(chain, rng)
        s = state[0]
        forces = rng.normal(scale=50.0, size=(4, 3))
        tick[0]["qp_force"] = forces
        ticks_before = memory[0]["stance_ticks"].copy()
        legs(state, tick, refs, memory, swing, law, gait.record)
        t = tick[0]
        for leg in (0, 1):  # stance
            ticks = ticks_before[leg] + 1
            ramp = math.tanh(params.force_ramp * ticks * 0.002 / (0.3 * 0.24))
            tau = -s["leg_jacobian"][leg].T @ forces[leg] * ramp
            np.testing.assert_allclose(t["tau_ff"][3 * leg : 3 * leg + 3], tau, atol=1e-10)
            np.testing.assert_array_equal(t["q_des"][3 * leg : 3 * leg + 3], s["joint_position"][3 * leg : 3 * leg + 3])
            np.testing.assert_allclose(t["kp"][3 * leg : 3 * leg + 3], params.stance_joint_kp)
        for leg in (2, 3):  # swing
            goal = t["foot_target"][leg]
            body = s["rotation"].T @ (goal - s["position"]) - HIP_OFFSETS[leg]
            q = t["q_des"][3 * leg : 3 * leg + 3]
            np.testing.assert_allclose(leg_fk(q, LEG_SIDE[leg]), body, atol=1e-9)
            np.testing.assert_allclose(t["kp"][3 * leg : 3 * leg + 3], params.swing.joint_kp)
            assert memory[0]["stance_ticks"][leg] == 0
    # the ends of the swing: the lift-off point at phase 0, the foothold on the touchdown plane at phase 1
    state, tick, memory, refs, params, law, swing, gait = _legs_setup(chain, rng)
    tick[0]["leg_phase"][2:] = [0.0, 1.0]
    legs(state, tick, refs, memory, swing, law, gait.record)
    np.testing.assert_allclose(tick[0]["foot_target"][2], memory[0]["swing_start"][2], atol=1e-12)
    assert tick[0]["foot_target"][3][2] == pytest.approx(FOOT_RADIUS + params.swing.touchdown_height)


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
    state, _ = chain.state(qpos, qvel)
    s = state[0]
    rot, omega = s["rotation"], s["omega"]
    plan = ImpulsePlan(0.22, 0.22, 0.5, 0.22, TOTAL_MASS, 0.3475, 0.0, 0.1805, profile_exponent=0.5)
    assert plan.record.dtype == PLAN
    contact = np.array([not rear, not rear, rear, rear], dtype=np.uint8)
    a = 2 if rear else 0
    hip_body = (-1 if rear else 1) * 0.1805 * rot[:, 0]
    refs = np.zeros(1, REFERENCE)
    refs[0]["heading"], refs[0]["v_cmd"] = np.eye(3), s["velocity"]
    refs[0]["rot_des"], refs[0]["omega_des"] = rot, omega
    law = ControllerParams().stance_record(0.002, FOOT_RADIUS)
    gains = law[0]["gains"][1 if rear else 0, 0]
    wrench = impulse_wrench(
        state,
        contact,
        rear,
        refs,
        s["position"] + hip_body,
        s["velocity"] + np.cross(omega, hip_body),
        gains,
        law,
        plan.record,
        0.02,
        0.0,
        math.asin(-rot[2, 0]),
        omega[1],
    )
    fz = plan.vertical_force("rear" if rear else "front", 0.02)
    assert fz > TOTAL_MASS * 9.81  # carries more than the weight while half the stride is in flight
    np.testing.assert_allclose(wrench[:3], [0.0, 0.0, fz], atol=1e-9)
    lever = (s["foot_position"][a] + s["foot_position"][a + 1]) / 2 - s["com"]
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


def test_references():
    """The heading frame is the trunk's yaw, the desired orientation is heading times the pitch about
    y, and the hip targets integrate the command but stay within the window of the measured hips."""
    yaw, pitch = 0.3, -0.2
    rot = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1.0]])
    state = new_state()
    state[0]["rotation"] = rot
    state[0]["position"] = [1.0, 2.0, 0.3]
    refs = np.zeros(1, REFERENCE)
    r = refs[0]
    r["window_x0"], r["window_x1"], r["window_y"], r["hip_x"] = 0.05, 0.0, 0.05, 0.1805
    references(state, refs, 1.5, 0.002, pitch, 0.7)
    np.testing.assert_allclose(r["heading"], rot, atol=1e-15)
    np.testing.assert_allclose(r["v_cmd"], 1.5 * rot[:, 0])
    ry = np.array([[math.cos(pitch), 0, math.sin(pitch)], [0, 1, 0], [-math.sin(pitch), 0, math.cos(pitch)]])
    np.testing.assert_allclose(r["rot_des"], rot @ ry, atol=1e-15)
    np.testing.assert_allclose(r["omega_des"], 0.7 * rot[:, 1])
    hips = np.array([1.0, 2.0]) + np.outer([1, -1], 0.1805 * rot[:2, 0])
    np.testing.assert_allclose(r["hip_targets"], hips + 0.002 * r["v_cmd"][:2])
    for _ in range(100):
        references(state, refs, 1.5, 0.002, pitch, 0.7)
    expected = np.tile(np.clip(0.2 * r["v_cmd"][:2], -0.05, 0.05), (2, 1))
    np.testing.assert_allclose(r["hip_targets"] - hips, expected)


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


def test_state_after_a_tick_on_the_treadmill_is_in_the_belt_frame():
    plant = Plant(build_mujoco_model("treadmill"), belt_speed=1.0)
    reset_to_stand(plant.model, plant.data, plant.index)
    plant.start_belt()
    plant.apply(stand_command())
    for _ in range(200):
        plant.advance(0.002)
    np.testing.assert_array_equal(plant.state, plant.read_state())
    belt_x = plant.belt_x
    assert belt_x < -0.3  # the belt ran towards -x, the robot stood on it
    world = plant.kin.state(plant.data.qpos, plant.data.qvel)[0]
    assert plant.state[0]["position"][0] == pytest.approx(world[0]["position"][0] - belt_x, abs=1e-12)


def test_a_mujoco_fatal_error_is_an_error_not_an_exit():
    """A starved arena makes MuJoCo's step fail: through the bindings that raises ``mujoco.FatalError``
    (the run loop turns it into a failed run), the process lives on."""
    from robot.model import build_mujoco_spec

    spec = build_mujoco_spec()
    spec.memory = 20000
    model = spec.compile()
    plant = Plant(model)
    reset_to_stand(model, plant.data, plant.index, height=0.4)
    plant.apply(stand_command())
    with pytest.raises(mujoco.FatalError):
        for _ in range(500):
            plant.advance(0.002)
