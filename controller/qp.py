"""Single-rigid-body ground-reaction-force QP (paper eq. 4), solved with PIQP.

    minimise  1/2 lam^T (A^T W1 A + alpha W2 + beta W3) lam + (-b_d^T W1 A - beta lam_prev^T W3) lam
    subject to the friction pyramid |lam_x| <= mu lam_z, |lam_y| <= mu lam_z, lam_z >= 0 on stance feet,
               and (not in the paper: see ``QPWeights.torque_limit``) |J_i^T lam_i| <= tau_max per joint.

lam stacks the ground reaction forces (ground on foot, world frame, N) of the stance feet only: swing
feet are eliminated from the problem rather than pinned to zero by equality rows.  A (6 x 3k) maps the
forces to the wrench about the COM, [I; [r_i]x], with r_i the foot position relative to the COM (world,
m); b_d = [m (a_des - g); R I_b R^T alpha_des] is the desired wrench.  lam_prev is the previous solve's
force of each foot (zero for a foot that was swinging).  Weights are the authors' (controller.md
section 3): W1 = diag(20, 20, 50, 450, 450, 450), W2 = diag(10, 10, 4) per foot, W3 = 3 I, alpha 0.001,
beta 0.1; mu = 0.6 on every foot (the paper).

One PIQP solver is kept per stance set (its dimensions are fixed), set up on first use and updated
afterwards.  A solve that does not return PIQP_SOLVED, or returns non-finite forces, is reported as
failed (``QPResult.ok`` false) and yields zero forces; the caller counts failures.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import piqp

from controller.compiled import qp_cost, qp_unpack

GRAVITY_VECTOR = np.array([0.0, 0.0, -9.81])
_ORIGIN = np.zeros(3)


@dataclass(frozen=True)
class QPWeights:
    """Weights of the force QP (paper eq. 4 names in brackets)."""

    # W1, (Fx, Fy, Fz, Mx, My, Mz): the authors' with Fx, Fy 500 instead of 20 (docs/deviations.md)
    wrench: tuple[float, ...] = (500.0, 500.0, 50.0, 450.0, 450.0, 450.0)
    force: tuple[float, float, float] = (10.0, 10.0, 4.0)  # W2, per foot (x, y, z)
    smoothness: float = 3.0  # W3 = smoothness * I
    # authors' 0.001 left the internal (squeezing) force between the two feet of a pair nearly free
    alpha: float = 0.05
    beta: float = 0.1
    friction: float = 0.6  # mu of the friction pyramid, every foot
    # Optional joint-torque bound of the stance legs inside the QP, N m (|J^T lam| <= limit per joint).
    # None (the default, as the authors' QP) drops the rows; with them the bound at 0.5 m/s failed.
    torque_limit: float | None = None


@dataclass
class QPResult:
    forces: np.ndarray  # (4, 3) ground reaction force per foot, world frame, N (zero on swing feet)
    ok: bool
    status: str


def skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class ForceQP:
    """The force QP of one controller instance (not shared between runs: it carries lam_prev)."""

    def __init__(self, weights: QPWeights, mass: float, inertia_body: np.ndarray) -> None:
        self.weights = weights
        self.mass = float(mass)
        self.inertia_body = np.asarray(inertia_body, dtype=float).reshape(3, 3)
        self.w1 = np.asarray(weights.wrench, dtype=float)
        self.w2 = np.asarray(weights.force, dtype=float)
        self.previous = np.zeros((4, 3))
        self._previous_set = False  # previous holds a solve's forces (reset() has something to clear)
        # per (stance set, torque rows): stance legs, their index array, regularisation, PIQP solver (its
        # dimensions are fixed by the set)
        self._entries: dict[tuple, tuple] = {}
        self._regularisation = {
            k: weights.alpha * np.tile(self.w2, k) + weights.beta * weights.smoothness for k in range(1, 5)
        }
        self.failures = 0
        self.solves = 0
        self.solve_time = 0.0  # s spent in solve_wrench, for benchmarks

    def reset(self) -> None:
        """No stance feet: the next solve starts from lam_prev = 0."""
        if self._previous_set:
            self.previous[:] = 0.0
            self._previous_set = False

    def _constraints(
        self, legs: list[int], leg_jacobians: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """G, h_l, h_u, x_l, x_u: 4 friction rows per stance foot, then 3 torque rows per stance leg."""
        k = len(legs)
        mu = self.weights.friction
        limit = self.weights.torque_limit if leg_jacobians is not None else None
        rows = 4 * k + (3 * k if limit is not None else 0)
        g = np.zeros((rows, 3 * k))
        for i in range(k):
            c = 3 * i
            g[4 * i + 0, [c, c + 2]] = (1.0, -mu)
            g[4 * i + 1, [c, c + 2]] = (-1.0, -mu)
            g[4 * i + 2, [c + 1, c + 2]] = (1.0, -mu)
            g[4 * i + 3, [c + 1, c + 2]] = (-1.0, -mu)
        h_l = np.full(rows, -np.inf)
        h_u = np.zeros(rows)
        if limit is not None:
            for i, leg in enumerate(legs):
                # stance torque tau = -J^T lam (lam: ground on foot)
                g[4 * k + 3 * i : 4 * k + 3 * i + 3, 3 * i : 3 * i + 3] = -leg_jacobians[leg].T
            h_l[4 * k :] = -limit
            h_u[4 * k :] = limit
        x_l = np.tile([-np.inf, -np.inf, 0.0], k)
        x_u = np.full(3 * k, np.inf)
        return np.asfortranarray(g), h_l, h_u, x_l, x_u

    def desired_wrench(
        self,
        rotation: np.ndarray,
        linear_acceleration: np.ndarray,
        angular_acceleration: np.ndarray,
    ) -> np.ndarray:
        """b_d of paper eq. 4: [m (a - g); R I R^T alpha], world frame (N, N m)."""
        inertia_world = rotation @ self.inertia_body @ rotation.T
        return np.concatenate(
            [self.mass * (linear_acceleration - GRAVITY_VECTOR), inertia_world @ angular_acceleration]
        )

    def solve(
        self,
        stance: tuple[bool, ...],
        foot_from_com: np.ndarray,
        rotation: np.ndarray,
        linear_acceleration: np.ndarray,
        angular_acceleration: np.ndarray,
        wrench_feedforward: np.ndarray | None = None,
        leg_jacobians: np.ndarray | None = None,
    ) -> QPResult:
        """Forces for the desired COM ``linear_acceleration`` (m/s^2) and body ``angular_acceleration``
        (rad/s^2), both world frame.  ``foot_from_com`` (4, 3) world, m; ``rotation`` body to world.
        ``wrench_feedforward`` (6,), N and N m, world frame, is added to the desired wrench b_d.
        ``leg_jacobians`` (4, 3, 3), world-aligned d foot / d leg joints, enable the torque rows."""
        b_d = self.desired_wrench(rotation, linear_acceleration, angular_acceleration)
        if wrench_feedforward is not None:
            b_d = b_d + wrench_feedforward
        return self.solve_wrench(stance, foot_from_com, b_d, leg_jacobians)

    def solve_wrench(
        self,
        stance: tuple[bool, ...],
        foot_from_com: np.ndarray,
        b_d: np.ndarray,
        leg_jacobians: np.ndarray | None = None,
        com: np.ndarray | None = None,
    ) -> QPResult:
        """Forces for the desired wrench ``b_d`` = (force, moment about the COM), world frame.  With
        ``com`` (3,) given, ``foot_from_com`` holds world foot positions and the COM is subtracted here."""
        t0 = time.perf_counter()
        try:
            return self._solve_wrench(stance, foot_from_com, b_d, leg_jacobians, _ORIGIN if com is None else com)
        finally:
            self.solve_time += time.perf_counter() - t0

    def _solve_wrench(
        self,
        stance: tuple[bool, ...],
        feet: np.ndarray,
        b_d: np.ndarray,
        leg_jacobians: np.ndarray | None,
        com: np.ndarray,
    ) -> QPResult:
        forces = np.zeros((4, 3))
        w = self.weights
        torque_rows = leg_jacobians is not None and w.torque_limit is not None
        key = (stance, torque_rows)
        entry = self._entries.get(key)
        if entry is None:
            legs = [i for i in range(4) if stance[i]]
            if not legs:
                self.reset()
                return QPResult(forces, True, "no stance feet")
            entry = self._entries[key] = (legs, np.array(legs, dtype=np.int64), self._regularisation[len(legs)], None)
        legs, leg_index, regularisation, solver = entry
        hessian, gradient = qp_cost(
            feet, com, leg_index, self.w1, regularisation, b_d, self.previous, w.beta * w.smoothness
        )
        if solver is None:
            solver = piqp.DenseSolver()
            solver.settings.verbose = False
            g, h_l, h_u, x_l, x_u = self._constraints(legs, leg_jacobians if torque_rows else None)
            solver.setup(hessian, gradient, None, None, g, h_l, h_u, x_l, x_u)
            self._entries[key] = (legs, leg_index, regularisation, solver)
        elif torque_rows:
            solver.update(P=hessian, c=gradient, G=self._constraints(legs, leg_jacobians)[0])
        else:
            solver.update(P=hessian, c=gradient)
        status = solver.solve()
        self.solves += 1
        if status != piqp.PIQP_SOLVED or not qp_unpack(solver.result.x, leg_index, forces, self.previous):
            self.failures += 1
            self.previous[:] = 0.0
            self._previous_set = False
            return QPResult(np.zeros((4, 3)), False, str(status))
        self._previous_set = True
        return QPResult(forces, True, "solved")
