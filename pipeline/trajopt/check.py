"""A solved stride checked independently of the programme that produced it.

* ``integrate``: each phase re-simulated from its first node with Pinocchio's own algorithms (not the
  CasADi model), driven by the solved motor torques alone, interpolated linearly between nodes (RK4,
  ``substeps`` per interval).  In the air: ABA.  On the ground: the contact dynamics of the feet down,
  [M  -J_cᵀ; J_c  0] [a; f] = [τ - h; -J̇_c v - drift correction], with Pinocchio's mass matrix (CRBA),
  bias forces (RNEA) and frame Jacobians and accelerations: the ground's forces follow from the torques,
  as on the robot.  The deviation from the solved nodes (and of those forces from the solved ones) is what
  the transcription got wrong;
* ``impacts``: each landing's momentum balance with Pinocchio's mass matrix;
* ``contacts``: every ground force and impulse inside the friction cone and pushing;
* ``closure``: the stride's end is its start shifted by the distance travelled;
* ``terms``: the problem's terms beyond the dynamics (a stance foot's calf range, a landing foot's velocity,
  a planar stride or else the heading, the swing's step profile, the trunk's floor) measured on the nodes
  with Pinocchio's kinematics, and the bodies' clearance of the ground with coal's (hpp-fcl's successor)
  distances;
* ``exact_cot``: the stride's exact COT (no smoothing) under every measure.
Frames: world, z up; SI units.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from pipeline.trajopt import energy
from pipeline.trajopt.model import NQ, body_objects, collision_model, pinocchio_model
from pipeline.trajopt.problem import Stride, swing_phases
from pipeline.trajopt.schedule import touchdowns
from robot.constants import FOOT_NAMES, FOOT_RADIUS, GRAVITY


def _joint_torques(stride: Stride, u: np.ndarray, qd: np.ndarray) -> np.ndarray:
    p = stride.problem
    act = p.actuator
    return u - act.viscous_damping * qd - act.coulomb_friction * qd / np.sqrt(qd**2 + p.friction_smoothing**2)


class PinocchioPlant:
    """The stride's dynamics from Pinocchio alone: v̇ = ABA(q, v, S (u - friction) + Σ J_c^T f)."""

    def __init__(self, armature: float, joints: np.ndarray):
        self.model = pinocchio_model(armature)
        self.data = self.model.createData()
        self.joints = joints
        self.frames = [self.model.getFrameId(n) for n in FOOT_NAMES]

    def contact_jacobians(self, q: np.ndarray) -> list[np.ndarray]:
        """Per foot (3, 18): the velocity of the calf's point r below the sphere's centre."""
        m, d = self.model, self.data
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        out = []
        for fid in self.frames:
            jac = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
            lever = np.array([0.0, 0.0, -FOOT_RADIUS])
            out.append(jac[:3] - pin.skew(lever) @ jac[3:])
        return out

    def generalised(self, q: np.ndarray, tau_joints: np.ndarray, forces: np.ndarray) -> np.ndarray:
        tau = np.zeros(NQ)
        tau[self.joints] = tau_joints
        for jac, f in zip(self.contact_jacobians(q), forces, strict=True):
            tau += jac.T @ f
        return tau

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return pin.aba(self.model, self.data, q, v, tau)

    def contact_dynamics(
        self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, down: list[int], stiffness: float = 100.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """(a, forces (len(down), 3) N) with the feet ``down`` held on the ground: their contact points roll
        without slipping at height 0.  ``stiffness`` (1/s) corrects the integration's drift off that."""
        m, d = self.model, self.data
        nv = m.nv
        mass = pin.crba(m, d, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        bias = pin.nle(m, d, q, v)
        pin.forwardKinematics(m, d, q, v, np.zeros(nv))
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        lever = np.array([0.0, 0.0, -FOOT_RADIUS])
        rows, rhs = [], []
        for leg in down:
            fid = self.frames[leg]
            jac = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
            jc = jac[:3] - pin.skew(lever) @ jac[3:]
            acc = pin.getFrameClassicalAcceleration(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
            drift = acc.linear - pin.skew(lever) @ acc.angular  # J̇_c v: the offset is fixed in the world
            height = d.oMf[fid].translation[2] - FOOT_RADIUS
            wanted = -2.0 * stiffness * (jc @ v) - np.array([0.0, 0.0, stiffness**2 * height])
            rows.append(jc)
            rhs.append(wanted - drift)
        jac = np.vstack(rows)
        k = len(rhs) * 3
        kkt = np.block([[mass, -jac.T], [jac, np.zeros((k, k))]])
        sol = np.linalg.solve(kkt, np.concatenate([tau - bias, np.concatenate(rhs)]))
        return sol[:nv], sol[nv:].reshape(-1, 3)

    def foot_heights(self, q: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.array([self.data.oMf[f].translation[2] for f in self.frames])


@dataclass(frozen=True)
class Integration:
    """The worst deviation of Pinocchio's integration from the solved nodes, over all phases."""

    position: float  # m, trunk position
    angle: float  # rad, trunk angles and joints
    velocity: float  # m/s or rad/s, any coordinate
    foot_height: float  # m, the worst height of a foot down above or below the ground
    force: float = 0.0  # N, the worst difference of a ground force from the solved one


def integrate(stride: Stride, substeps: int = 20) -> Integration:
    """Re-simulate each phase from its first node (see the module's docstring)."""
    p = stride.problem
    plant = PinocchioPlant(p.actuator.armature, _joints(stride))
    n = p.nodes
    worst = np.zeros(5)
    for k in range(len(stride.durations)):
        rows = np.arange(k * n, (k + 1) * n)
        down = [leg for leg in range(4) if p.phases[k].support[leg]]
        q, v = stride.q[rows[0]].copy(), stride.v[rows[0]].copy()
        h = stride.durations[k] / (n - 1)

        def rate(q, v, s, a, b, down=down):
            """(q̇, v̇, forces) with the torques interpolated a fraction s from node a to node b."""
            u = (1 - s) * stride.u[a] + s * stride.u[b]
            tau = np.zeros(NQ)
            tau[plant.joints] = _joint_torques(stride, u, v[plant.joints])
            if not down:
                return v, plant.acceleration(q, v, tau), np.zeros((0, 3))
            acc, forces = plant.contact_dynamics(q, v, tau, down)
            return v, acc, forces

        for i in range(n - 1):
            dt = h / substeps
            a, b = rows[i], rows[i + 1]
            for j in range(substeps):
                s0, s1 = j / substeps, (j + 1) / substeps
                k1 = rate(q, v, s0, a, b)
                k2 = rate(q + dt / 2 * k1[0], v + dt / 2 * k1[1], (s0 + s1) / 2, a, b)
                k3 = rate(q + dt / 2 * k2[0], v + dt / 2 * k2[1], (s0 + s1) / 2, a, b)
                k4 = rate(q + dt * k3[0], v + dt * k3[1], s1, a, b)
                q = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
                v = v + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
            target_q, target_v = stride.q[b], stride.v[b]
            heights = plant.foot_heights(q)[down] - FOOT_RADIUS
            force = np.abs(rate(q, v, 1.0, a, b)[2] - stride.f[b][down]).max() if down else 0.0
            worst = np.maximum(
                worst,
                [
                    np.abs(q[:3] - target_q[:3]).max(),
                    np.abs(q[3:] - target_q[3:]).max(),
                    np.abs(v - target_v).max(),
                    np.abs(heights).max() if down else 0.0,
                    force,
                ],
            )
    return Integration(*map(float, worst))


def _joints(stride: Stride) -> np.ndarray:
    from pipeline.trajopt.model import SymbolicA1

    return SymbolicA1().joints


def impacts(stride: Stride) -> float:
    """The largest momentum residual |M (v⁺ - v⁻) - Σ J_c^T Λ| over the stride's landings, N s."""
    p = stride.problem
    plant = PinocchioPlant(p.actuator.armature, _joints(stride))
    n, count = p.nodes, len(stride.durations)
    worst = 0.0
    for k in range(count):
        if not stride.impulses[k].any():
            continue
        before = (k - 1) % count
        v_minus = stride.v[before * n + n - 1]
        q, v_plus = stride.q[k * n], stride.v[k * n]
        mass = pin.crba(plant.model, plant.data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        lhs = mass @ (v_plus - v_minus)
        rhs = sum(jac.T @ lam for jac, lam in zip(plant.contact_jacobians(q), stride.impulses[k], strict=True))
        worst = max(worst, float(np.abs(lhs - rhs).max()))
    return worst


def landing_velocities(stride: Stride) -> np.ndarray:
    """Per landing foot (in phase order, then leg order): its sphere centre's velocity at the node before
    its touchdown, m/s, world frame (Pinocchio's frame velocity of the foot)."""
    p = stride.problem
    plant = PinocchioPlant(p.actuator.armature, _joints(stride))
    m, d = plant.model, plant.data
    n, phases = p.nodes, p.phases
    out = []
    for k in range(len(phases)):
        before = (k - 1) % len(phases)
        q, v = stride.q[before * n + n - 1], stride.v[before * n + n - 1]
        pin.forwardKinematics(m, d, q, v)
        pin.updateFramePlacements(m, d)
        for leg in touchdowns(phases, k):
            out.append(pin.getFrameVelocity(m, d, plant.frames[leg], pin.LOCAL_WORLD_ALIGNED).linear)
    return np.array(out).reshape(-1, 3)


def stance_calves(stride: Stride) -> np.ndarray:
    """The calf joint's angle (rad) of every foot down at every node, in node order, then leg order."""
    p = stride.problem
    calves = _joints(stride)[2::3]
    down = [np.flatnonzero(p.phases[k].support) for k in stride.phase_of_node]
    return np.concatenate([stride.q[i, calves[legs]] for i, legs in enumerate(down)])


def swing_clearances(stride: Stride) -> np.ndarray:
    """Per swing node (leg by leg, each swing in time order, lift-off and touchdown nodes included): the
    lowest point of its foot above the ground (Pinocchio's frame placements) less the step profile
    ``clearance`` (1 - cos 2 pi x) / 2 at the node's time fraction x of the swing (from the nodes' times), m."""
    p = stride.problem
    plant = PinocchioPlant(p.actuator.armature, _joints(stride))
    m, d = plant.model, plant.data
    n, T = p.nodes, stride.stride_duration
    starts = np.r_[0.0, np.cumsum(stride.durations)[:-1]]
    out = []
    for leg, swing in enumerate(swing_phases(p.phases)):
        if not swing:
            continue
        begin = starts[swing[0]]
        # a swing across the stride's end: its phases after the wrap lie a stride on
        times = [stride.t[k * n : (k + 1) * n] + (T if k < swing[0] else 0.0) for k in swing]
        length = sum(stride.durations[k] for k in swing)
        for k, t in zip(swing, times, strict=True):
            for i in range(n):
                pin.framesForwardKinematics(m, d, stride.q[k * n + i])
                height = d.oMf[plant.frames[leg]].translation[2] - FOOT_RADIUS
                x = (t[i] - begin) / length
                out.append(height - p.clearance * (1.0 - np.cos(2.0 * np.pi * x)) / 2.0)
    return np.array(out)


def body_clearances(stride: Stride) -> np.ndarray:
    """Per node (rows) and per collision geometry but the feet (columns, ``model.body_geometries``' order):
    its signed distance to the ground, m: coal's (hpp-fcl's successor) distance to the half-space z <= 0
    at Pinocchio's geometry placements, negative where it is in the ground."""
    m = pinocchio_model(stride.problem.actuator.armature)
    geometry = collision_model(m)
    objects = body_objects(geometry)
    ids = [geometry.getGeometryId(obj.name) for obj in objects]
    d, gd = m.createData(), geometry.createData()
    ground, at_origin = coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0), coal.Transform3s()
    out = np.empty((len(stride.q), len(objects)))
    for row, q in enumerate(stride.q):
        pin.updateGeometryPlacements(m, d, geometry, gd, q)
        for col, (obj, index) in enumerate(zip(objects, ids, strict=True)):
            place = gd.oMg[index]
            pose = coal.Transform3s(place.rotation, place.translation)
            request, result = coal.DistanceRequest(), coal.DistanceResult()
            out[row, col] = coal.distance(obj.geometry, pose, ground, at_origin, request, result)
    return out


def heading(stride: Stride) -> float:
    """The trunk's yaw at the stride's first node, rad (the programme holds it at zero: the stride starts
    heading the way it travels)."""
    return float(stride.q[0, 3])


def terms(stride: Stride) -> float:
    """The worst violation of the problem's terms beyond the dynamics and contacts (rad, m or m/s; 0 where
    they hold or none is set): ``stance_calf``, ``landing_velocity``, ``planar`` (lateral position, yaw,
    roll, hip abduction) or else the heading (the first node's yaw), ``swing_profile`` (m), ``body_clearance``
    (m) and the trunk origin's floor ``trunk_min`` (m)."""
    p = stride.problem
    # the heading (a planar stride's yaw, held at every node below, includes it)
    worst = max(0.0, float(p.trunk_min - stride.q[:, 2].min()), abs(heading(stride)))
    if p.stance_calf is not None:
        lower, upper = p.stance_calf
        calf = stance_calves(stride)
        worst = max(worst, float(np.max(lower - calf, initial=0.0)), float(np.max(calf - upper, initial=0.0)))
    if p.landing_velocity is not None:
        horizontal, low, high = p.landing_velocity
        vel = landing_velocities(stride)
        worst = max(worst, float(np.max(np.abs(vel[:, :2]) - horizontal, initial=0.0)))
        worst = max(worst, float(np.max(low - vel[:, 2], initial=0.0)), float(np.max(vel[:, 2] - high, initial=0.0)))
    if p.planar:
        held = [1, 3, 5, *_joints(stride)[0::3]]
        worst = max(worst, float(np.abs(stride.q[:, held]).max()))
    if p.swing_profile:
        worst = max(worst, float(np.max(-swing_clearances(stride), initial=0.0)))
    if p.body_clearance is not None:
        worst = max(worst, float(p.body_clearance - body_clearances(stride).min()))
    return worst


def contacts(stride: Stride) -> float:
    """The worst violation of the friction cone or of a push (N or N s, 0 when every force is inside),
    over the ground forces at every node and the landing impulses."""
    mu = stride.problem.friction
    worst = 0.0
    for f in np.concatenate([stride.f.reshape(-1, 3), stride.impulses.reshape(-1, 3)]):
        worst = max(worst, -f[2], float(np.hypot(f[0], f[1]) - mu * f[2]))
    return worst


def closure(stride: Stride) -> tuple[float, float]:
    """The stride's closure: (|q_end - q_start - (d, 0, ...)| in m or rad, the average speed's error m/s)."""
    d = stride.q[-1, 0] - stride.q[0, 0]
    shift = np.zeros(NQ)
    shift[0] = d
    speed = d / stride.stride_duration
    return float(np.abs(stride.q[-1] - stride.q[0] - shift).max()), float(abs(speed - stride.problem.speed))


def exact_cot(stride: Stride, measure: str) -> float:
    """The stride's COT under ``measure`` without smoothing: trapezoidal over the nodes of each phase,
    over m g d (m: the model's mass)."""
    p = stride.problem
    qd = stride.v[:, _joints(stride)]
    power = energy.exact_power(measure, stride.u, qd, p.actuator)
    total, n = 0.0, p.nodes
    for k, duration in enumerate(stride.durations):
        rows = power[k * n : (k + 1) * n]
        total += duration / (n - 1) * (rows.sum() - 0.5 * (rows[0] + rows[-1]))
    d = stride.q[-1, 0] - stride.q[0, 0]
    mass = sum(inertia.mass for inertia in pinocchio_model().inertias)
    return float(total / (mass * GRAVITY * d))
