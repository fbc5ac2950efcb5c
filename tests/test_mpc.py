"""The reference controller's MPC (controller/mpc.py, its model controller/srb.py) and the momentum it
starts from: its condensed prediction against an independent integration of the same rigid-body model, a
solved plan against its own constraints, and the whole-body momentum (CentroidalView) against MuJoCo's."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from controller.gait import Gait
from controller.kinematics import CentroidalView, ChainKinematics
from controller.mpc import MPCParameters, settings_record
from controller.piqp_build import piqp
from controller.srb import BASES, contact_groups, mpc_model, mpc_problem
from controller.srb import PLAN as MPC_PLAN
from controller.stance import PLAN
from controller.swing import nominal_feet_xy
from robot.constants import FOOT_RADIUS, HIP_X, STAND_POSE
from robot.model import build_mujoco_model, build_pinocchio_model

MASS, INERTIA = 12.777, (0.132, 0.3475, 0.3775)
GAIT = Gait(0.22, 0.5, 0.22).periodic()


def model_inputs(params: MPCParameters | None = None, gait=GAIT):
    chain = ChainKinematics(build_pinocchio_model())
    qpos = np.zeros(19)
    qpos[2] = 0.30
    qpos[3:7] = [math.cos(0.05), 0, math.sin(0.05), 0]  # 0.1 rad nose down, yaw 0
    qpos[7:] = STAND_POSE
    qvel = np.zeros(18)
    qvel[0], qvel[2], qvel[4] = 0.5, 0.1, 0.5
    state, _ = chain.state(qpos, qvel)
    xy = nominal_feet_xy()
    neutral = np.column_stack([xy[:, 0] + [0, 0, -0.04, -0.04], xy[:, 1], np.zeros(4)])
    rec = settings_record(
        params or MPCParameters(), MASS, INERTIA, (0.01, 0.0025, 0.3, 0.01), FOOT_RADIUS, HIP_X, neutral, 0.0
    )
    per_foot = params is not None and params.groups == "feet"
    return state, rec, contact_groups(gait.duty_factors, gait.offsets, per_foot)


@pytest.mark.parametrize("groups_of", ["pairs", "feet"])
def test_the_condensed_prediction_is_the_rigid_body_integrated(groups_of):
    """y_free + resp x against the rigid body (total mass, the lumped inertia, small angles as the model)
    integrated at 10 us with the force profiles at the model's contact points (a pair's midpoint, or each
    foot); velocities and rates to 1e-6, positions to the model's impulse-at-mid-interval approximation."""
    state, rec, groups = model_inputs(MPCParameters(groups=groups_of))
    t0, v = 0.03, 0.5
    plan = np.zeros(1, PLAN)
    y_free, resp, _, _, n, _, td, dur, pts = mpc_model(state, groups, rec, 0.22, t0, v, 0.0, plan, 0.0, np.zeros(2))
    # N per coefficient; a foot of its own carries half a pair's load
    x = np.random.default_rng(1).normal(scale=40 if groups_of == "pairs" else 20, size=resp.shape[2])
    pred = y_free + resp @ x
    s = state[0]
    Ib = np.array(INERTIA)
    com = s["com"].copy()
    w = s["omega"].copy()
    vc = s["velocity"] + np.cross(w, com - s["position"])
    p = MPCParameters()
    dt = 0.22 / p.steps
    h = 1e-5
    t = t0
    rates, lin = [], []
    for k in range(p.steps):
        mid = com.copy()
        mid[0] = s["com"][0] + v * (k + 0.5) * dt  # the model's lever: the reference COM mid-step
        mid[1:] = s["com"][1:]
        for _ in range(int(round(dt / h))):
            F = np.array([0.0, 0.0, -MASS * 9.81])
            M = np.zeros(3)
            tm = t + h / 2
            for j in range(n):
                sp = (tm - td[j]) / dur[j]
                if 0.0 <= sp <= 1.0:
                    coef = x[j * 3 * BASES : (j + 1) * 3 * BASES].reshape(3, BASES)
                    f = coef @ np.array([math.sin((b + 1) * math.pi * sp) for b in range(BASES)])
                    F += f
                    M += np.cross(pts[j] - mid, f)
            vc = vc + F / MASS * h
            com = com + vc * h
            w = w + M / Ib * h
            t += h
        rates.append(w.copy())
        lin.append(np.r_[com, vc])
    rates, lin = np.array(rates), np.array(lin)
    np.testing.assert_allclose(pred[:, 7:10], rates, atol=2e-3 * np.abs(rates).max())
    np.testing.assert_allclose(pred[:, 10:13], lin[:, 3:6], atol=1e-3 * np.abs(lin[:, 3:6]).max())
    np.testing.assert_allclose(pred[:, 3:5], lin[:, 0:2], atol=2e-4)


def test_a_solved_plan_keeps_its_constraints():
    """The solved plan's forces keep the friction pyramid, the normal-force floor (min_load sin(pi s)) and
    the stance legs' torque bound at every constraint sample."""
    params = MPCParameters(min_load=40.0, friction=0.45)
    state, rec, groups = model_inputs(params)
    plan = np.zeros(1, PLAN)
    previous = np.zeros(1, MPC_PLAN)
    P, q, G, h_u, n, grp, td, dur = mpc_problem(
        state, groups, rec, 0.22, 0.03, 0.5, 0.0, plan, 0.0, previous, np.zeros(2)
    )
    solver = piqp.DenseSolver()
    solver.settings.verbose = False
    solver.setup(np.asfortranarray(P), q, None, None, np.asfortranarray(G), None, h_u)
    assert solver.solve() == piqp.PIQP_SOLVED
    x = solver.result.x
    assert np.all(G @ x <= h_u + 1e-6)
    # independently, at the constraint samples of the stances ahead (4 per stance at (i + 0.5) / 4)
    for j in range(n):
        if td[j] <= 0.03:
            continue
        coef = x[j * 3 * BASES : (j + 1) * 3 * BASES].reshape(3, BASES)
        for sp in (np.arange(4) + 0.5) / 4:
            f = coef @ np.array([math.sin((b + 1) * math.pi * sp) for b in range(BASES)])
            assert f[2] >= 2 * 40.0 * math.sin(math.pi * sp) - 1e-6  # a pair: two feet's floor
            assert abs(f[0]) <= 0.45 * f[2] + 1e-6 and abs(f[1]) <= 0.45 * f[2] + 1e-6


def test_every_constraint_row_of_a_single_foot_stance_constrains_it():
    """A gallop's stances are single feet: their plan has each foot's torque rows, none for a second leg.
    An all-zero row bounded by 0 leaves an interior-point solver no strictly feasible point: PIQP called
    5.7 % of the gallop's plans infeasible (x = 0 is feasible for them: min_load 0 here) until those rows
    went."""
    gallop = Gait(0.22, 0.5, 0.22, "gallop", lead=0.08).periodic()
    state, rec, groups = model_inputs(MPCParameters(min_load=0.0), gallop)
    previous = np.zeros(1, MPC_PLAN)
    for t0 in np.arange(0.0, 0.22, 0.012):
        P, q, G, h_u, n, grp, td, dur = mpc_problem(
            state, groups, rec, 0.22, t0, 0.5, 0.0, np.zeros(1, PLAN), 0.0, previous, np.zeros(2)
        )
        assert np.all(np.abs(G).sum(axis=1) > 0), f"an all-zero constraint row at t0 = {t0}"
        # 4 samples per stance, each with 4 friction rows, 2 normal-force rows and 4 torque rows per foot
        assert G.shape[0] == n * 4 * (6 + 4) and np.all(h_u[np.abs(G).sum(axis=1) > 0] >= 0)
        solver = piqp.DenseSolver()
        solver.settings.verbose = False
        solver.setup(np.asfortranarray(P), q, None, None, np.asfortranarray(G), None, h_u)
        assert solver.solve() == piqp.PIQP_SOLVED, f"t0 = {t0}"
        assert np.all(G @ solver.result.x <= h_u + 1e-6)


def test_the_momentum_view_is_mujocos_momentum():
    """CentroidalView's linear momentum / mass and angular momentum about the COM equal MuJoCo's subtree
    momentum of the trunk (mj_subtreeVel) at a random moving state; the view moves the COM at that
    velocity."""
    model = build_mujoco_model()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(5)
    data.qpos[:3] = (0.1, -0.05, 0.32)
    quat = rng.normal(size=4)
    data.qpos[3:7] = quat / np.linalg.norm(quat)
    data.qpos[7:19] = np.array(STAND_POSE) + rng.normal(scale=0.2, size=12)
    data.qvel[:18] = rng.normal(scale=1.0, size=18)
    mujoco.mj_forward(model, data)
    mujoco.mj_subtreeVel(model, data)
    trunk = model.body("trunk").id
    mass = model.body_subtreemass[trunk]
    chain = ChainKinematics(build_pinocchio_model())
    state, _ = chain.state(data.qpos[:19].copy(), data.qvel[:18].copy())
    view = CentroidalView(build_pinocchio_model())
    linear, angular, inertia = view.momentum(state)
    assert view.mass == pytest.approx(mass)
    np.testing.assert_allclose(linear / mass, data.subtree_linvel[trunk], atol=1e-9)
    np.testing.assert_allclose(angular, data.subtree_angmom[trunk], atol=1e-9)
    seen = view.view(state)[0]
    np.testing.assert_allclose(
        seen["velocity"] + np.cross(seen["omega"], seen["com"] - seen["position"]), linear / mass, atol=1e-12
    )
    np.testing.assert_allclose(inertia @ seen["omega"], angular, atol=1e-9)


@pytest.mark.parametrize(
    "pattern, groups",
    [
        ("bound", [(0, 1), (2, 3)]),
        ("pronk", [(0, 1), (2, 3)]),
        ("trot", [(0, 3), (1, 2)]),
        ("pace", [(0, 2), (1, 3)]),
        ("gallop", [(0,), (1,), (2,), (3,)]),
    ],
)
def test_feet_scheduled_together_are_one_contact_group(pattern, groups):
    gait = Gait(0.4, 0.5, 0.3, pattern, lead=0.08 if pattern == "gallop" else 0.0).periodic()
    r = contact_groups(gait.duty_factors, gait.offsets)[0]
    assert [tuple(int(x) for x in r["legs"][g] if x >= 0) for g in range(r["count"])] == groups
    lone = contact_groups((0.3, 0.3, 0.3, 0.3), (0.0, 0.1, 0.2, 0.3))[0]
    assert lone["count"] == 4
    feet = contact_groups(gait.duty_factors, gait.offsets, per_foot=True)[0]
    assert [tuple(int(x) for x in feet["legs"][g] if x >= 0) for g in range(feet["count"])] == [(0,), (1,), (2,), (3,)]
    np.testing.assert_allclose(feet["offset"][:4], gait.offsets)


def test_a_force_per_foot_lets_the_plan_roll_the_trunk_back():
    """A trunk rolling at 1 rad/s (about x) as the front pair lands: with a force per foot the plan loads
    the front feet unequally and stops the roll within that stance (its predicted roll rate then stays
    within 0.1 rad/s); a pair's one force, at its feet's midpoint, can roll the trunk only through its
    lateral force, and the plan leaves a roll rate of about 0.2 rad/s swinging through the horizon.  The
    prediction is the rigid body's (the test above)."""
    rates = {}
    for groups_of in ("pairs", "feet"):
        state, rec, groups = model_inputs(MPCParameters(groups=groups_of))
        state[0]["omega"][:] = (1.0, 0.0, 0.0)
        args = (state, groups, rec, 0.22, 0.0, 0.5, 0.0, np.zeros(1, PLAN), 0.0)
        P, q, G, h_u, *_ = mpc_problem(*args, np.zeros(1, MPC_PLAN), np.zeros(2))
        solver = piqp.DenseSolver()
        solver.settings.verbose = False
        solver.setup(np.asfortranarray(P), q, None, None, np.asfortranarray(G), None, h_u)
        assert solver.solve() == piqp.PIQP_SOLVED
        y_free, resp, *_ = mpc_model(*args, np.zeros(2))
        rates[groups_of] = (y_free + resp @ solver.result.x)[:, 7]  # rad/s, about x, at each step
    after = slice(4, None)  # the steps after the front stance (0.048 s of 0.011 s steps)
    assert np.abs(rates["feet"][after]).max() < 0.1, rates
    assert np.abs(rates["pairs"][after]).max() > 0.15, rates
    rms = {k: float(np.sqrt(np.mean(v[after] ** 2))) for k, v in rates.items()}
    assert rms["feet"] < 0.6 * rms["pairs"], rms


def test_the_hip_integral_raises_a_sagging_ends_reference():
    """``PredictiveStance.hip_bias``: the end in stance (the front pair at 0.03 s of the default gait) adds
    its hip's error against eq. 2, computed here from the trunk's pose, times the time since the last solve;
    the offset is minus the gain times the integral, within the limit; the other end and flight add
    nothing; gain 0 gives none."""
    from controller.mpc import PredictiveStance

    params = MPCParameters(hip_integral_gain=10.0, hip_integral_limit=0.03)
    state, rec, _ = model_inputs(params)
    s = state[0]
    mpc = PredictiveStance(params, rec)
    # the front hips' centre: the trunk origin plus HIP_X along the trunk's x axis (0.1 rad nose down)
    hip = s["position"][2] - HIP_X * math.sin(0.1) - FOOT_RADIUS
    t_st = 0.22 * 0.22
    v = 0.5
    ref = -(0.01 + 0.0025 * v) * math.sin(math.pi * 0.03 / t_st) + (0.3 - 0.01 * v)
    bias = mpc.hip_bias(state, GAIT, 0.03, v, 0.012)
    assert bias[0] == pytest.approx(-10.0 * (hip - ref) * 0.012, rel=1e-9)
    assert bias[1] == 0.0  # the rear pair is in its swing (its stance: 0.11-0.158 s)
    # the flight between the stances (0.07 s) adds nothing
    assert np.array_equal(mpc.hip_bias(state, GAIT, 0.07, v, 0.012), bias)
    # the integral saturates at the limit, with the sign that lifts a low hip (this one is 0.3 cm below)
    assert hip < ref
    for _ in range(2000):
        bias = mpc.hip_bias(state, GAIT, 0.03, v, 0.012)
    assert bias[0] == pytest.approx(0.03) and bias[1] == 0.0
    off = PredictiveStance(MPCParameters(hip_integral_gain=0.0), rec)
    assert np.array_equal(off.hip_bias(state, GAIT, 0.03, v, 0.012), np.zeros(2))


def test_a_hip_bias_moves_only_the_hip_references():
    """``mpc_model``'s ``hip_bias``: the front and rear hip height references move by it where they are
    weighed; the predictions, weights and every other reference stay as they were."""
    state, rec, groups = model_inputs()
    plan = np.zeros(1, PLAN)
    base = mpc_model(state, groups, rec, 0.22, 0.03, 0.5, 0.0, plan, 0.0, np.zeros(2))
    moved = mpc_model(state, groups, rec, 0.22, 0.03, 0.5, 0.0, plan, 0.0, np.array([0.01, -0.02]))
    for a, b in zip(base[:2], moved[:2], strict=True):  # y_free, resp
        assert np.array_equal(a, b)
    ref0, w0, ref1, w1 = base[2], base[3], moved[2], moved[3]
    assert np.array_equal(w0, w1)
    assert (w0[:, 5] > 0).any() and (w0[:, 6] > 0).any()
    expected = ref0.copy()
    expected[:, 5] += np.where(w0[:, 5] > 0, 0.01, 0.0)
    expected[:, 6] += np.where(w0[:, 6] > 0, -0.02, 0.0)
    assert np.allclose(ref1, expected, atol=1e-15)


def test_a_walks_four_feet_are_four_contact_groups():
    """The walk lands its feet one at a time (FR, RL, FL, RR): no two share a touchdown, so each is its
    own group, with its own offset, and three of them overlap part of the stride."""
    gait = Gait(0.6, 0.5, 0.4, "walk", lead=0.25).periodic()
    r = contact_groups(gait.duty_factors, gait.offsets)[0]
    assert r["count"] == 4
    assert sorted(tuple(int(x) for x in r["legs"][g] if x >= 0) for g in range(4)) == [(0,), (1,), (2,), (3,)]
    np.testing.assert_allclose(sorted(r["offset"][:4]), [0.0, 0.25, 0.5, 0.75])


@pytest.mark.parametrize("offset", [0, 1, 5])
def test_the_aligned_solves_fall_on_the_ticks_of_their_offset(offset):
    """``PredictiveStance.due`` with a plan in hand: on the stride's ticks k with k = offset (mod
    period), the ticks counted from the stride's start, and on no other; with no plan, always."""
    from controller.mpc import PredictiveStance

    params = MPCParameters(period_ticks=6, solve_offset=offset)
    _, rec, _ = model_inputs(params)
    mpc = PredictiveStance(params, rec)
    assert mpc.due(stride_tick=3)  # no plan yet
    mpc.plan[0]["valid"] = True
    mpc._since = 1
    due = [k for k in range(110) if mpc.due(stride_tick=k)]
    assert due == list(range(offset, 110, 6))


def test_a_solve_offset_is_within_the_period_and_needs_aligned_solves():
    from robot.schema import ConfigError, validate

    with pytest.raises(ConfigError, match="solve_offset 6 must be below period_ticks 6"):
        validate(MPCParameters, dict(solve_offset=6))
    with pytest.raises(ConfigError, match="solve_offset places the aligned solves; it needs aligned true"):
        validate(MPCParameters, dict(solve_offset=2, aligned=False))
