"""The tracked trajectory (pipeline/trajopt/track.py): the library's state in MuJoCo's coordinates against
Pinocchio's kinematics, the reference's interpolation and schedule, the wrench's share among the feet, and
the closed loop on a constructed stand."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from controller.protocol import FailureCriteria
from pipeline.sim.simulate import SimSettings
from pipeline.study.trajectory import TrackingSettings
from pipeline.trajopt.model import NQ, SymbolicA1
from pipeline.trajopt.problem import Stride
from pipeline.trajopt.schedule import Phase
from pipeline.trajopt.track import (
    Reference,
    Tracker,
    closed_loop,
    euler_omega,
    euler_rotation,
    mujoco_state,
    stride_gait,
    wrench_share,
)
from robot.actuator import ActuatorSettings
from robot.constants import FOOT_NAMES, TORQUE_LIMIT
from robot.model import MujocoIndex, SceneSettings, build_mujoco_model
from tests.test_trajopt import _stand_stride


def test_the_library_state_in_mujoco_is_pinocchios():
    """Feet and their velocities of a random state set through ``mujoco_state`` are where Pinocchio's
    model on the Euler root puts them: frames, joint order and the angular velocity's frame agree."""
    a1 = SymbolicA1()
    model, data = a1.model, a1.model.createData()
    mj = build_mujoco_model()
    md = mujoco.MjData(mj)
    ix = MujocoIndex.from_model(mj)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = np.r_[rng.uniform(-0.3, 0.3, 2), 0.3, rng.uniform(-0.5, 0.5, 3), rng.uniform(-0.8, 0.8, 12)]
        v = rng.normal(size=NQ)
        md.qpos[:19], md.qvel[:18] = mujoco_state(q, v, a1.joints)
        mujoco.mj_forward(mj, md)
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        velocity = np.zeros(6)
        for leg, name in enumerate(FOOT_NAMES):
            fid = model.getFrameId(name)
            geom = int(ix.foot_geom[leg])
            np.testing.assert_allclose(md.geom_xpos[geom], data.oMf[fid].translation, atol=1e-6)
            mujoco.mj_objectVelocity(mj, md, mujoco.mjtObj.mjOBJ_GEOM, geom, velocity, 0)
            expected = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear
            np.testing.assert_allclose(velocity[3:], expected, atol=1e-6)


def test_the_angular_velocity_is_the_rotations_rate():
    """Ṙ Rᵀ = [ω]× for the Z-Y-X angles, by central differences."""
    rng = np.random.default_rng(4)
    for _ in range(5):
        angles, rates = rng.uniform(-0.6, 0.6, 3), rng.normal(size=3)
        h = 1e-6
        rdot = (euler_rotation(*(angles + h * rates)) - euler_rotation(*(angles - h * rates))) / (2 * h)
        w = rdot @ euler_rotation(*angles).T
        np.testing.assert_allclose([w[2, 1], w[0, 2], w[1, 0]], euler_omega(angles, rates), atol=1e-7)


def _bound_stride(nodes: int = 4) -> Stride:
    """A constructed bound (front pair, flight, rear pair, flight) with arbitrary node values: for the
    reference's bookkeeping, not its physics."""
    durations = np.array([0.1, 0.05, 0.1, 0.05])
    supports = [(True, True, False, False), (False,) * 4, (False, False, True, True), (False,) * 4]
    phases = tuple(Phase(s, d / 0.3) for s, d in zip(supports, durations, strict=True))
    starts = np.r_[0.0, np.cumsum(durations)[:-1]]
    t = np.concatenate([np.linspace(a, a + d, nodes) for a, d in zip(starts, durations, strict=True)])
    rng = np.random.default_rng(5)
    n = len(t)
    problem = SimpleNamespace(phases=phases, speed=1.0, nodes=nodes, actuator=ActuatorSettings())
    return Stride(
        problem=problem,
        durations=durations,
        phase_of_node=np.repeat(np.arange(4), nodes),
        t=t,
        q=rng.normal(size=(n, NQ)),
        v=rng.normal(size=(n, NQ)),
        a=np.zeros((n, NQ)),
        u=rng.normal(size=(n, 12)),
        f=rng.normal(size=(n, 4, 3)),
        impulses=np.zeros((4, 4, 3)),
        status="Solve_Succeeded",
        success=True,
        iterations=0,
        solve_time=0.0,
        objective=0.0,
    )


def test_the_reference_passes_through_the_nodes_and_repeats_a_stride_on():
    stride = _bound_stride()
    ref = Reference(stride)
    for i, t in enumerate(stride.t[:-1]):  # the last node is the next stride's first
        if stride.t[i + 1] == t:
            continue  # a phase's last node where the next phase starts: the reference is the next phase's
        sample = ref.at(t)
        np.testing.assert_allclose(sample.q, stride.q[i], atol=1e-12)
        np.testing.assert_allclose(sample.v, stride.v[i], atol=1e-12)
        np.testing.assert_allclose(sample.u, stride.u[i], atol=1e-12)
    a, b = ref.at(0.123), ref.at(0.123 + 2 * ref.T)
    np.testing.assert_allclose(b.q - a.q, np.r_[2 * ref.travel, np.zeros(NQ - 1)], atol=1e-12)
    np.testing.assert_allclose(b.v, a.v, atol=1e-12)


def test_the_reference_knows_each_swings_progress():
    ref = Reference(_bound_stride())
    rear = ref.at(0.05)  # front stance: the rear feet swing from 0.25 s (of the stride before) to 0.45 s
    assert list(rear.down) == [True, True, False, False]
    np.testing.assert_allclose(rear.swing, [0.0, 0.0, 0.5, 0.5], atol=1e-12)
    front = ref.at(0.2)  # rear stance: the front feet swing from 0.1 s to 0.3 s
    np.testing.assert_allclose(front.swing, [0.5, 0.5, 0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize(
    "stances, line",
    [
        ([(True, True, False, False), (False, False, True, True)], False),  # bound: front and rear pairs
        ([(True,) * 4], False),  # pronk
        ([(True, True, True, False), (True, True, False, True)], False),  # three feet at a time
        ([(True, False, False, True), (False, True, True, False)], True),  # trot: diagonal pairs
        ([(True, False, True, False), (False, True, False, True)], True),  # pace: one side's pair
    ],
)
def test_a_stride_on_two_feet_not_side_by_side_places_its_feet_sideways(stances, line):
    """Lateral foot placement is for strides that stand on two feet not side by side (which cannot resist
    a roll about the line through them); a bound's, a pronk's or a three-legged stance can."""
    stride = _bound_stride()
    supports = [stances[0], (False,) * 4, stances[1 % len(stances)], (False,) * 4]
    stride.problem.phases = tuple(Phase(s, 0.25) for s in supports)
    assert Reference(stride).line_stance is line


def test_the_stride_as_a_gait():
    gait = stride_gait(_bound_stride())
    np.testing.assert_allclose(gait.duty_factors, [1 / 3] * 4)
    np.testing.assert_allclose(gait.offsets, [0.0, 0.0, 0.5, 0.5])
    assert gait.stride_duration == pytest.approx(0.3)
    assert len(gait.flight_phases()) == 2


def test_the_feet_make_the_wrench_they_can():
    """Four feet make any wrench about the centre of mass; two make every part of it but the moment about
    the line through them."""
    rng = np.random.default_rng(6)
    com = np.array([0.0, 0.0, 0.3])
    feet = np.array([[0.18, -0.13, 0.02], [0.18, 0.13, 0.02], [-0.18, -0.13, 0.02], [-0.18, 0.13, 0.02]])
    wrench = rng.normal(size=6) * [50, 50, 50, 5, 5, 5]

    def resultant(f, at):
        return np.r_[f.sum(axis=0), sum(np.cross(p - com, fi) for p, fi in zip(at, f, strict=True))]

    np.testing.assert_allclose(resultant(wrench_share(wrench, feet, com, 1e-12), feet), wrench, atol=1e-6)
    diagonal = feet[[0, 3]]
    made = resultant(wrench_share(wrench, diagonal, com, 1e-9), diagonal)
    line = (diagonal[1] - diagonal[0]) / np.linalg.norm(diagonal[1] - diagonal[0])
    # about the line through the feet, their forces have no moment (M about a foot: M_com + (com - foot) × F),
    assert abs((made[3:] + np.cross(com - diagonal[0], made[:3])) @ line) < 1e-6
    # and otherwise they are the least-norm least-squares forces (SVD, the grasp map built here column by column)
    grasp = np.array([np.r_[e, np.cross(p - com, e)] for p in diagonal for e in np.eye(3)]).T
    least = np.linalg.lstsq(grasp, wrench, rcond=1e-10)[0].reshape(-1, 3)
    np.testing.assert_allclose(wrench_share(wrench, diagonal, com, 1e-9), least, atol=1e-4)


def _standing(actuator: ActuatorSettings) -> Stride:
    stand = _stand_stride(nodes=5, duration=0.1)
    stand.problem = SimpleNamespace(**vars(stand.problem), gait=SimpleNamespace(pattern="pronk"))
    stand.problem.actuator = actuator
    return stand


@pytest.mark.parametrize("kick", [None, "push"])
def test_the_tracker_holds_a_stand_and_returns_to_it_after_a_kick(kick):
    """The constructed static stand tracked in MuJoCo on the study's actuator stays on its four feet, and
    after a kick (0.3 m/s down and sideways, 1 rad/s of roll) its trunk returns to the reference."""
    actuator = ActuatorSettings()
    stand = _standing(actuator)
    settings = replace(TrackingSettings(), settle_strides=2, record_strides=4)
    push = None if kick is None else np.r_[0.0, 0.3, -0.3, 1.0, 0.0, 0.0, np.zeros(12)]
    loop = closed_loop(stand, settings, SimSettings(), SceneSettings(), actuator, FailureCriteria(), push)
    assert loop.status == "ok", loop.reason
    log = loop.log
    late = log[log["t"] > 0.4]
    assert (late[[f"contact_{leg}" for leg in ("FR", "FL", "RR", "RL")]] == 1).all().all()
    reference = stand.q[0]
    assert np.abs(late["z"] - reference[2]).max() < 0.004
    assert np.abs(late["y"] - reference[1]).max() < 0.01
    assert np.abs(late["roll"]).max() < 0.02 and np.abs(late["pitch"]).max() < 0.02


def test_the_tracker_asks_no_joint_for_more_than_the_limit_less_its_margin():
    """Where the feedforward and the joint PD at the tick's state would sum past the actuator's limit, the
    feedforward gives way so that the sum is the limit less the margin; elsewhere it is the trajectory's."""
    from pipeline.sim.plant import Plant

    actuator = ActuatorSettings()
    stand = _standing(actuator)
    stand.u = stand.u.copy()
    stand.u[:, 1] = 30.0  # FR thigh: within the limit alone
    stand.u[:, 4] = -30.0  # FL thigh
    settings = TrackingSettings()
    model = build_mujoco_model("flat", SimSettings().timestep, SceneSettings().contact)
    plant = Plant(model, actuator=actuator)
    joints = SymbolicA1().joints
    ref = Reference(stand)
    data = plant.data
    data.qpos[:19], data.qvel[:18] = mujoco_state(stand.q[0], stand.v[0], joints)
    mujoco.mj_forward(model, data)
    state = plant.read_state().copy()
    tracker = Tracker(ref, settings, joints)
    free = tracker.step(state, 0.01)[0]  # on the reference: every joint's sum within the limit
    state[0]["joint_position"][1] -= 0.2  # FR thigh behind its target: its PD pushes the way its torque does
    state[0]["joint_position"][4] -= 0.2  # FL thigh behind: its PD pushes against its torque
    tick = tracker.step(state, 0.01)[0]
    pd = tick["kp"] * (tick["q_des"] - state[0]["joint_position"]) + tick["kd"] * (
        tick["qd_des"] - state[0]["joint_velocity"]
    )
    asked = tick["tau_ff"] + pd
    room = TORQUE_LIMIT - settings.torque_margin
    assert abs(free["tau_ff"][1] - 30.0) < 3.0 and abs(free["tau_ff"][1] + pd[1]) > room  # 30 + 12 N m
    assert np.all(np.abs(asked) <= room + 1e-9)
    assert asked[1] == pytest.approx(room)  # cut to the room
    others = np.arange(12) != 1
    np.testing.assert_allclose(tick["tau_ff"][others], free["tau_ff"][others], atol=1e-12)  # FL: -30 + 12


@pytest.mark.parametrize("gain", [0.0, 50.0, 400.0])
def test_a_trunk_behind_its_reference_is_pushed_forward_by_the_position_gain(gain):
    """The trunk 5 cm behind the reference, at the reference's velocity and attitude: the feet down push it
    forward by ``kp_position`` along x times the lag, no more (the forces recovered from the joint torques'
    change through each leg's Jacobian, summed over the four feet) and nothing sideways or up."""
    from pipeline.sim.plant import Plant

    actuator = ActuatorSettings()
    stand = _standing(actuator)
    settings = replace(TrackingSettings(), kp_position=(gain, 400.0, 3000.0))
    model = build_mujoco_model("flat", SimSettings().timestep, SceneSettings().contact)
    plant = Plant(model, actuator=actuator)
    joints = SymbolicA1().joints
    data = plant.data
    data.qpos[:19], data.qvel[:18] = mujoco_state(stand.q[0], stand.v[0], joints)
    mujoco.mj_forward(model, data)
    state = plant.read_state().copy()
    tracker = Tracker(Reference(stand), settings, joints)
    on = tracker.step(state, 0.01)[0]["tau_ff"].copy()
    lag = 0.05
    state[0]["position"][0] -= lag
    behind = tracker.step(state, 0.01)[0]["tau_ff"]
    change = np.zeros(3)
    for leg in range(4):  # tau = ... - J^T df, so df = -J^-T dtau
        jacobian = state[0]["leg_jacobian"][leg]
        change += np.linalg.solve(jacobian.T, -(behind - on)[3 * leg : 3 * leg + 3])
    # (the share's damping, 1e-3 of the grasp map's scale, leaks a thousandth into the other axes)
    np.testing.assert_allclose(change, [gain * lag, 0.0, 0.0], rtol=0.01, atol=1e-3 * max(gain * lag, 1e-3))


@pytest.mark.integration
def test_the_trots_electrical_optimum_tracked_in_mujoco_is_faithful_and_costs_about_the_optimum():
    """The library's trot at 1.5 m/s, optimised for the battery's energy from the library's first cold
    guess, passes the library's checks; tracked in MuJoCo on the A1's actuator it does the stride's own gait
    by the faithful test (its feet, its timing, both flights, the torque limit), and its electrical COT lies
    within a fifth of the trajectory's: the optimum is a stride the plant can run, at about its price."""
    from pipeline.study.trajectory import TrajectoryDesign
    from pipeline.trajopt.library import evaluate, problem_defaults
    from pipeline.trajopt.problem import Transcription
    from pipeline.trajopt.track import track

    design = TrajectoryDesign()
    g = design.sequences["trot"]
    problem = replace(
        problem_defaults(g, "cot_electrical", ActuatorSettings(), 1.5, design),
        stride_guess=g.stride_guess * design.cold_guesses[0],
    )
    tr = Transcription(problem)
    tr.guess()
    stride = tr.solve(max_iter=design.max_iter, tol=design.tol)
    verdict = evaluate(stride, design)
    assert verdict["accepted"], verdict["reason"]
    result = track(stride, design.tracking)
    assert result.verdict["status"] == "faithful", result.meta["reason"] or result.verdict["checks"]
    ratio = result.meta["median_cot_electrical"] / verdict["exact_cot_electrical"]
    assert 0.9 < ratio < 1.2, ratio


def test_the_trace_reads_a_late_foot_and_a_pitch_error_off_a_log():
    """A log that follows the constructed bound's reference exactly, but for the rear right foot landing
    4 ms late and the trunk pitched 0.01 rad more: the trace finds those and nothing else."""
    import pandas as pd

    from pipeline.trajopt.trace import trace
    from robot.constants import LEGS

    stride = _bound_stride()
    ref = Reference(stride)
    start, dt = 0.05, 0.0005
    t = np.arange(0.0, 3 * ref.T + 0.01 - start, dt)  # to just past the third stride's end
    samples = [ref.at(start + x) for x in t]
    q = np.array([s.q for s in samples])
    log = pd.DataFrame({"t": t, "x": q[:, 0], "z": q[:, 2], "pitch": q[:, 4] + 0.01, "roll": q[:, 5]})
    for i, leg in enumerate(LEGS):
        log[f"contact_{leg}"] = [float(s.down[i]) for s in samples]
    late = int(round(0.004 / dt))  # RR's every touchdown 4 ms later: its contact starts 8 samples on
    rr = log["contact_RR"].to_numpy().copy()
    rises = np.flatnonzero((rr[1:] > 0.5) & (rr[:-1] < 0.5)) + 1
    for i in rises:
        rr[i : i + late] = 0.0
    log["contact_RR"] = rr
    rows = trace(log, stride, start)
    assert list(rows["stride"]) == [1, 2]  # stride 0 began before the run did, in its first phase
    np.testing.assert_allclose(rows["td_RR"], 4.0, atol=dt * 1000 + 1e-9)
    for leg in ("FR", "FL", "RL"):
        np.testing.assert_allclose(rows[f"td_{leg}"], 0.0, atol=dt * 1000 + 1e-9)
    for leg in LEGS:
        np.testing.assert_allclose(rows[f"lo_{leg}"], 0.0, atol=dt * 1000 + 1e-9)
    np.testing.assert_allclose(rows["pitch_rms"], np.degrees(0.01), rtol=1e-9)
    np.testing.assert_allclose(rows["pitch_max"], np.degrees(0.01), rtol=1e-9)
    np.testing.assert_allclose(rows[["roll_max", "z_max", "x_end"]], 0.0, atol=1e-9)


def test_the_trace_names_a_folder_that_is_no_solve_in_one_line(tmp_path, capsys):
    from pipeline.trajopt.trace import main

    params = Path(__file__).resolve().parents[1] / "params.yaml"
    for folder in (tmp_path / "absent", tmp_path):
        with pytest.raises(SystemExit) as end:
            main(["--params", str(params), "--folder", str(folder)])
        assert end.value.code == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and f"--folder {folder}" in err


def test_the_forward_foot_placement_is_scheduled_over_the_strides_speed():
    """Linear between the schedule's speeds, its end gains beyond them; a schedule whose speeds do not rise
    is refused with the parameter's name."""
    settings = replace(TrackingSettings(), foot_placement=((0.5, 0.4), (1.5, 0.2), (2.5, 0.3)))
    assert settings.forward_placement(0.25) == pytest.approx(0.4)
    assert settings.forward_placement(1.0) == pytest.approx(0.3)
    assert settings.forward_placement(2.0) == pytest.approx(0.25)
    assert settings.forward_placement(3.0) == pytest.approx(0.3)
    with pytest.raises(ValueError, match="trajopt.tracking.foot_placement"):
        TrackingSettings(foot_placement=((1.5, 0.2), (0.5, 0.4)))
