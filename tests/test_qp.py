"""Force QP: reproduces a feasible wrench, keeps every force in its friction pyramid, eliminates swing
feet, detects failed solves."""

from __future__ import annotations

import numpy as np
import pytest

from controller.qp import ForceQP, QPWeights

MU = 0.6


def feet(rng):
    base = np.array([[0.18, -0.13, -0.3], [0.18, 0.13, -0.3], [-0.18, -0.13, -0.3], [-0.18, 0.13, -0.3]])
    return base + rng.normal(scale=0.02, size=(4, 3))


def wrench_of(r, f, legs):
    w = np.zeros(6)
    for leg in legs:
        w[:3] += f[leg]
        w[3:] += np.cross(r[leg], f[leg])
    return w


@pytest.mark.parametrize("stance", [(True, True, False, False), (False, False, True, True), (True,) * 4])
def test_reproduces_a_feasible_wrench(stance):
    rng = np.random.default_rng(4)
    qp = ForceQP(QPWeights(alpha=1e-4, beta=0.0), 12.777, np.diag([0.132, 0.3475, 0.3775]))
    legs = [i for i in range(4) if stance[i]]
    for _ in range(30):
        r = feet(rng)
        f = np.zeros((4, 3))
        for leg in legs:
            fz = rng.uniform(40, 200)
            f[leg] = [rng.uniform(-0.4, 0.4) * fz, rng.uniform(-0.4, 0.4) * fz, fz]
        b = wrench_of(r, f, legs)
        res = qp.solve_wrench(stance, r, b)
        assert res.ok
        np.testing.assert_allclose(wrench_of(r, res.forces, legs), b, rtol=0, atol=0.02 * np.abs(b).max())
        assert np.all(res.forces[[i for i in range(4) if not stance[i]]] == 0.0)


def test_friction_pyramid_holds_for_any_demand():
    rng = np.random.default_rng(5)
    qp = ForceQP(QPWeights(), 12.777, np.diag([0.132, 0.3475, 0.3775]))
    for _ in range(200):
        stance = tuple(bool(x) for x in rng.integers(0, 2, 4))
        b = rng.normal(scale=[300, 300, 400, 40, 40, 40])
        res = qp.solve_wrench(stance, feet(rng), b)
        assert res.ok
        lam = res.forces
        tol = 1e-5 * (1 + np.abs(lam).max())
        assert np.all(lam[:, 2] >= -tol)
        assert np.all(np.abs(lam[:, 0]) <= MU * lam[:, 2] + tol)
        assert np.all(np.abs(lam[:, 1]) <= MU * lam[:, 2] + tol)
        for leg in range(4):
            if not stance[leg]:
                assert np.all(lam[leg] == 0.0)


def test_previous_solution_is_carried_and_reset():
    qp = ForceQP(QPWeights(), 12.777, np.diag([0.132, 0.3475, 0.3775]))
    r = feet(np.random.default_rng(6))
    res = qp.solve_wrench((True, True, False, False), r, np.array([0, 0, 250.0, 0, 0, 0]))
    np.testing.assert_array_equal(qp.previous, res.forces)
    qp.reset()
    assert not qp.previous.any()


def test_torque_rows_bound_the_joint_torques():
    rng = np.random.default_rng(7)
    qp = ForceQP(QPWeights(torque_limit=20.0), 12.777, np.diag([0.132, 0.3475, 0.3775]))
    jac = rng.normal(scale=0.15, size=(4, 3, 3))
    res = qp.solve_wrench((True, True, False, False), feet(rng), np.array([0, 0, 600.0, 0, 0, 0]), jac)
    assert res.ok
    for leg in (0, 1):
        assert np.all(np.abs(jac[leg].T @ res.forces[leg]) <= 20.0 + 1e-4)


def test_failed_solve_is_detected_and_counted():
    qp = ForceQP(QPWeights(), 12.777, np.eye(3))
    res = qp.solve_wrench((True, True, False, False), feet(np.random.default_rng(8)), np.full(6, np.nan))
    assert not res.ok and res.status != "solved"
    assert np.all(res.forces == 0.0)
    assert qp.failures == 1 and qp.solves == 1
