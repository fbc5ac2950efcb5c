"""The trajectory optimum (pipeline/trajopt/): the symbolic model against Pinocchio, the contact sequences,
the energy measures, the independent checks on constructed strides, and a solve's files on disk."""

from __future__ import annotations

import json
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pinocchio as pin
import pytest
from casadi import evalf as ca_evalf

from controller.gait import Gait
from pipeline.study.trajectory import TrajectoryDesign
from pipeline.trajopt import check, energy
from pipeline.trajopt.library import pick, problem_key, read_solve, write_solve
from pipeline.trajopt.model import NQ, SymbolicA1, pinocchio_model
from pipeline.trajopt.problem import Stride, StrideProblem
from pipeline.trajopt.schedule import Phase, contact_sequence, touchdowns
from robot.actuator import ActuatorSettings, electrical_samples
from robot.constants import FOOT_NAMES, FOOT_RADIUS, GRAVITY, STAND_POSE, TOTAL_MASS
from robot.model import stand_trunk_height


@pytest.fixture(scope="module")
def a1():
    return SymbolicA1(armature=ActuatorSettings().armature)


def _states(rng, count=4):
    for _ in range(count):
        q = rng.uniform(-1.0, 1.0, NQ)
        q[2] += 0.3
        yield q, rng.normal(size=NQ), rng.normal(size=NQ)


# -- the model ----------------------------------------------------------------------------------------------
def test_inverse_dynamics_is_pinocchios_rnea(a1):
    """The CasADi equations of motion are Pinocchio's RNEA (with the armature) at random states."""
    model = a1.model
    data = model.createData()
    for q, v, a in _states(np.random.default_rng(0)):
        ours = np.asarray(a1.inverse_dynamics(q, v, a)).ravel()
        np.testing.assert_allclose(ours, pin.rnea(model, data, q, v, a), atol=1e-9)
    assert a1.mass == pytest.approx(TOTAL_MASS)


def test_feet_and_contact_jacobians_are_pinocchios(a1):
    """Sphere centres are Pinocchio's foot frames; J_c v is the velocity of the calf's point r below the
    centre (Pinocchio's frame velocity plus ω × (−r e_z))."""
    model = a1.model
    data = model.createData()
    for q, v, _ in _states(np.random.default_rng(1)):
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        centres = np.asarray(a1.foot_centres(q))
        jac = np.asarray(a1.contact_jacobians(q))
        for k, name in enumerate(FOOT_NAMES):
            fid = model.getFrameId(name)
            np.testing.assert_allclose(centres[:, k], data.oMf[fid].translation, atol=1e-12)
            vel = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            point = vel.linear + np.cross(vel.angular, [0.0, 0.0, -FOOT_RADIUS])
            np.testing.assert_allclose(jac[3 * k : 3 * k + 3] @ v, point, atol=1e-12)


def test_the_euler_root_integrates_as_q_plus_v():
    model = pinocchio_model()
    q, v = np.random.default_rng(2).uniform(-1, 1, (2, NQ))
    np.testing.assert_allclose(pin.integrate(model, q, v), q + v, atol=1e-14)


# -- contact sequences -------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("gait", "names"),
    [
        (Gait(0.22, 0.5, 0.3, "bound"), ["FR+FL", "flight", "RR+RL", "flight"]),
        (Gait(0.6, 0.5, 0.3, "bound"), ["FR+FL+RR+RL", "FR+FL", "FR+FL+RR+RL", "RR+RL"]),
        (Gait(0.4, 0.5, 0.3, "pronk"), ["FR+FL+RR+RL", "flight"]),
        (Gait(0.4, 0.5, 0.3, "trot"), ["FR+RL", "flight", "FL+RR", "flight"]),
        (Gait(0.4, 0.5, 0.3, "pace"), ["FR+RR", "flight", "FL+RL", "flight"]),
        (Gait(0.6, 0.5, 0.3, "trot"), ["FR+FL+RR+RL", "FR+RL", "FR+FL+RR+RL", "FL+RR"]),
        (Gait(0.6, 0.5, 0.3, "pace"), ["FR+FL+RR+RL", "FR+RR", "FR+FL+RR+RL", "FL+RL"]),
        (Gait(0.3, 0.5, 0.3, "gallop", 0.1), ["FR", "FR+FL", "FL", "flight", "RR", "RR+RL", "RL", "flight"]),
    ],
)
def test_contact_sequences(gait, names):
    phases = contact_sequence(gait)
    assert [p.name for p in phases] == names
    assert sum(p.fraction for p in phases) == pytest.approx(1.0)


def test_a_flight_lasts_at_least_flight_min_and_a_stance_phase_min():
    from pipeline.trajopt.problem import StrideProblem

    trot = StrideProblem(Gait(0.4, 0.5, 0.3, "trot"), 1.0, phase_min=0.01, flight_min=0.02, max_step=0.02, nodes=8)
    lower, upper = trot.duration_bounds()
    assert lower.tolist() == [0.01, 0.02, 0.01, 0.02]  # FR+RL, flight, FL+RR, flight
    assert upper == pytest.approx(0.14)  # 7 intervals of at most 20 ms
    # a flight_min below phase_min changes nothing; a gait without flights has none to lengthen
    assert StrideProblem(trot.gait, 1.0, phase_min=0.03, flight_min=0.02).duration_bounds()[0].tolist() == [0.03] * 4
    walking = StrideProblem(Gait(0.6, 0.5, 0.3, "trot"), 0.5, phase_min=0.01, flight_min=0.02)
    assert walking.duration_bounds()[0].tolist() == [0.01] * 4


def test_the_library_s_gaits_include_the_trot_and_pace_without_flight():
    from pipeline.study.trajectory import TrajectoryDesign

    design = TrajectoryDesign()
    for name in ("trot_no_flight", "pace_no_flight"):
        assert name in design.gaits
        assert not any(not any(p.support) for p in contact_sequence(design.sequences[name].gait))
    assert "trot_no_flight" in design.tracking.gaits


def test_the_walk_keeps_three_and_two_feet_down_in_turn():
    phases = contact_sequence(Gait(0.6, 0.5, 0.4, "walk", 0.25))
    assert [sum(p.support) for p in phases] == [3, 2] * 4
    # each leg lands once per stride, in the lateral sequence FR, RL, FL, RR
    landings = [touchdowns(phases, k) for k in range(len(phases))]
    assert [leg for group in landings for leg in group] == [0, 3, 1, 2]
    # each leg is down for its duty factor
    for leg in range(4):
        assert sum(p.fraction for p in phases if p.support[leg]) == pytest.approx(0.6)


# -- energy ------------------------------------------------------------------------------------------------
def test_the_smoothing_bounds_and_converges():
    x = np.linspace(-50.0, 50.0, 2001)
    for eps in (1.0, 0.1, 0.01):
        sabs = np.asarray(energy.smooth_abs(x, eps), dtype=float).ravel()
        smax = np.asarray(energy.smooth_max0(x, eps), dtype=float).ravel()
        assert np.all(np.abs(x) - sabs >= -1e-12) and np.all(np.abs(x) - sabs <= eps + 1e-12)
        assert np.all(smax - np.maximum(x, 0) >= -1e-12) and np.all(smax - np.maximum(x, 0) <= eps / 2 + 1e-12)


def test_the_electrical_measure_is_the_studys_bus():
    """The battery's power of a node is ``robot.actuator``'s shared-bus law."""
    rng = np.random.default_rng(3)
    act = ActuatorSettings()
    u, qd = rng.normal(0, 10, (50, 12)), rng.normal(0, 5, (50, 12))
    bus = electrical_samples(u, qd, act.copper_coefficient)[:, 1]
    np.testing.assert_allclose(energy.exact_power("cot_electrical", u, qd, act), bus, rtol=1e-12)
    np.testing.assert_allclose(energy.exact_power("cot", u, qd, act), np.abs(u * qd).sum(axis=1))
    smoothed = [float(energy.smooth_power("cot_electrical", u[i], qd[i], act, 1e-6)) for i in range(50)]
    np.testing.assert_allclose(smoothed, bus, atol=1e-5)


# -- the checks on constructed strides ---------------------------------------------------------------------
#: a constructed stride's solver verdict: converged, no time spent
SOLVED = dict(status="Solve_Succeeded", success=True, iterations=0, solve_time=0.0, objective=0.0)


def _stand_stride(extra_torque: float = 0.0, nodes: int = 5, duration: float = 0.1) -> Stride:
    """The A1 standing still on all four feet in static equilibrium, as a one-phase stride: ground forces
    from the trunk's equilibrium (least norm), joint torques from the joints' rows."""
    a1 = SymbolicA1()
    plant = check.PinocchioPlant(0.0, a1.joints)
    q = np.zeros(NQ)
    q[a1.joints] = STAND_POSE
    q[2] = stand_trunk_height()
    gravity = pin.rnea(plant.model, plant.data, q, np.zeros(NQ), np.zeros(NQ))
    jacs = np.vstack(plant.contact_jacobians(q))  # (12, 18)
    forces = np.linalg.lstsq(jacs.T[:6], gravity[:6], rcond=None)[0]
    tau = gravity - jacs.T @ forces
    problem = SimpleNamespace(
        phases=(Phase((True,) * 4, 1.0),),
        nodes=nodes,
        actuator=ActuatorSettings(coulomb_friction=0.0, viscous_damping=0.0, rotor_inertia=0.0),
        friction_smoothing=0.1,
        friction=0.6,
        speed=0.0,
    )
    u = np.tile(tau[a1.joints], (nodes, 1))
    u[:, 2] += extra_torque
    return Stride(
        problem=problem,
        durations=np.array([duration]),
        phase_of_node=np.zeros(nodes, int),
        t=np.linspace(0, duration, nodes),
        q=np.tile(q, (nodes, 1)),
        v=np.zeros((nodes, NQ)),
        a=np.zeros((nodes, NQ)),
        u=u,
        f=np.tile(forces.reshape(4, 3), (nodes, 1, 1)),
        impulses=np.zeros((1, 4, 3)),
        **SOLVED,
    )


def test_the_integration_check_holds_a_stand_and_sees_a_wrong_torque():
    still = check.integrate(_stand_stride())
    assert max(still.position, still.angle, still.velocity, still.foot_height) < 1e-9
    wrong = check.integrate(_stand_stride(extra_torque=2.0))
    assert wrong.angle > 1e-3 and wrong.velocity > 1e-2


def test_the_contact_check_measures_the_cone():
    stride = _stand_stride()
    assert check.contacts(stride) == 0.0
    mu = stride.problem.friction
    stride.f[2, 1] = [mu * 100.0 + 3.0, 0.0, 100.0]  # 3 N outside the cone
    assert check.contacts(stride) == pytest.approx(3.0)
    stride.f[2, 1] = [0.0, 0.0, -5.0]  # a pull
    assert check.contacts(stride) == pytest.approx(5.0)


def test_the_impact_check_against_a_plastic_landing():
    """A landing computed from Pinocchio's KKT (v⁺ stops every foot) balances; a wrong impulse does not."""
    stride = _stand_stride()
    plant = check.PinocchioPlant(0.0, SymbolicA1().joints)
    q = stride.q[0]
    v_minus = np.random.default_rng(4).normal(0, 0.3, NQ)
    mass = pin.crba(plant.model, plant.data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    jac = np.vstack(plant.contact_jacobians(q))
    kkt = np.block([[mass, -jac.T], [jac, np.zeros((12, 12))]])
    sol = np.linalg.solve(kkt, np.concatenate([mass @ v_minus, np.zeros(12)]))
    two = replace(stride, durations=np.array([0.1, 0.1]), impulses=np.zeros((2, 4, 3)))
    two.problem = SimpleNamespace(**{**vars(stride.problem), "phases": stride.problem.phases * 2})
    n = stride.problem.nodes
    two.q, two.v = np.tile(q, (2 * n, 1)), np.zeros((2 * n, NQ))
    two.v[n - 1], two.v[n] = v_minus, sol[:NQ]  # phase 0's last node lands into phase 1's first
    two.impulses[1] = sol[NQ:].reshape(4, 3)
    assert check.impacts(two) < 1e-9
    two.impulses[1, 0, 2] += 1.0
    assert check.impacts(two) > 0.1


def test_closure_and_exact_cot_of_a_constructed_stride():
    stride = _stand_stride()
    stride.q[:, 0] = np.linspace(0.0, 0.05, stride.problem.nodes)  # 5 cm in 0.1 s: 0.5 m/s
    stride.problem.speed = 0.5
    assert check.closure(stride) == (0.0, pytest.approx(0.0, abs=1e-12))
    stride.v[:, 7] = 2.0  # one joint turning at 2 rad/s against its torque: eq. 3 counts |u q̇|
    power = abs(stride.u[0, SymbolicA1().joints.tolist().index(7)] * 2.0)
    expected = power * 0.1 / (TOTAL_MASS * GRAVITY * 0.05)
    assert check.exact_cot(stride, "cot") == pytest.approx(expected, rel=1e-9)


# -- the optional terms (the anchor's model) ---------------------------------------------------------------
def test_the_clearing_nodes_are_the_middle_share_of_a_swing():
    from pipeline.trajopt.problem import clearing_nodes

    swing = list(range(24))
    assert clearing_nodes(swing, 0.0) == [12]  # the middle node alone
    assert clearing_nodes(swing, 0.5) == list(range(6, 18))  # 12 nodes about the middle
    assert clearing_nodes(swing, 1.0) == swing
    assert clearing_nodes([0, 1, 2], 0.5) == [0, 1]  # two of three: the middle and the one before it
    assert clearing_nodes([0, 1, 2], 0.1) == [1]  # at least one node


def _landing_stride(problem: StrideProblem) -> Stride:
    """A pronk's two phases (all four down, flight) at the stand pose, still but for the node before the
    landing (the flight's last), where the trunk moves at (0.3, 0, -0.5) m/s without turning."""
    a1 = SymbolicA1()
    n, count = problem.nodes, len(problem.phases)
    q = np.zeros(NQ)
    q[a1.joints] = STAND_POSE
    q[2] = stand_trunk_height()
    v = np.zeros((n * count, NQ))
    v[-1, 0], v[-1, 2] = 0.3, -0.5
    return Stride(
        problem=problem,
        durations=np.full(count, 0.1),
        phase_of_node=np.repeat(np.arange(count), n),
        t=np.linspace(0.0, 0.2, n * count),
        q=np.tile(q, (n * count, 1)),
        v=v,
        a=np.zeros((n * count, NQ)),
        u=np.zeros((n * count, 12)),
        f=np.zeros((n * count, 4, 3)),
        impulses=np.zeros((count, 4, 3)),
        **SOLVED,
    )


def test_the_terms_check_measures_each_term_independently():
    calf = STAND_POSE[2]
    base = StrideProblem(Gait(0.4, 0.5, 0.3, "pronk"), 0.5, nodes=3)
    stride = _landing_stride(base)
    assert check.terms(stride) == 0.0  # no term set: nothing to violate
    # a translating trunk: every landing foot's centre moves with it
    np.testing.assert_allclose(check.landing_velocities(stride), np.tile([0.3, 0.0, -0.5], (4, 1)), atol=1e-12)
    stride.problem = replace(base, landing_velocity=(0.1, -2.0, -0.01))
    assert check.terms(stride) == pytest.approx(0.2)  # 0.3 m/s forward against 0.1
    stride.problem = replace(base, landing_velocity=(0.5, -2.0, -0.6))
    assert check.terms(stride) == pytest.approx(0.1)  # -0.5 m/s down against at most -0.6
    # the calf of each foot down (the first phase's 3 nodes, 4 feet), against a range 0.05 rad above it
    assert check.stance_calves(stride).shape == (12,)
    stride.problem = replace(base, stance_calf=(calf + 0.05, calf + 0.5))
    assert check.terms(stride) == pytest.approx(0.05)
    stride.problem = replace(base, stance_calf=(calf - 0.1, calf + 0.1))
    assert check.terms(stride) == 0.0
    # planar: the trunk 1 cm sideways, then a hip abducted by 0.02 rad
    stride.problem = replace(base, planar=True)
    assert check.terms(stride) == 0.0
    stride.q[:, 1] = 0.01
    assert check.terms(stride) == pytest.approx(0.01)
    stride.q[:, 1] = 0.0
    stride.q[4, SymbolicA1().joints[3]] = 0.02  # FL's hip abduction at one node
    assert check.terms(stride) == pytest.approx(0.02)


def test_the_programme_imposes_the_terms_the_check_measures():
    """The programme's calf and landing rows, evaluated at a constructed stride, are Pinocchio's values."""
    from pipeline.trajopt.problem import Transcription

    problem = StrideProblem(
        Gait(0.4, 0.5, 0.3, "pronk"), 0.5, nodes=3, stance_calf=(-1.9, -1.2), landing_velocity=(0.1, -2.0, -0.01)
    )
    stride = _landing_stride(problem)
    # the trunk pitching and a knee bending as the feet land: a centre's velocity is not its contact point's
    stride.v[-1, 4], stride.v[-1, SymbolicA1().joints[5]] = 1.0, -2.0
    tr = Transcription(problem)
    tr.warm(stride)
    initial = tr.opti.initial()

    def values(name):
        return np.array([float(tr.opti.debug.value(expr, initial)) for expr, _, _ in tr.extra[name]])

    np.testing.assert_allclose(values("landing_velocity"), check.landing_velocities(stride).ravel(), atol=1e-9)
    np.testing.assert_allclose(values("stance_calf"), check.stance_calves(stride), atol=1e-12)
    assert {(lo, hi) for _, lo, hi in tr.extra["stance_calf"]} == {(-1.9, -1.2)}


def test_the_heading_is_checked_and_imposed():
    """The heading is the trunk's yaw at the stride's first node, not its mean; the check counts it among
    the terms; the programme's heading row, evaluated at a stride, is that yaw, held at zero, and a planar
    stride (whose yaw is held at every node) has none."""
    from pipeline.trajopt.problem import Transcription

    problem = StrideProblem(Gait(0.4, 0.5, 0.3, "pronk"), 0.5, nodes=3)
    stride = _landing_stride(problem)
    stride.q[:, 3] = 0.05 + 0.1 * np.cos(2 * np.pi * stride.t / 0.2)  # 0.15 at the start, about 0.05 on average
    assert check.heading(stride) == pytest.approx(0.15)
    assert check.terms(stride) == pytest.approx(0.15)
    stride.q[:, 3] += 0.02
    tr = Transcription(problem)
    tr.warm(stride)
    ((row, lower, upper),) = tr.extra["heading"]
    assert (lower, upper) == (0.0, 0.0)
    assert float(tr.opti.debug.value(row, tr.opti.initial())) == pytest.approx(0.17, abs=1e-12)
    assert Transcription(replace(problem, planar=True)).extra["heading"] == []


def test_the_trunk_floor_is_checked_and_imposed_at_every_node():
    """The check measures how far the trunk origin dips below ``trunk_min``; the programme's bound rows on
    the trunk's height are the nodes' heights, bounded below by ``trunk_min``."""
    from pipeline.trajopt.problem import Transcription

    problem = StrideProblem(Gait(0.4, 0.5, 0.3, "pronk"), 0.5, nodes=3, trunk_min=0.1234)
    stride = _landing_stride(problem)
    heights = 0.2 + 0.001 * np.arange(len(stride.q))
    stride.q[:, 2] = heights
    assert check.terms(stride) == 0.0
    stride.q[3, 2] = 0.1
    assert check.terms(stride) == pytest.approx(0.0234)
    stride.q[3, 2] = heights[3]
    tr = Transcription(problem)
    tr.warm(stride)
    lbg = np.array(ca_evalf(tr.opti.lbg)).ravel()
    g = np.array(tr.opti.debug.value(tr.opti.g, tr.opti.initial())).ravel()
    rows = np.isclose(lbg, 0.1234, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(np.sort(g[rows]), heights, atol=1e-12)


def test_the_bodies_clearance_against_hand_values_and_the_symbolic_model(a1):
    """At the stand pose the trunk box reaches 0.057 m below its origin and the hip cylinders (axes along
    y) their radii below the hip; pitched by θ the box's lowest corner is 0.1335 sin θ + 0.057 cos θ below.
    The programme's smooth lowest points (``SymbolicA1.body_lowest``) lie at most 0.1 mm below coal's
    distances, never above them, at random states."""
    from pipeline.trajopt.model import body_geometries

    problem = StrideProblem(Gait(0.4, 0.5, 0.3, "pronk"), 0.5, nodes=3)
    stride = _landing_stride(problem)
    z = stand_trunk_height()
    kinds = [(shape, size) for _, _, shape, size in body_geometries(a1.model)]
    assert len(kinds) == 17 and kinds[0] == ("box", (0.1335, 0.097, 0.057))
    measured = check.body_clearances(stride)
    assert measured.shape == (len(stride.q), 17)
    np.testing.assert_allclose(measured[:, 0], z - 0.057, atol=1e-9)
    hips = [col for col, (shape, _) in enumerate(kinds) if shape == "cylinder"]
    assert len(hips) == 8
    np.testing.assert_allclose(measured[0, hips], z - np.array([kinds[c][1][0] for c in hips]), atol=1e-9)
    theta = 0.3
    stride.q[:, 4] = theta
    np.testing.assert_allclose(
        check.body_clearances(stride)[:, 0], z - 0.1335 * np.sin(theta) - 0.057 * np.cos(theta), atol=1e-9
    )
    for q, _, _ in _states(np.random.default_rng(3), count=6):
        stride.q[:] = q
        exact = check.body_clearances(stride)[0]
        smooth = np.array(a1.body_lowest(q)).ravel()
        assert np.all(smooth <= exact + 1e-9) and np.all(exact - smooth <= 1e-4)


def test_the_programme_imposes_the_bodies_clearance_the_check_measures():
    from pipeline.trajopt.problem import Transcription

    problem = StrideProblem(Gait(0.4, 0.5, 0.3, "pronk"), 0.5, nodes=3, trunk_min=0.0, body_clearance=0.005)
    stride = _landing_stride(problem)
    assert check.terms(stride) == 0.0  # standing: every body clears 5 mm
    stride.q[2, 2] = 0.05  # one node's trunk 5 cm high: its box 7 mm into the ground, its legs deeper
    lowest = check.body_clearances(stride)
    assert lowest[2, 0] == pytest.approx(0.05 - 0.057) and lowest[2].min() < -0.1
    assert np.all(np.delete(lowest, 2, axis=0) > 0.005)  # the other nodes still clear
    assert check.terms(stride) == pytest.approx(0.005 - lowest[2].min())
    tr = Transcription(problem)
    tr.warm(stride)
    initial = tr.opti.initial()
    rows = np.array([np.array(tr.opti.debug.value(expr, initial)).ravel() for expr, _, _ in tr.extra["body_clearance"]])
    assert {lo for _, lo, _ in tr.extra["body_clearance"]} == {0.005}
    # one row set per node of each phase (a phase's first node is the one before's last)
    np.testing.assert_allclose(rows, lowest, atol=1e-4)


def test_the_librarys_strides_keep_the_trunk_above_the_fall_height():
    from pipeline.trajopt.library import chains

    design = TrajectoryDesign()
    every = chains(design, ActuatorSettings(), ActuatorSettings(), 0.15)
    for chain in every:
        expected = design.anchor.trunk_min if chain.plant == "anchor" else 0.15 + design.trunk_margin
        assert chain.base.trunk_min == pytest.approx(expected), chain
        assert chain.base.body_clearance == (None if chain.plant == "anchor" else design.body_clearance)
    assert {c.plant for c in every} == {"realistic", "anchor"}


def test_each_legs_swing_is_its_phases_from_lift_off_in_time_order():
    from pipeline.trajopt.problem import swing_phases

    trot = contact_sequence(Gait(0.4, 0.5, 0.3, "trot"))  # FR+RL, flight, FL+RR, flight
    assert swing_phases(trot) == [[1, 2, 3], [3, 0, 1], [3, 0, 1], [1, 2, 3]]  # FL's swing spans the end
    assert swing_phases(contact_sequence(Gait(0.4, 0.5, 0.3, "pronk"))) == [[1]] * 4
    stand = (Phase((True,) * 4, 1.0),)
    assert swing_phases(stand) == [[]] * 4  # a foot never lifted has no swing


def _trot_stride(problem: StrideProblem, rng) -> Stride:
    """A trot's four phases of unequal durations at the stand pose, the trunk's height and pitch varying
    from node to node (the feet at varying heights), the nodes' times those of the durations."""
    a1 = SymbolicA1()
    n, count = problem.nodes, len(problem.phases)
    durations = np.array([0.11, 0.05, 0.13, 0.04])
    starts = np.r_[0.0, np.cumsum(durations)[:-1]]
    q = np.zeros((n * count, NQ))
    q[:, a1.joints] = STAND_POSE
    q[:, 2] = stand_trunk_height() + rng.uniform(0.0, 0.05, n * count)
    q[:, 4] = rng.uniform(-0.2, 0.2, n * count)
    return Stride(
        problem=problem,
        durations=durations,
        phase_of_node=np.repeat(np.arange(count), n),
        t=np.concatenate([np.linspace(a, a + d, n) for a, d in zip(starts, durations, strict=True)]),
        q=q,
        v=np.zeros((n * count, NQ)),
        a=np.zeros((n * count, NQ)),
        u=np.zeros((n * count, 12)),
        f=np.zeros((n * count, 4, 3)),
        impulses=np.zeros((count, 4, 3)),
        **SOLVED,
    )


def test_the_swing_profile_check_measures_each_swing_node_against_the_step():
    """On a pronk standing still, every flight node's foot is on the ground: its clearance is minus the
    step's profile at its time, worst at the middle; with the trunk raised by the profile and 1 mm more,
    every node clears by 1 mm."""
    problem = StrideProblem(Gait(0.4, 0.5, 0.3, "pronk"), 0.5, nodes=5, clearance=0.03, swing_profile=True)
    stride = _landing_stride(problem)
    stride.durations = np.array([0.1, 0.08])
    stride.t = np.r_[np.linspace(0.0, 0.1, 5), np.linspace(0.1, 0.18, 5)]
    x = np.linspace(0.0, 1.0, 5)
    step = 0.03 * (1.0 - np.cos(2.0 * np.pi * x)) / 2.0
    np.testing.assert_allclose(check.swing_clearances(stride), np.tile(-step, 4), atol=1e-9)
    assert check.terms(stride) == pytest.approx(0.03)
    stride.q[5:, 2] += step + 0.001  # the flight's nodes: the whole robot raised
    np.testing.assert_allclose(check.swing_clearances(stride), 0.001, atol=1e-9)
    assert check.terms(stride) == 0.0


def test_the_programme_imposes_the_swing_profile_the_check_measures():
    """The programme's swing-profile rows at a constructed trot (swings over three phases, one across the
    stride's end, of unequal durations) are the check's values from Pinocchio and the nodes' times, but at
    each swing's lift-off and touchdown node and at a phase's first node, the one before's last."""
    from pipeline.trajopt.problem import Transcription, swing_phases

    problem = StrideProblem(Gait(0.4, 0.5, 0.3, "trot"), 0.5, nodes=4, clearance=0.03, swing_profile=True)
    stride = _trot_stride(problem, np.random.default_rng(11))
    tr = Transcription(problem)
    tr.warm(stride)
    initial = tr.opti.initial()
    rows = np.array([float(tr.opti.debug.value(expr, initial)) for expr, _, _ in tr.extra["swing_profile"]])
    measured = iter(check.swing_clearances(stride))
    expected = []
    for swing in swing_phases(problem.phases):
        for j, _ in enumerate(swing):
            for i in range(problem.nodes):
                value = next(measured)
                if i > 0 and not (j == len(swing) - 1 and i == problem.nodes - 1):
                    expected.append(value)
    np.testing.assert_allclose(rows, expected, atol=1e-9)
    assert {(lo, hi) for _, lo, hi in tr.extra["swing_profile"]} == {(0.0, np.inf)}
    assert len(rows) == 4 * (3 * 3 - 1)  # per leg 3 x 3 + 1 instants of its swing, less lift-off and touchdown


def _fake_solver(costs: dict):
    """A stand-in for a chain's ``one``: each solve named by its pass, speed and stride guess or origin,
    accepted at ``costs[name]`` (0.9 where not named), its folder that name; the calls in order."""
    from pathlib import Path

    calls = []

    def one(pass_, speed, origin, start, guess):
        name = f"{pass_}@{speed:g}<{origin}"
        calls.append((name, start))
        return (name, {"accepted": True, "exact_cot": costs.get(name, 0.9)}), Path(name)

    return one, calls


def test_a_chain_goes_on_from_the_cheapest_stride_of_each_speed():
    from pipeline.trajopt.library import walk_chain

    costs = {
        "cold@0.5<cold x1": 0.5, "cold@1<cold x1.6": 0.3, "up@1<cold@0.5<cold x1": 0.6, "up@1.5<cold@1<cold x1.6": 0.4
    }  # fmt: skip
    one, calls = _fake_solver(costs)
    results, folders = walk_chain([0.5, 1.0, 1.5], (1.0, 1.6), True, one, "cot")
    starts = dict(calls)
    # up: 1.0 from the cheaper cold try at 0.5; 1.5 from the cold try at 1.0, cheaper than the up pass there
    assert starts["up@1<cold@0.5<cold x1"] == "cold@0.5<cold x1"
    assert starts["up@1.5<cold@1<cold x1.6"] == "cold@1<cold x1.6"
    # down: 1.0 from the cheapest at 1.5, 0.5 from the cheapest at 1.0 (its cold try, 0.3)
    assert "down@1<up@1.5<cold@1<cold x1.6" in starts
    assert starts["down@0.5<cold@1<cold x1.6"] == "cold@1<cold x1.6"
    assert results[("up", 0.5)][0] == "cold@0.5<cold x1" and results[("cold1", 0.5)][0] == "cold@0.5<cold x1.6"
    assert len(calls) == 3 * 2 + 2 + 2  # two cold tries per speed, two up, two down
    one, calls = _fake_solver(costs)
    walk_chain([0.5, 1.0, 1.5], (1.0, 1.6), False, one, "cot")
    assert [name for name, _ in calls] == [
        "cold@0.5<cold x1",
        "cold@0.5<cold x1.6",
        "up@1<cold@0.5<cold x1",
        "up@1.5<up@1<cold@0.5<cold x1",
        "down@1<up@1.5<up@1<cold@0.5<cold x1",
        "down@0.5<up@1<cold@0.5<cold x1",
    ]  # without cold tries beyond the slowest speed, the up pass alone carries the chain


def test_a_chains_planned_solves_are_the_solves_it_asks_for():
    from pipeline.trajopt.library import chain_progress, planned_solves, walk_chain

    for speeds in ([1.0], [0.5, 1.0], [0.25 * k for k in range(1, 13)]):
        for guesses in ((1.0,), (1.0, 1.6), (0.8, 1.0, 1.6)):
            for every in (True, False):
                one, calls = _fake_solver({})
                walk_chain(speeds, guesses, every, one, "cot")
                assert len(calls) == planned_solves(len(speeds), len(guesses), every), (speeds, guesses, every)
    # the time to go: the mean of the solves made here times the solves left; none made yet, none known
    assert chain_progress(10, 46, 4, 4 * 300.0) == "10/46 of the chain, 36 left, ~180 min to go"
    assert chain_progress(3, 46, 0, 0.0) == "3/46 of the chain, 43 left, time to go unknown"


# -- the library on disk -----------------------------------------------------------------------------------
def _problem() -> StrideProblem:
    return StrideProblem(Gait(0.9999, 0.5, 0.3, "pronk"), 0.5, nodes=5)


def test_a_solve_round_trips_and_a_changed_file_is_not_believed(tmp_path):
    problem = _problem()
    stride = _stand_stride()
    stride.problem = problem
    stride.durations = np.array([0.1, 0.0])[: len(problem.phases)] if len(problem.phases) == 2 else stride.durations
    n = problem.nodes
    count = len(problem.phases)
    stride.q, stride.v, stride.a = (np.tile(x[:1], (n * count, 1)) for x in (stride.q, stride.v, stride.a))
    stride.q[:, 0] = np.linspace(0.0, 0.05, n * count)
    stride.u, stride.f = np.tile(stride.u[:1], (n * count, 1)), np.tile(stride.f[:1], (n * count, 1, 1))
    stride.t, stride.phase_of_node = np.linspace(0, 0.1, n * count), np.repeat(np.arange(count), n)
    stride.durations = np.full(count, 0.1 / count)
    stride.impulses = np.zeros((count, 4, 3))
    key = problem_key(problem, "up", "test", TrajectoryDesign())
    folder = tmp_path / f"up_v0.50_{key}"
    write_solve(stride, folder, key, "test", TrajectoryDesign())
    back, meta = read_solve(folder, problem, key, TrajectoryDesign())
    np.testing.assert_array_equal(back.q, stride.q)
    np.testing.assert_array_equal(back.f, stride.f)
    assert meta["key"] == key and not meta["accepted"]  # a sliding stand is no stride: rejected, with why
    assert "integration" in meta["reason"] or "ground" in meta["reason"]
    assert read_solve(folder, problem, "another", TrajectoryDesign()) is None  # another solve's key
    longer = problem_key(problem, "up", "test", TrajectoryDesign(max_iter=TrajectoryDesign().max_iter * 2))
    assert read_solve(folder, problem, longer, TrajectoryDesign()) is None  # cut off at another iteration limit
    nodes = folder / "nodes.csv"
    nodes.write_text(nodes.read_text().replace("0.", "1.", 1))
    assert read_solve(folder, problem, key, TrajectoryDesign()) is None  # edited since written: not believed
    json.loads((folder / "meta.json").read_text())


def test_pick_keeps_the_cheaper_accepted_pass():
    keys = ("gait", "speed", "pass", "accepted", "cot")
    table = [
        ("bound", 1.0, "up", True, 0.5),
        ("bound", 1.0, "down", True, 0.4),
        ("bound", 2.0, "up", True, 0.6),
        ("bound", 2.0, "down", False, 0.1),
        ("trot", 1.0, "up", False, 0.3),
    ]
    rows = pd.DataFrame([dict(zip(keys, r, strict=True)) | {"measure": "cot", "plant": "realistic"} for r in table])
    kept = pick(rows).set_index(["gait", "speed"])
    assert kept.loc[("bound", 1.0), "pass"] == "down"
    assert kept.loc[("bound", 2.0), "pass"] == "up"  # the cheaper one was not accepted
    assert not kept.loc[("trot", 1.0), "accepted"]  # none accepted: kept with its reason


def test_the_design_refuses_a_gait_it_does_not_define():
    with pytest.raises(ValueError, match="no entry in trajopt.sequences"):
        TrajectoryDesign(gaits=("bound", "canter"))


# -- one solve (the integration tier) ----------------------------------------------------------------------
@pytest.mark.integration
def test_a_solved_pronk_passes_every_independent_check():
    """A pronk at 0.5 m/s, the library's 8 nodes a phase: IPOPT converges; Pinocchio's integration stays near the nodes;
    forces in the cone; the stride closes at its speed; and the smoothed objective lies within the
    smoothing's bound of the exact eq. 3 COT (12 joints × ε × T over m g d)."""
    from pipeline.trajopt.problem import Transcription

    problem = StrideProblem(Gait(0.4, 0.5, 0.3, "pronk"), 0.5, nodes=8, smoothing=0.1, stride_guess=0.25)
    tr = Transcription(problem)
    tr.guess()
    stride = tr.solve(max_iter=1500)
    assert stride.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    integ = check.integrate(stride)
    assert integ.position < 0.002 and integ.angle < 0.05 and integ.foot_height < 0.002
    assert check.contacts(stride) < 0.1
    closure, speed_error = check.closure(stride)
    assert closure < 1e-6 and speed_error < 1e-6
    assert check.impacts(stride) < 1e-3
    exact = check.exact_cot(stride, "cot")
    d = stride.q[-1, 0] - stride.q[0, 0]
    bound = 12 * problem.smoothing * stride.stride_duration / (TOTAL_MASS * GRAVITY * d)
    assert -1e-6 <= exact - stride.objective <= bound + 1e-4


def test_the_map_s_lines_take_each_map_gait_s_cheapest_accepted_stride(tmp_path):
    from pipeline.report.trajopt import map_figure, map_lines
    from pipeline.study.config import GaitMapDesign

    row = dict(plant="realistic", measure="cot_electrical", accepted=True)
    library = pd.DataFrame(
        [
            row | dict(gait="trot", speed=0.5, cot_electrical=0.40),
            row | dict(gait="trot_no_flight", speed=0.5, cot_electrical=0.30),  # the cheaper trot at 0.5
            row | dict(gait="trot", speed=1.5, cot_electrical=0.50),
            row | dict(gait="trot_no_flight", speed=1.5, cot_electrical=0.45, accepted=False),  # not accepted
            row | dict(gait="bound", speed=0.5, cot_electrical=0.90, plant="anchor"),  # another model
            row | dict(gait="bound", speed=0.5, cot_electrical=0.20, measure="cot"),  # optimised for eq. 3
            row | dict(gait="bound_no_flight", speed=0.5, cot_electrical=0.10),  # no gait of the map
        ]
    )
    lines = map_lines(library, "cot_electrical")
    assert lines.to_dict("records") == [
        {"gait": "trot", "speed": 0.5, "cot": 0.30},
        {"gait": "trot", "speed": 1.5, "cot": 0.50},
    ]
    optima = pd.DataFrame(
        [
            {"gait": "trot", "speed": v, "cot": c, "cot_low": c - 0.01, "cot_high": c + 0.01, "robust": True}
            for v, c in ((0.5, 0.9), (1.5, 0.7))
        ]  # fmt: skip
    )
    design = GaitMapDesign()
    map_figure(library, optima, design, tmp_path / "map.png")
    assert (tmp_path / "map.png").stat().st_size > 10_000


def test_the_figure_marks_every_tracked_stride_a_failed_one_at_its_trajectory_s_cost(tmp_path, monkeypatch):
    import matplotlib.figure

    from pipeline.report.trajopt import figure

    row = dict(plant="realistic", measure="cot_electrical", accepted=True, gait="bound")
    library = pd.DataFrame([row | dict(speed=v, cot_electrical=c) for v, c in ((0.5, 0.6), (1.0, 0.4), (1.5, 0.45))])
    track = dict(gait="bound", measure="cot_electrical")
    tracking = pd.DataFrame(
        [
            track | dict(speed=0.5, status="faithful", tracked_cot_electrical=0.63, trajectory_cot_electrical=0.6),
            track | dict(speed=1.0, status="unfaithful", tracked_cot_electrical=0.48, trajectory_cot_electrical=0.4),
            track | dict(speed=1.5, status="failed", tracked_cot_electrical=np.nan, trajectory_cot_electrical=0.45),
        ]
    )
    drawn = {}

    def keep(fig, *args, **kwargs):
        drawn.update({line.get_label(): line.get_xydata().tolist() for line in fig.axes[0].get_lines()})

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", keep)
    figure(library, None, tmp_path / "f.png", tracking)
    assert drawn["bound tracked in MuJoCo, faithful"] == [[0.5, 0.63]]
    assert drawn["bound tracked, not faithful"] == [[1.0, 0.48]]
    assert drawn["bound tracked, failed (at the optimum)"] == [[1.5, 0.45]]


def test_the_anchor_s_table_sets_each_gait_beside_its_own_number():
    from pipeline.report.anchor import ANCHOR_COT
    from pipeline.report.trajopt import _anchor

    row = dict(plant="anchor", measure="cot", accepted=True, reason="")
    library = pd.DataFrame(
        [
            row | dict(gait="pronk", speed=0.5, cot=0.924),
            row | dict(gait="bound", speed=0.5, cot=0.365),
            row | dict(gait="bound_no_flight", speed=2.5, cot=0.9),  # beyond the anchor's B0 library
            row | dict(gait="bound", speed=1.5, cot=0.5, accepted=False, reason="IPOPT: Maximum_Iterations_Exceeded"),
        ]
    )
    text = "\n".join(_anchor(library, TrajectoryDesign()))
    assert f"| 0.5 | pronk | 0.924 | {ANCHOR_COT['pronk'][0.5]:.3f} | {0.924 / ANCHOR_COT['pronk'][0.5]:.2f} |" in text
    assert f"| 0.5 | bound | 0.365 | 0.730 | {0.365 / 0.73:.2f} | accepted |" in text
    assert "| 2.5 | bound_no_flight | 0.900 | — | — | accepted |" in text
    assert "rejected: IPOPT: Maximum_Iterations_Exceeded" in text
    assert "at least 50 ms" in text and "-110° to -70°" in text


def test_a_planar_stride_s_held_coordinates_cannot_zigzag():
    """Holding y, yaw, roll and abduction at zero by their positions alone would leave their rates free to
    alternate in sign from node to node (trapezoidal collocation: q constant for v_k = -v_(k-1)); the
    programme holds their accelerations at every node and their rates after each landing."""
    from pipeline.trajopt.problem import Transcription

    problem = StrideProblem(Gait(0.4, 0.5, 0.3, "pronk"), 0.5, nodes=3, planar=True)
    stride = _landing_stride(problem)
    tr = Transcription(problem)

    def worst(s):
        tr.warm(s)
        initial = tr.opti.initial()
        return max(float(np.abs(tr.opti.debug.value(expr, initial)).max()) for expr, _, _ in tr.extra["planar"])

    assert worst(stride) == 0.0
    hip = SymbolicA1().joints[3]  # FL's abduction
    zigzag = replace(stride, v=stride.v.copy())
    zigzag.v[:, hip] = 0.1 * (-1.0) ** np.arange(len(zigzag.v))  # positions unchanged by the collocation
    assert np.allclose(zigzag.v[1:, hip] + zigzag.v[:-1, hip], 0.0)
    assert worst(zigzag) == pytest.approx(0.1)  # the rate after the landing (the first node)
    turning = replace(stride, a=stride.a.copy())
    turning.a[4, 3] = 0.5  # a yaw acceleration
    assert worst(turning) == pytest.approx(0.5)
    tilted = replace(stride, q=stride.q.copy())
    tilted.q[0, 5] = 0.02  # the first node rolled
    assert worst(tilted) == pytest.approx(0.02)
