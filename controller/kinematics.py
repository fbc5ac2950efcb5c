"""Kinematics of the A1 as the controller sees it: the robot-state record of a tick (``STATE``), filled from
MuJoCo's qpos / qvel by compiled code built from the Pinocchio model (``ChainKinematics``); Pinocchio's own
foot kinematics (``FootKinematics``, the reference the compiled code is tested against); and the one
conversion of the base state between MuJoCo and Pinocchio (``StateMap``).

Conventions.  World frame: x forward, y left, z up.  "World-aligned" quantities are expressed in world
axes at the foot (Pinocchio's LOCAL_WORLD_ALIGNED).  Legs are in the project order FR, FL, RR, RL and
joints in ``robot.constants.JOINT_NAMES`` order, whatever order an engine uses internally.

State layouts (the trap this module exists to contain):

* MuJoCo  qpos = [p (3, world), quat (w, x, y, z), joints (12)],
          qvel = [v (3, world frame), omega (3, body frame), joint rates (12)];
* Pinocchio q = [p (3, world), quat (x, y, z, w), joints (12, Pinocchio's order)],
            v = [v (3, body frame), omega (3, body frame), joint rates (12, Pinocchio's order)].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numba import njit

from controller.linalg import cross, quat_to_matrix, quaternion_matrix, solve3
from robot.constants import FOOT_NAMES, JOINT_NAMES

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

#: the robot state a control tick sees (world frame, or the treadmill belt's; SI units)
STATE = np.dtype(
    [
        ("time", "f8"),  # s
        ("position", "f8", 3),  # trunk origin, m
        ("quaternion", "f8", 4),  # trunk to world, (w, x, y, z)
        ("rotation", "f8", (3, 3)),  # the same rotation
        ("velocity", "f8", 3),  # trunk origin, m/s
        ("omega", "f8", 3),  # trunk angular velocity, world frame, rad/s
        ("joint_position", "f8", 12),  # rad, project joint order
        ("joint_velocity", "f8", 12),  # rad/s
        ("foot_position", "f8", (4, 3)),  # foot-sphere centres, m
        ("foot_velocity", "f8", (4, 3)),  # m/s
        ("leg_jacobian", "f8", (4, 3, 3)),  # d foot / d leg joints, world-aligned, m/rad
        ("com", "f8", 3),  # whole-body centre of mass, m
        ("foot_contact", "u1", 4),  # the foot sensors (1: in contact)
        ("has_sensor", "u1"),  # foot_contact is measured (0: unknown)
    ]
)

#: the kinematic tree of the legs, as ``robot_state`` reads it (``ChainKinematics.record``)
TREE = np.dtype(
    [
        ("base_mass", "f8"),
        ("base_lever", "f8", 3),  # trunk COM in the trunk frame, m
        ("translation", "f8", (4, 3, 3)),  # each joint's placement in its parent: translation, m
        ("rotation", "f8", (4, 3, 3, 3)),  # ... and rotation
        ("axis", "i8", (4, 3)),  # joint axis: 0 x, 1 y, 2 z
        ("link_mass", "f8", (4, 3)),  # kg
        ("link_lever", "f8", (4, 3, 3)),  # link COM in the joint frame, m
        ("foot_offset", "f8", (4, 3)),  # foot centre in the calf joint's frame, m
    ]
)


def new_state() -> np.ndarray:
    """An empty ``STATE`` record (a 1-element structured array)."""
    return np.zeros(1, STATE)


@njit(cache=True)
def robot_state(
    qpos: np.ndarray, qvel: np.ndarray, belt_x: float, belt_v: float, tree: np.ndarray, state: np.ndarray, time: float
) -> bool:
    """Fill ``state`` (a ``STATE`` record; not its foot contacts) with the controller's view of the robot at
    ``time`` (s) from MuJoCo's ``qpos`` / ``qvel``: base pose and velocity (angular velocity rotated from MuJoCo's
    body frame to the world), joints, foot-sphere centres, their velocities and world-aligned leg
    Jacobians, whole-body COM.  On a treadmill (``belt_x``, ``belt_v``: the belt's displacement and
    velocity along x) positions and velocities are the belt's frame.  Returns whether the state is finite.

    The legs are serial chains of three revolute joints on the trunk (``ChainKinematics`` checks this of
    the Pinocchio model ``tree`` is taken from)."""
    finite = True
    for i in range(19):
        if not math.isfinite(qpos[i]):
            finite = False
    for i in range(18):
        if not math.isfinite(qvel[i]):
            finite = False
    s, k = state[0], tree[0]
    s.time = time
    rot = s.rotation
    quat_to_matrix(qpos[3], qpos[4], qpos[5], qpos[6], rot)
    omega, com = s.omega, s.com
    for i in range(3):
        s.position[i] = qpos[i]
        s.velocity[i] = qvel[i]
        omega[i] = rot[i, 0] * qvel[3] + rot[i, 1] * qvel[4] + rot[i, 2] * qvel[5]
    total = k.base_mass
    lever = k.base_lever
    for i in range(3):
        com[i] = k.base_mass * (qpos[i] + rot[i, 0] * lever[0] + rot[i, 1] * lever[1] + rot[i, 2] * lever[2])
    r = np.empty((3, 3))
    tmp = np.empty((3, 3))
    o = np.empty(3)
    origins = np.empty((3, 3))
    axes = np.empty((3, 3))
    d = np.empty(3)
    for leg in range(4):
        r[:, :] = rot
        o[:] = qpos[0:3]
        for j in range(3):
            pt = k.translation[leg, j]
            for i in range(3):
                o[i] += r[i, 0] * pt[0] + r[i, 1] * pt[1] + r[i, 2] * pt[2]
            # r <- r * placement rotation * rotation about the joint axis
            pr = k.rotation[leg, j]
            for i in range(3):
                for jj in range(3):
                    tmp[i, jj] = r[i, 0] * pr[0, jj] + r[i, 1] * pr[1, jj] + r[i, 2] * pr[2, jj]
            ax = k.axis[leg, j]
            c, sn = math.cos(qpos[7 + 3 * leg + j]), math.sin(qpos[7 + 3 * leg + j])
            # the two columns other than the axis rotate: (e_a, e_b) -> (c e_a + s e_b, -s e_a + c e_b)
            ia, ib = (ax + 1) % 3, (ax + 2) % 3
            for i in range(3):
                r[i, ax] = tmp[i, ax]
                r[i, ia] = c * tmp[i, ia] + sn * tmp[i, ib]
                r[i, ib] = -sn * tmp[i, ia] + c * tmp[i, ib]
            lv = k.link_lever[leg, j]
            m = k.link_mass[leg, j]
            total += m
            for i in range(3):
                origins[j, i] = o[i]
                axes[j, i] = r[i, ax]
                com[i] += m * (o[i] + r[i, 0] * lv[0] + r[i, 1] * lv[1] + r[i, 2] * lv[2])
        fo = k.foot_offset[leg]
        foot, vel, jac = s.foot_position[leg], s.foot_velocity[leg], s.leg_jacobian[leg]
        for i in range(3):
            foot[i] = o[i] + r[i, 0] * fo[0] + r[i, 1] * fo[1] + r[i, 2] * fo[2]
            d[i] = foot[i] - qpos[i]
        vel[0] = qvel[0] + omega[1] * d[2] - omega[2] * d[1]
        vel[1] = qvel[1] + omega[2] * d[0] - omega[0] * d[2]
        vel[2] = qvel[2] + omega[0] * d[1] - omega[1] * d[0]
        for j in range(3):
            for i in range(3):
                d[i] = foot[i] - origins[j, i]
            qd = qvel[6 + 3 * leg + j]
            cx = axes[j, 1] * d[2] - axes[j, 2] * d[1]
            cy = axes[j, 2] * d[0] - axes[j, 0] * d[2]
            cz = axes[j, 0] * d[1] - axes[j, 1] * d[0]
            jac[0, j], jac[1, j], jac[2, j] = cx, cy, cz
            vel[0] += cx * qd
            vel[1] += cy * qd
            vel[2] += cz * qd
    for i in range(3):
        com[i] /= total
    for i in range(4):
        s.quaternion[i] = qpos[3 + i]
    for i in range(12):
        s.joint_position[i] = qpos[7 + i]
        s.joint_velocity[i] = qvel[6 + i]
    if belt_x != 0.0 or belt_v != 0.0:
        s.position[0] -= belt_x
        com[0] -= belt_x
        s.velocity[0] -= belt_v
        for leg in range(4):
            s.foot_position[leg, 0] -= belt_x
            s.foot_velocity[leg, 0] -= belt_v
    return finite


class ChainKinematics:
    """The controller's per-tick kinematics, compiled: ``robot_state`` evaluates the A1's kinematic tree
    taken from a Pinocchio model (joint placements and axes, link masses and COMs, foot frames), straight
    from MuJoCo's qpos / qvel.

    Pinocchio called from Python costs 15-50 us a tick, so the loop uses this instead; ``FootKinematics``
    stays the reference it is tested against (positions, velocities, Jacobians and COM to 1e-12 at
    random states).  Takes only models whose legs are serial chains of three revolute joints on the
    free-flyer root, named as ``JOINT_NAMES``.
    """

    def __init__(self, model: pin.Model) -> None:
        rec = np.zeros(1, TREE)
        t = rec[0]
        axes = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}
        for leg, foot in enumerate(FOOT_NAMES):
            frame = model.frames[model.getFrameId(foot)]
            chain = [frame.parentJoint]
            while model.parents[chain[0]] > 1:
                chain.insert(0, model.parents[chain[0]])
            names = [model.names[j] for j in chain]
            if names != list(JOINT_NAMES[3 * leg : 3 * leg + 3]) or model.parents[chain[0]] != 1:
                raise ValueError(
                    f"{foot}: expected the chain {JOINT_NAMES[3 * leg : 3 * leg + 3]} on the root, got {names}"
                )
            for k, j in enumerate(chain):
                kind = model.joints[j].shortname()
                if kind not in axes:
                    raise ValueError(f"{model.names[j]}: a revolute joint about x, y or z is expected, got {kind}")
                t["axis"][leg, k] = axes[kind]
                t["translation"][leg, k] = model.jointPlacements[j].translation
                t["rotation"][leg, k] = model.jointPlacements[j].rotation
                t["link_mass"][leg, k] = model.inertias[j].mass
                t["link_lever"][leg, k] = model.inertias[j].lever
            t["foot_offset"][leg] = frame.placement.translation
        t["base_mass"] = float(model.inertias[1].mass)
        t["base_lever"] = np.array(model.inertias[1].lever)
        #: the ``TREE`` record ``robot_state`` reads
        self.record = rec
        self.mass = float(t["base_mass"] + t["link_mass"].sum())

    def state(
        self, qpos: np.ndarray, qvel: np.ndarray, belt_x: float = 0.0, belt_v: float = 0.0, time: float = 0.0
    ) -> tuple[np.ndarray, bool]:
        """(a new ``STATE`` record, finite) from MuJoCo's qpos (19) and qvel (18) at ``time`` (s); on a
        treadmill in the belt's frame (``robot_state``)."""
        out = new_state()
        finite = robot_state(qpos, qvel, float(belt_x), float(belt_v), self.record, out, float(time))
        return out, finite


@dataclass(frozen=True)
class StateMap:
    """Index maps between MuJoCo's generalized coordinates and Pinocchio's, built once from names.

    ``pin_joint_q[k]`` / ``pin_joint_v[k]``: index in Pinocchio's q / v of project joint k.
    """

    pin_joint_q: np.ndarray
    pin_joint_v: np.ndarray

    @classmethod
    def from_pinocchio(cls, model: pin.Model) -> StateMap:
        jq, jv = [], []
        for name in JOINT_NAMES:
            jid = model.getJointId(name)
            jq.append(model.joints[jid].idx_q)
            jv.append(model.joints[jid].idx_v)
        return cls(np.array(jq), np.array(jv))

    def mujoco_to_pinocchio(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) for Pinocchio from MuJoCo's (qpos, qvel) of the A1 (free joint first, joints in
        project order, as ``robot.model`` builds it)."""
        q = np.empty(19)
        v = np.empty(18)
        q[0:3] = qpos[0:3]
        q[3:6] = qpos[4:7]
        q[6] = qpos[3]
        rot = quaternion_matrix(qpos[3:7])
        v[0:3] = rot.T @ qvel[0:3]
        v[3:6] = qvel[3:6]
        q[self.pin_joint_q] = qpos[7:19]
        v[self.pin_joint_v] = qvel[6:18]
        return q, v

    def pinocchio_to_mujoco(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inverse of ``mujoco_to_pinocchio``."""
        qpos = np.empty(19)
        qvel = np.empty(18)
        qpos[0:3] = q[0:3]
        qpos[3] = q[6]
        qpos[4:7] = q[3:6]
        rot = quaternion_matrix(qpos[3:7])
        qvel[0:3] = rot @ v[0:3]
        qvel[3:6] = v[3:6]
        qpos[7:19] = q[self.pin_joint_q]
        qvel[6:18] = v[self.pin_joint_v]
        return qpos, qvel


class FootKinematics:
    """Foot-sphere-centre kinematics of the A1 through Pinocchio, in world-aligned axes.

    Call ``update(q, v)`` (Pinocchio layout), then read the arrays: ``positions`` (4, 3) m, world frame;
    ``velocities`` (4, 3) m/s; ``jacobians`` (4, 3, 18) with respect to Pinocchio's v; ``leg_jacobians``
    (4, 3, 3) with respect to each leg's own joint rates (project joint order).  Also ``com`` (3,)
    whole-body centre of mass, world frame, m.
    """

    def __init__(self, model: pin.Model) -> None:
        self.model = model
        self.data = model.createData()
        self.state_map = StateMap.from_pinocchio(model)
        self.foot_frames = [model.getFrameId(n) for n in FOOT_NAMES]
        self.leg_v_idx = self.state_map.pin_joint_v.reshape(4, 3)
        self.positions = np.zeros((4, 3))
        self.velocities = np.zeros((4, 3))
        self.jacobians = np.zeros((4, 3, 18))
        self.leg_jacobians = np.zeros((4, 3, 3))
        self.com = np.zeros(3)
        self.mass = float(sum(inertia.mass for inertia in model.inertias))
        self._legs = np.arange(4)[:, None]

    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        self.com[:] = pin.centerOfMass(model, data, q, False)
        for leg, fid in enumerate(self.foot_frames):
            self.jacobians[leg] = pin.getFrameJacobian(model, data, fid, _LWA)[:3]
            self.positions[leg] = data.oMf[fid].translation
        self.velocities[:] = self.jacobians @ v
        # (leg, column, row) -> (leg, row, column)
        self.leg_jacobians[:] = self.jacobians[self._legs, :, self.leg_v_idx].transpose(0, 2, 1)


class CentroidalView:
    """The whole body's momentum as the rigid body a single-rigid-body model stands for (Pinocchio's
    centroidal momentum, ``pin.ccrba``).

    The A1's legs are 53 % of its mass: a swinging leg turns the trunk (9 times less inertia than the
    locked body about y) without changing the body's angular momentum about its COM, which only external
    forces do.  ``view(state)`` is the ``STATE`` record with the trunk's rates replaced by the locked
    body's: ``omega`` = Ig^-1 L (world frame, rad/s), and ``velocity`` such that the COM moves at the
    linear momentum's velocity (m/s); positions, rotation and joints unchanged."""

    def __init__(self, model: pin.Model) -> None:
        self.model = model
        self.data = model.createData()
        self.state_map = StateMap.from_pinocchio(model)
        self.mass = float(sum(inertia.mass for inertia in model.inertias))
        self._q = pin.neutral(model)
        self._v = np.zeros(model.nv)
        self._out = new_state()

    def momentum(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(linear momentum, kg m/s; angular momentum about the COM, kg m^2/s; the locked body's inertia
        about the COM, kg m^2), world axes, of the robot-state record ``state``."""
        s = state[0]
        q, v, m = self._q, self._v, self.state_map
        q[0:3] = s["position"]
        w, x, y, z = s["quaternion"]
        q[3:7] = (x, y, z, w)
        q[m.pin_joint_q] = s["joint_position"]
        rot = s["rotation"]
        v[0:3] = rot.T @ s["velocity"]
        v[3:6] = rot.T @ s["omega"]
        v[m.pin_joint_v] = s["joint_velocity"]
        pin.ccrba(self.model, self.data, q, v)
        h = self.data.hg
        return np.array(h.linear), np.array(h.angular), np.array(self.data.Ig.inertia)

    def view(self, state: np.ndarray) -> np.ndarray:
        """The record described in the class docstring (valid until the next call)."""
        linear, angular, inertia = self.momentum(state)
        out = self._out
        out[:] = state
        o = out[0]
        omega = solve3(inertia, angular)
        o["omega"] = omega
        o["velocity"] = linear / self.mass - cross(omega, o["com"] - o["position"])
        return out
