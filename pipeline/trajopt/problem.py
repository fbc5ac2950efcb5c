"""One periodic stride of the A1 at a given average speed, cheapest by an energy measure: a direct-
collocation programme solved by IPOPT.

Transcription (frames: world, z up; SI units).  A stride is the gait's phases of constant support
(``schedule.contact_sequence``), phase p with ``nodes`` nodes and a free duration T_p.  At every node:
coordinates q, velocities v = q̇, accelerations a (18 each, ``model``), the 12 motor torques u, and a
ground force f per foot down.  Between nodes, trapezoidal collocation of q̇ = v and v̇ = a; at every node
the equations of motion

    ID(q, v, a) = S (u - friction(v)) + Σ_feet down J_c(q)^T f,

the joint friction being the plant's (viscous b v and Coulomb τ_c, smoothed by v / sqrt(v² + δ²)).
A foot down touches flat ground (its sphere's centre r above it) and rolls without slipping (its contact
point's horizontal velocity J_c v is zero); its force lies in the friction cone |f_xy| <= μ f_z.  A foot in
the air stays above the ground and clears ``clearance`` at the middle node of its swing (or over the
middle ``clearance_share`` of its nodes; or, with ``swing_profile``, clearance (1 - cos 2 pi x) / 2 at
every node, x the node's time fraction of the swing).  Every landing is a perfectly plastic impact:
M(q) (v⁺ - v⁻) = Σ J_c^T Λ over the feet down after it, all of whose contact points stop (J_c v⁺ = 0),
Λ in the friction cone.  The stride closes on itself shifted by the distance travelled, v̄ Σ T_p, with
the trunk's lateral position and yaw returning; it starts heading the way it travels (the trunk's yaw
zero at the first node).

Optional terms of another model's choices (the anchor's, ``library.chains``): a stance foot's calf joint
within a range, a landing foot's velocity before touchdown within bounds, and a planar stride (trunk's
lateral position, yaw, roll and hip abduction held at zero).

Limits: the joints' range (robot/a1.urdf), |u| <= 33.5 N m, |q̇| <= 21 rad/s, and on the A1's actuator
the motor's voltage limit where the torque drives the joint (linear in (u, q̇), ``robot.actuator``).
Objective: the energy per stride over m g v̄ Σ T_p (``energy``), trapezoidal in time.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from controller.gait import Gait
from pipeline.trajopt import energy
from pipeline.trajopt.model import NQ, SymbolicA1
from pipeline.trajopt.schedule import Phase, contact_sequence, touchdowns
from robot.actuator import ActuatorSettings
from robot.constants import (
    FOOT_RADIUS,
    GRAVITY,
    JOINT_LOWER,
    JOINT_UPPER,
    STAND_POSE,
    TORQUE_LIMIT,
    VELOCITY_LIMIT,
)
from robot.model import stand_trunk_height


@dataclass(frozen=True)
class StrideProblem:
    """What one solve is: the gait's contact sequence, the average speed and the model's choices."""

    gait: Gait
    speed: float  # m/s, the stride's average forward speed
    measure: str = "cot"  # "cot" (eq. 3), "cot_electrical" (the battery's, ``energy``)
    actuator: ActuatorSettings = field(default_factory=ActuatorSettings)
    friction: float = 0.6  # the ground's Coulomb friction coefficient
    nodes: int = 8  # per phase
    smoothing: float = 1.0  # W: the |P| and max(P, 0) smoothing of the objective (``energy``)
    friction_smoothing: float = 0.1  # rad/s: the Coulomb friction's sign smoothing
    clearance: float = 0.03  # m: the lowest point of each swing's middle node above the ground
    phase_min: float = 0.02  # s: every phase's shortest duration
    phase_max: float = 0.6  # s
    flight_min: float = 0.0  # s: a flight's (a phase with no foot down) shortest duration, if longer
    # s: the longest interval between nodes.  Collocation imposes the dynamics at the nodes only; with
    # wide intervals a stride can cheat between them (Pinocchio's integration, ``check``, then departs)
    max_step: float = 0.02
    stride_guess: float = 0.3  # s: the first guess's stride, split as the nominal gait splits it
    pitch_limit: float = 0.6  # rad: |yaw|, |pitch|, |roll| of the trunk at most
    trunk_min: float = 0.08  # m: the trunk origin's lowest height above the ground at every node
    # m: every collision geometry but the feet at least this far above the ground at every node
    # (``SymbolicA1.body_lowest``); None: only the feet kept off the ground
    body_clearance: float | None = None
    # the share of each swing's nodes, centred on its middle one, that clear ``clearance`` (0: the middle alone)
    clearance_share: float = 0.0
    # rad: the calf joint of every foot down held within (lower, upper); None: the joint's range alone
    stance_calf: tuple[float, float] | None = None
    # m/s: a landing foot's sphere centre at the node before its touchdown moves at most [0] horizontally
    # and between [1] and [2] vertically (world frame); None: no bound beyond the plastic impact
    landing_velocity: tuple[float, float, float] | None = None
    # the trunk's lateral position, yaw and roll and the four hip abduction joints held at zero
    planar: bool = False
    # every node of a swing clears ``clearance`` (1 - cos 2 pi x) / 2 at the swing's time fraction x: the
    # step of the gait map's swing law (``controller.swing``) as a floor, in place of the middle nodes alone
    swing_profile: bool = False

    @property
    def phases(self) -> tuple[Phase, ...]:
        return contact_sequence(self.gait)

    def duration_bounds(self) -> tuple[np.ndarray, float]:
        """Each phase's shortest duration (s: ``phase_min``, for a flight at least ``flight_min``) and every
        phase's longest (``phase_max``, and at most ``max_step`` per node interval)."""
        lower = np.array([max(self.phase_min, self.flight_min) if not any(ph.support) else self.phase_min
                          for ph in self.phases])  # fmt: skip
        return lower, min(self.phase_max, self.max_step * (self.nodes - 1))


def swing_phases(phases) -> list[list[int]]:
    """Per leg, the phases of its swing in time order, from its lift-off (across the stride's end where the
    swing spans it); empty for a leg that never lifts or never lands."""
    count, out = len(phases), []
    for leg in range(4):
        if all(ph.support[leg] for ph in phases) or not any(ph.support[leg] for ph in phases):
            out.append([])
            continue
        k = next(k for k in range(count) if not phases[k].support[leg] and phases[k - 1].support[leg])
        swing = []
        while not phases[k % count].support[leg]:
            swing.append(k % count)
            k += 1
        out.append(swing)
    return out


def clearing_nodes(nodes: list, share: float) -> list:
    """Of a swing's nodes in time order, those that must clear the ground: ``share`` of them (at least
    one), centred on the middle one."""
    count = max(1, round(share * len(nodes)))
    start = max(0, len(nodes) // 2 - count // 2)
    return nodes[start : start + count]


@dataclass
class Stride:
    """A solved stride: per node (in time order, phase by phase) the time, q, v, a, u (project's joint
    order) and the ground forces (3, 4) per node (zero where a foot is up), the impulses at each phase's
    start, and IPOPT's verdict."""

    problem: StrideProblem
    durations: np.ndarray  # s per phase
    phase_of_node: np.ndarray
    t: np.ndarray
    q: np.ndarray  # (n, 18), Pinocchio's coordinate order
    v: np.ndarray
    a: np.ndarray
    u: np.ndarray  # (n, 12), motor torques, project's joint order (FR, FL, RR, RL)
    f: np.ndarray  # (n, 4, 3), N, world frame, project's leg order
    impulses: np.ndarray  # (phases, 4, 3), N s at each phase's start
    status: str
    success: bool
    iterations: int
    solve_time: float  # s of wall clock
    objective: float

    @property
    def stride_duration(self) -> float:
        return float(self.durations.sum())


class Transcription:
    """The programme of one ``StrideProblem`` (built once, solvable from any first guess)."""

    def __init__(self, problem: StrideProblem, model: SymbolicA1 | None = None):
        self.problem = p = problem  # the problem of the speed last set (``at_speed``)
        self.model = model or SymbolicA1(armature=p.actuator.armature)
        self.model.check_mass()
        self.phases = p.phases
        self.opti = ca.Opti()
        self._build()

    # -- the programme ------------------------------------------------------------------------------
    def _build(self) -> None:
        p, m, opti = self.problem, self.model, self.opti
        ID, JC, FC = m.inverse_dynamics, m.contact_jacobians, m.foot_centres
        joints = m.joints  # project's joint j -> index in v
        select = np.zeros((NQ, 12))
        select[joints, np.arange(12)] = 1.0
        S = ca.DM(select)
        weight = m.mass * GRAVITY
        n = p.nodes
        act = p.actuator
        self.speed = opti.parameter()  # m/s: one programme serves every speed (``solve(speed=...)``)
        opti.set_value(self.speed, p.speed)
        self.smoothing = opti.parameter()  # W, the objective's (``set_smoothing``)
        opti.set_value(self.smoothing, p.smoothing)
        self.T = opti.variable(len(self.phases))
        lower, upper = p.duration_bounds()
        opti.subject_to(opti.bounded(ca.DM(lower), self.T, upper))
        self.Q, self.V, self.A, self.U, self.F, self.L = [], [], [], [], [], []
        lower = np.full(NQ, -np.inf)
        upper = np.full(NQ, np.inf)
        lower[joints], upper[joints] = JOINT_LOWER, JOINT_UPPER
        lower[2], upper[2] = p.trunk_min, 0.6  # trunk origin's height, m
        lower[3:6], upper[3:6] = -p.pitch_limit, p.pitch_limit  # yaw, pitch, roll, rad
        # a planar stride: y, yaw, roll and hip abduction do not move (their accelerations zero throughout, their
        # rates zero after each landing, their values zero at the start; collocation carries the rest)
        held = [1, 3, 5, *(joints[3 * leg] for leg in range(4))] if p.planar else []
        # the optional terms' rows by name: (expr, lo, hi)
        self.extra: dict[str, list] = {
            k: [] for k in ("stance_calf", "landing_velocity", "planar", "swing_profile", "body_clearance", "heading")
        }
        energy_terms = []
        for k, phase in enumerate(self.phases):
            Q, V, A = opti.variable(NQ, n), opti.variable(NQ, n), opti.variable(NQ, n)
            U = opti.variable(12, n)
            down = [leg for leg in range(4) if phase.support[leg]]
            landing = touchdowns(self.phases, k)
            F = opti.variable(3 * len(down), n) if down else None  # in units of the robot's weight
            self.Q.append(Q)
            self.V.append(V)
            self.A.append(A)
            self.U.append(U)
            self.F.append(F)
            h = self.T[k] / (n - 1)
            opti.subject_to(Q[:, 1:] - Q[:, :-1] == h / 2 * (V[:, 1:] + V[:, :-1]))
            opti.subject_to(V[:, 1:] - V[:, :-1] == h / 2 * (A[:, 1:] + A[:, :-1]))
            for i in range(n):
                q, v, a, u = Q[:, i], V[:, i], A[:, i], U[:, i]
                qd = v[joints]
                tau = (
                    u - act.viscous_damping * qd - act.coulomb_friction * qd / ca.sqrt(qd**2 + p.friction_smoothing**2)
                )
                rhs = S @ tau
                jc = JC(q)
                centres = FC(q)
                for slot, leg in enumerate(down):
                    f = weight * F[3 * slot : 3 * slot + 3, i]
                    rhs += jc[3 * leg : 3 * leg + 3, :].T @ f
                    self._cone(F[3 * slot : 3 * slot + 3, i])
                    # a phase's first node is the last one's before it: a foot down there already
                    # touches and rolls, and a landing foot's impact stops it (``_boundaries``)
                    if i > 0 or leg in landing:
                        opti.subject_to(centres[2, leg] == FOOT_RADIUS)
                    if i > 0:
                        opti.subject_to(jc[3 * leg : 3 * leg + 2, :] @ v == 0)
                    if p.stance_calf is not None:
                        self._extra("stance_calf", q[joints[3 * leg + 2]], *p.stance_calf)
                for leg in range(4):
                    if not phase.support[leg]:
                        opti.subject_to(centres[2, leg] >= FOOT_RADIUS)
                opti.subject_to(ID(q, v, a) == rhs)
                if held:
                    self._extra("planar", a[held], 0.0, 0.0)
                    if i == 0 and landing:
                        self._extra("planar", v[held], 0.0, 0.0)
                opti.subject_to(opti.bounded(lower, q, upper))
                if p.body_clearance is not None:
                    self._extra("body_clearance", self.model.body_lowest(q), p.body_clearance, np.inf)
                opti.subject_to(opti.bounded(-VELOCITY_LIMIT, qd, VELOCITY_LIMIT))
                opti.subject_to(opti.bounded(-TORQUE_LIMIT, u, TORQUE_LIMIT))
                if act.voltage_limit:
                    k_t, volts, ohm = act.joint_torque_constant, act.bus_voltage, act.winding_resistance
                    opti.subject_to(u <= (k_t * volts - k_t**2 * qd) / ohm)
                    opti.subject_to(u >= -(k_t * volts + k_t**2 * qd) / ohm)
                energy_terms.append((k, i, u, qd))
        self._swing_clearance()
        self._boundaries(ID, JC, weight)
        # the stride closes: the first node at x = 0, y = 0; the last one v̄ Σ T further
        q0 = self.Q[0][:, 0]
        opti.subject_to(q0[0:2] == 0)
        if held:
            self._extra("planar", q0[held[1:]], 0.0, 0.0)  # y is held by the line above
        else:
            # the heading: without it the yaw is a free constant, and a stride may crab at any angle to its
            # travel at nearly the same cost (the bound at 0.5 m/s did, at -8 to 17 degrees)
            self._extra("heading", q0[3], 0.0, 0.0)
        self.distance = self.speed * ca.sum1(self.T)
        # the objective: energy over m g d, trapezoidal in time
        total = 0
        for k, i, u, qd in energy_terms:
            w = 0.5 if i in (0, n - 1) else 1.0
            total += w * self.T[k] / (n - 1) * energy.smooth_power(p.measure, u, qd, act, self.smoothing)
        self.cost = total / (weight * self.distance)
        opti.minimize(self.cost)

    def _cone(self, f) -> None:
        mu = self.problem.friction
        self.opti.subject_to(f[2] >= 0)
        self.opti.subject_to(mu**2 * f[2] ** 2 - f[0] ** 2 - f[1] ** 2 >= 0)

    def _swing_clearance(self) -> None:
        """Each foot's swing (its nodes in the air, over phases and across the stride's end) clears
        ``clearance`` at its middle node (or nodes, ``clearance_share``), or with ``swing_profile`` the
        step profile at every node (``StrideProblem``)."""
        p, n = self.problem, self.problem.nodes
        for leg, swing in enumerate(swing_phases(self.phases)):
            nodes = [(k, i) for k in swing for i in range(n)]
            if not p.swing_profile:
                for k, i in clearing_nodes(nodes, p.clearance_share):
                    self.opti.subject_to(self.model.foot_centres(self.Q[k][:, i])[2, leg] >= FOOT_RADIUS + p.clearance)
                continue
            # (a phase's first node is the one before's last: each instant once; the lift-off and touchdown
            # nodes, where the profile is zero, are held above the ground already)
            total = ca.sum1(ca.vertcat(*(self.T[k] for k in swing)))
            elapsed = 0
            for j, k in enumerate(swing):
                last = n - 1 if j == len(swing) - 1 else n
                for i in range(1, last):
                    x = (elapsed + i / (n - 1) * self.T[k]) / total
                    height = self.model.foot_centres(self.Q[k][:, i])[2, leg] - FOOT_RADIUS
                    self._extra("swing_profile", height - p.clearance * (1 - ca.cos(2 * np.pi * x)) / 2, 0.0, np.inf)
                elapsed = elapsed + self.T[k]

    def _extra(self, name: str, expr, lower: float, upper: float) -> None:
        """A bounded constraint kept by name, so that a test can evaluate what was imposed."""
        self.opti.subject_to(expr >= lower if upper == np.inf else self.opti.bounded(lower, expr, upper))
        self.extra[name].append((expr, lower, upper))

    def _boundaries(self, ID, JC, weight) -> None:
        """Continuity between phases, plastic impacts at landings, and the stride's closure."""
        opti = self.opti
        count = len(self.phases)
        shift = ca.vertcat(self.speed * ca.sum1(self.T), ca.DM.zeros(NQ - 1))
        for k in range(count):
            before, after = (k - 1) % count, k
            q_minus = self.Q[before][:, -1]
            v_minus = self.V[before][:, -1]
            if k == 0:  # the last phase ends where the next stride's first begins
                opti.subject_to(q_minus == self.Q[0][:, 0] + shift)
            else:
                opti.subject_to(q_minus == self.Q[after][:, 0])
            q, v_plus = self.Q[after][:, 0], self.V[after][:, 0]
            landing = touchdowns(self.phases, k)
            if not landing:
                opti.subject_to(v_minus == v_plus)
                self.L.append(None)
                continue
            down = [leg for leg in range(4) if self.phases[k].support[leg]]
            lam = opti.variable(3 * len(down))  # impulses, in units of the weight times 1 s
            self.L.append(lam)
            jc = JC(q)
            if self.problem.landing_velocity is not None:
                horizontal, low, high = self.problem.landing_velocity
                centres = self.model.centre_jacobians(q)
                for leg in landing:
                    velocity = centres[3 * leg : 3 * leg + 3, :] @ v_minus
                    self._extra("landing_velocity", velocity[0], -horizontal, horizontal)
                    self._extra("landing_velocity", velocity[1], -horizontal, horizontal)
                    self._extra("landing_velocity", velocity[2], low, high)
            dv = v_plus - v_minus
            momentum = ID(q, ca.DM.zeros(NQ), dv) - ID(q, ca.DM.zeros(NQ), ca.DM.zeros(NQ))
            rhs = 0
            for slot, leg in enumerate(down):
                rhs += jc[3 * leg : 3 * leg + 3, :].T @ (weight * lam[3 * slot : 3 * slot + 3])
                self._cone(lam[3 * slot : 3 * slot + 3])
                opti.subject_to(jc[3 * leg : 3 * leg + 3, :] @ v_plus == 0)
            opti.subject_to(momentum == rhs)

    def at_speed(self, speed: float) -> None:
        """Make the programme the same stride at another average speed, m/s."""
        self.problem = replace(self.problem, speed=float(speed))
        self.opti.set_value(self.speed, self.problem.speed)

    def set_smoothing(self, smoothing: float) -> None:
        """Optimise with another smoothing of the objective, W."""
        self.problem = replace(self.problem, smoothing=float(smoothing))
        self.opti.set_value(self.smoothing, self.problem.smoothing)

    # -- first guess ----------------------------------------------------------------------------------
    def guess(self) -> None:
        """A trunk moving level at the average speed over the nominal stand, each phase's duration its
        share of ``stride_guess``, each foot down carrying its share of the weight."""
        p, m, opti = self.problem, self.model, self.opti
        n = p.nodes
        durations = np.array([ph.fraction for ph in self.phases]) * p.stride_guess
        lower, upper = p.duration_bounds()
        durations = np.clip(durations, lower, upper)
        opti.set_initial(self.T, durations)
        t0 = 0.0
        pose = np.zeros(NQ)
        pose[m.joints] = STAND_POSE
        pose[2] = stand_trunk_height()
        for k, phase in enumerate(self.phases):
            times = t0 + np.linspace(0.0, durations[k], n)
            q = np.tile(pose, (n, 1))
            q[:, 0] = p.speed * times
            v = np.zeros((n, NQ))
            v[:, 0] = p.speed
            opti.set_initial(self.Q[k], q.T)
            opti.set_initial(self.V[k], v.T)
            opti.set_initial(self.A[k], 0.0)
            opti.set_initial(self.U[k], 0.0)
            down = sum(phase.support)
            if self.F[k] is not None:
                fz = np.tile([0.0, 0.0, 1.0 / down], down)
                opti.set_initial(self.F[k], np.tile(fz, (n, 1)).T)
            t0 += durations[k]

    def warm(self, stride: Stride) -> None:
        """Start from a solved stride of the same contact sequence (another speed, measure or model)."""
        if len(stride.durations) != len(self.phases):
            raise ValueError("a warm start needs a stride of the same contact sequence")
        opti, n = self.opti, self.problem.nodes
        scale = self.problem.speed / stride.problem.speed if stride.problem.speed > 0 else 1.0
        opti.set_initial(self.T, stride.durations)
        for k in range(len(self.phases)):
            rows = slice(k * n, (k + 1) * n)
            q = stride.q[rows].copy()
            q[:, 0] *= scale
            v = stride.v[rows].copy()
            v[:, 0] *= scale
            opti.set_initial(self.Q[k], q.T)
            opti.set_initial(self.V[k], v.T)
            opti.set_initial(self.A[k], stride.a[rows].T)
            u = np.zeros((n, 12))
            u[:] = stride.u[rows]
            opti.set_initial(self.U[k], u.T)
            if self.F[k] is not None:
                down = [leg for leg in range(4) if self.phases[k].support[leg]]
                weight = self.model.mass * GRAVITY
                opti.set_initial(self.F[k], (stride.f[rows][:, down, :].reshape(n, -1) / weight).T)
        for k, lam in enumerate(self.L):
            if lam is not None:
                down = [leg for leg in range(4) if self.phases[k].support[leg]]
                weight = self.model.mass * GRAVITY
                opti.set_initial(lam, stride.impulses[k][down].ravel() / weight)

    # -- solve ----------------------------------------------------------------------------------------
    def solve(self, max_iter: int = 3000, print_level: int = 0, tol: float = 1e-6) -> Stride:
        opts = {"expand": True, "print_time": False}
        ipopt = {
            "max_iter": max_iter,
            "print_level": print_level,
            "tol": tol,
            "acceptable_tol": 1e-4,
            "acceptable_iter": 10,
            "linear_solver": "mumps",
            "mu_strategy": "adaptive",
            "sb": "yes",
        }
        self.opti.solver("ipopt", opts, ipopt)
        start = time.perf_counter()
        try:
            sol = self.opti.solve()
            value, stats = sol.value, sol.stats()
        except RuntimeError:
            value, stats = self.opti.debug.value, self.opti.stats()
        elapsed = time.perf_counter() - start
        return self._stride(value, stats, elapsed)

    def _stride(self, value, stats, elapsed) -> Stride:
        p, m, n = self.problem, self.model, self.problem.nodes
        weight = m.mass * GRAVITY
        durations = np.atleast_1d(np.asarray(value(self.T), dtype=float))
        ts, qs, vs, as_, us, fs, phase_of = [], [], [], [], [], [], []
        t0 = 0.0
        for k, phase in enumerate(self.phases):
            ts.append(t0 + np.linspace(0.0, durations[k], n))
            t0 += durations[k]
            qs.append(np.asarray(value(self.Q[k])).T)
            vs.append(np.asarray(value(self.V[k])).T)
            as_.append(np.asarray(value(self.A[k])).T)
            us.append(np.asarray(value(self.U[k])).T)
            f = np.zeros((n, 4, 3))
            if self.F[k] is not None:
                down = [leg for leg in range(4) if phase.support[leg]]
                f[:, down, :] = np.asarray(value(self.F[k])).T.reshape(n, len(down), 3) * weight
            fs.append(f)
            phase_of.append(np.full(n, k))
        impulses = np.zeros((len(self.phases), 4, 3))
        for k, lam in enumerate(self.L):
            if lam is not None:
                down = [leg for leg in range(4) if self.phases[k].support[leg]]
                impulses[k, down] = np.asarray(value(lam)).reshape(len(down), 3) * weight
        status = str(stats.get("return_status", "unknown"))
        return Stride(
            problem=p,
            durations=durations,
            phase_of_node=np.concatenate(phase_of),
            t=np.concatenate(ts),
            q=np.concatenate(qs),
            v=np.concatenate(vs),
            a=np.concatenate(as_),
            u=np.concatenate(us),
            f=np.concatenate(fs),
            impulses=impulses,
            status=status,
            success=bool(stats.get("success", False)),
            iterations=int(stats.get("iter_count", -1)),
            solve_time=elapsed,
            objective=float(value(self.cost)),
        )
