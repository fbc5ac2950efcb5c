"""Single-rigid-body ground-reaction-force QP (paper eq. 4), solved with PIQP.

    minimise  1/2 lam^T (A^T W1 A + alpha W2 + beta W3) lam + (-b_d^T W1 A - beta lam_prev^T W3) lam
    subject to the friction pyramid |lam_x| <= mu lam_z, |lam_y| <= mu lam_z, lam_z >= 0 on stance feet,
               and (not in the paper: see ``QPWeights.torque_limit``) |J_i^T lam_i| <= tau_max per joint.

lam stacks the ground reaction forces (ground on foot, world frame, N) of the stance feet only: swing
feet are eliminated from the problem rather than pinned to zero by equality rows.  A (6 x 3k) maps the
forces to the wrench about the COM, [I; [r_i]x], with r_i the foot position relative to the COM (world,
m); b_d = [m (a_des - g); R I_b R^T alpha_des] is the desired wrench.  lam_prev is the previous solve's
force of each foot (zero for a foot that was swinging).  Weights are the authors' (docs/sources.md,
"Force distribution (QP)"): W1 = diag(20, 20, 50, 450, 450, 450), W2 = diag(10, 10, 4) per foot, W3 = 3 I, alpha 0.001,
beta 0.1; mu = 0.6 on every foot (the paper).

One PIQP solver is kept per stance set (its dimensions are fixed), set up on first use and updated
afterwards.  A solve that does not return PIQP_SOLVED, or returns non-finite forces, is reported as
failed (``QPResult.ok`` false) and yields zero forces; the caller counts failures.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numba import njit

from controller.piqp_build import piqp
from robot.schema import Gain, number, section

_ORIGIN = np.zeros(3)
Weight = number(ge=0.0)


@section
class QPWeights:
    """Weights of the force QP (paper eq. 4 names in brackets)."""

    # W1, (Fx, Fy, Fz, Mx, My, Mz): the authors' with Fx, Fy 500 instead of 20 (docs/deviations.md)
    wrench: tuple[Weight, Weight, Weight, Weight, Weight, Weight] = (500.0, 500.0, 50.0, 450.0, 450.0, 450.0)
    force: tuple[Weight, Weight, Weight] = (10.0, 10.0, 4.0)  # W2, per foot (x, y, z)
    smoothness: Weight = 3.0  # W3 = smoothness * I
    # authors' 0.001 left the internal (squeezing) force between the two feet of a pair nearly free
    alpha: number(gt=0.0) = 0.05
    beta: Gain = 0.1
    friction: number(gt=0.0, le=2.0) = 0.6  # mu of the friction pyramid, every foot
    # Optional joint-torque bound of the stance legs inside the QP, N m (|J^T lam| <= limit per joint).
    # None (the default, as the authors' QP) drops the rows; with them the bound at 0.5 m/s failed.
    torque_limit: number(gt=0.0, unit="N m") | None = None
    # the least normal force of a stance foot, N: it keeps pressing until its scheduled lift-off (0: the
    # authors' QP)
    min_normal_force: number(ge=0.0, le=100.0, unit="N") = 0.0


@dataclass
class QPResult:
    forces: np.ndarray  # (4, 3) ground reaction force per foot, world frame, N (zero on swing feet)
    ok: bool
    status: str


@njit(cache=True)
def qp_cost(
    feet: np.ndarray,
    com: np.ndarray,
    legs: np.ndarray,
    w1: np.ndarray,
    regularisation: np.ndarray,
    b_d: np.ndarray,
    previous: np.ndarray,
    smooth: float,
) -> tuple[np.ndarray, np.ndarray]:
    """(Hessian, gradient) of the force QP (module docstring) over the stance feet ``legs``, with foot
    positions ``feet`` (4, 3) taken relative to ``com``: A^T W1 A + diag(regularisation) and
    -A^T W1 b_d - smooth lam_prev.  The Hessian is symmetric, so it is returned as a Fortran-ordered
    array (what PIQP takes without a copy)."""
    k = legs.shape[0]
    n = 3 * k
    a = np.zeros((6, n))
    for j in range(k):
        c = 3 * j
        rx, ry, rz = feet[legs[j], 0] - com[0], feet[legs[j], 1] - com[1], feet[legs[j], 2] - com[2]
        a[0, c] = 1.0
        a[1, c + 1] = 1.0
        a[2, c + 2] = 1.0
        a[3, c + 1] = -rz
        a[3, c + 2] = ry
        a[4, c] = rz
        a[4, c + 2] = -rx
        a[5, c] = -ry
        a[5, c + 1] = rx
    hessian = np.empty((n, n))
    gradient = np.empty(n)
    for r in range(n):
        g = 0.0
        for i in range(6):
            g += a[i, r] * w1[i] * b_d[i]
        gradient[r] = -g - smooth * previous[legs[r // 3], r % 3]
        for c in range(n):
            h = 0.0
            for i in range(6):
                h += a[i, r] * w1[i] * a[i, c]
            hessian[c, r] = h
        hessian[r, r] += regularisation[r]
    return hessian.T, gradient


@njit(cache=True)
def qp_unpack(x: np.ndarray, legs: np.ndarray, forces: np.ndarray, previous: np.ndarray) -> bool:
    """Scatter the QP solution ``x`` (3 per stance foot) into ``forces`` (4, 3) and copy it into
    ``previous`` (the next solve's lam_prev); False (and neither touched) when it is not finite."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    for j in range(legs.shape[0]):
        for a in range(3):
            forces[legs[j], a] = x[3 * j + a]
    previous[:, :] = forces
    return True


@njit(cache=True)
def tick_cost(
    state: np.ndarray,
    tick: np.ndarray,
    legs: np.ndarray,
    w1: np.ndarray,
    regularisation: np.ndarray,
    previous: np.ndarray,
    smooth: float,
) -> tuple[np.ndarray, np.ndarray]:
    """``qp_cost`` for a control tick: the feet and COM of the robot-state record ``state``, the desired
    wrench of the tick record ``tick``."""
    s = state[0]
    return qp_cost(s.foot_position, s.com, legs, w1, regularisation, tick[0].wrench, previous, smooth)


@njit(cache=True)
def tick_unpack(x: np.ndarray, legs: np.ndarray, tick: np.ndarray, previous: np.ndarray) -> bool:
    """``qp_unpack`` into the tick record's ``qp_force`` (its other feet stay as they are: zero)."""
    return qp_unpack(x, legs, tick[0].qp_force, previous)


_NO_JACOBIANS = np.zeros((0, 3, 3))
_NO_RESERVE = np.zeros(0)


@njit(cache=True)
def qp_constraints(
    legs: np.ndarray, mu: float, leg_jacobians: np.ndarray, limit: float, reserve: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """G, h_l, h_u of the stance set ``legs``: 4 friction rows per stance foot (|lam_x|, |lam_y| <= mu lam_z),
    then, with ``leg_jacobians`` (4, 3, 3; empty: none), 3 torque rows per stance leg, |-J^T lam| <= the
    ``limit`` less ``reserve`` ((12,) N m per joint, kept for the joint PD; empty: none), at least a fifth
    of the limit."""
    k = len(legs)
    torque = leg_jacobians.shape[0] > 0
    rows = 4 * k + (3 * k if torque else 0)
    g = np.zeros((rows, 3 * k))
    h_l = np.full(rows, -np.inf)
    h_u = np.zeros(rows)
    for i in range(k):
        c = 3 * i
        g[4 * i + 0, c], g[4 * i + 0, c + 2] = 1.0, -mu
        g[4 * i + 1, c], g[4 * i + 1, c + 2] = -1.0, -mu
        g[4 * i + 2, c + 1], g[4 * i + 2, c + 2] = 1.0, -mu
        g[4 * i + 3, c + 1], g[4 * i + 3, c + 2] = -1.0, -mu
    if torque:
        for i in range(k):
            leg = legs[i]
            for j in range(3):
                r = 4 * k + 3 * i + j
                for a in range(3):
                    # stance torque tau = -J^T lam (lam: ground on foot)
                    g[r, 3 * i + a] = -leg_jacobians[leg, a, j]
                bound = limit
                if reserve.shape[0] > 0:
                    bound = max(limit - reserve[3 * leg + j], 0.2 * limit)
                h_l[r], h_u[r] = -bound, bound
    return g, h_l, h_u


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
        # per (stance set, torque rows): the stance legs' index array, regularisation, PIQP solver (its
        # dimensions are fixed by the set), torque rows
        self._entries: dict[tuple, list] = {}
        self.status = None  # of the last solve
        self._regularisation = {
            k: weights.alpha * np.tile(self.w2, k) + weights.beta * weights.smoothness for k in range(1, 5)
        }
        self.failures = 0
        self.solves = 0
        self.solve_time = 0.0  # s spent solving, for benchmarks
        self._bounds: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # stance feet -> (x_l, x_u)

    def restart_solvers(self) -> None:
        """Drop the PIQP solvers: each stance set's next solve sets its solver up afresh (PIQP's state
        after updates is not that of a fresh setup, and cannot be copied)."""
        for entry in self._entries.values():
            entry[2] = None

    def __getstate__(self) -> dict:
        """Picklable (a warm start): without the solvers, which the next solve sets up afresh."""
        state = self.__dict__.copy()
        state["_entries"] = {key: [*entry[:2], None, *entry[3:]] for key, entry in self._entries.items()}
        return state

    def reset(self) -> None:
        """No stance feet: the next solve starts from lam_prev = 0."""
        if self._previous_set:
            self.previous[:] = 0.0
            self._previous_set = False

    def _constraints(
        self, legs: np.ndarray, leg_jacobians: np.ndarray | None, reserve: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """G, h_l, h_u, x_l, x_u (``qp_constraints``)."""
        limit = self.weights.torque_limit if leg_jacobians is not None else None
        g, h_l, h_u = qp_constraints(
            legs,
            self.weights.friction,
            leg_jacobians if limit is not None else _NO_JACOBIANS,
            0.0 if limit is None else float(limit),
            reserve if reserve is not None else _NO_RESERVE,
        )
        k = len(legs)
        bounds = self._bounds.get(k)
        if bounds is None:
            x_l = np.tile([-np.inf, -np.inf, self.weights.min_normal_force], k)
            bounds = self._bounds[k] = (x_l, np.full(3 * k, np.inf))
        return np.asfortranarray(g), h_l, h_u, *bounds

    def _solver(self, mask: int, leg_jacobians: np.ndarray | None):
        """(stance legs as an index array, regularisation, PIQP solver or None before its first solve) of
        the stance set ``mask`` (bit ``leg`` set: in stance); the torque rows need ``leg_jacobians``."""
        torque_rows = leg_jacobians is not None and self.weights.torque_limit is not None
        entry = self._entries.get((mask, torque_rows))
        if entry is None:
            legs = np.array([i for i in range(4) if mask >> i & 1], dtype=np.int64)
            entry = self._entries[(mask, torque_rows)] = [legs, self._regularisation[len(legs)], None, torque_rows]
        return entry

    def _run(
        self,
        entry,
        hessian: np.ndarray,
        gradient: np.ndarray,
        leg_jacobians: np.ndarray | None,
        reserve: np.ndarray | None = None,
    ):
        """Set up (first time) or update the stance set's solver and solve; returns the solution or None."""
        legs, _, solver, torque_rows = entry
        if solver is None:
            solver = entry[2] = piqp.DenseSolver()
            solver.settings.verbose = False
            g, h_l, h_u, x_l, x_u = self._constraints(legs, leg_jacobians if torque_rows else None, reserve)
            solver.setup(hessian, gradient, None, None, g, h_l, h_u, x_l, x_u)
        elif torque_rows:
            g, h_l, h_u, _, _ = self._constraints(legs, leg_jacobians, reserve)
            solver.update(P=hessian, c=gradient, G=g, h_l=h_l, h_u=h_u)
        else:
            solver.update(P=hessian, c=gradient)
        status = solver.solve()
        self.solves += 1
        self.status = status
        return solver.result.x if status == piqp.PIQP_SOLVED else None

    def _failed(self) -> None:
        self.failures += 1
        self.previous[:] = 0.0
        self._previous_set = False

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
            forces = np.zeros((4, 3))
            mask = sum(1 << i for i in range(4) if stance[i])
            if not mask:
                self.reset()
                return QPResult(forces, True, "no stance feet")
            entry = self._solver(mask, leg_jacobians)
            w = self.weights
            com = _ORIGIN if com is None else com
            hessian, gradient = qp_cost(
                foot_from_com, com, entry[0], self.w1, entry[1], b_d, self.previous, w.beta * w.smoothness
            )
            x = self._run(entry, hessian, gradient, leg_jacobians)
            if x is None or not qp_unpack(x, entry[0], forces, self.previous):
                self._failed()
                return QPResult(np.zeros((4, 3)), False, str(self.status))
            self._previous_set = True
            return QPResult(forces, True, "solved")
        finally:
            self.solve_time += time.perf_counter() - t0

    def solve_tick(
        self,
        mask: int,
        state: np.ndarray,
        tick: np.ndarray,
        leg_jacobians: np.ndarray | None,
        reserve: np.ndarray | None = None,
    ) -> bool:
        """The control tick's forces: for the stance set ``mask`` (nonzero) and the desired wrench in the
        tick record ``tick``, into its ``qp_force`` (zero on the other feet, as the tick starts); the feet
        and COM from the robot-state record ``state``; ``reserve``: the torque per joint the torque rows
        leave to the joint PD (N m).  Returns whether the solve succeeded."""
        t0 = time.perf_counter()
        entry = self._solver(mask, leg_jacobians)
        w = self.weights
        hessian, gradient = tick_cost(state, tick, entry[0], self.w1, entry[1], self.previous, w.beta * w.smoothness)
        x = self._run(entry, hessian, gradient, leg_jacobians, reserve)
        ok = x is not None and tick_unpack(x, entry[0], tick, self.previous)
        if ok:
            self._previous_set = True
        else:
            self._failed()
        self.solve_time += time.perf_counter() - t0
        return ok
