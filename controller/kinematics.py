"""Kinematics of the A1: foot positions, velocities and Jacobians through Pinocchio, the one conversion of
the base state between MuJoCo and Pinocchio, and the closed-form leg FK/IK of the authors' controller.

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

from controller.compiled import IK_INSIDE_ABDUCTION, IK_OK, S_SIZE, leg_ik_core, robot_state
from robot.constants import (
    ABDUCTION_OFFSET,
    CALF_LENGTH,
    FOOT_NAMES,
    JOINT_NAMES,
    THIGH_LENGTH,
)

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def quat_wxyz_to_matrix(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix (body to world) of a unit quaternion in (w, x, y, z) order."""
    w, x, y, z = quat
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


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
        rot = quat_wxyz_to_matrix(qpos[3:7])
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
        rot = quat_wxyz_to_matrix(qpos[3:7])
        qvel[0:3] = rot @ v[0:3]
        qvel[3:6] = v[3:6]
        qpos[7:19] = q[self.pin_joint_q]
        qvel[6:18] = v[self.pin_joint_v]
        return qpos, qvel


class FootKinematics:
    """Foot-sphere-centre kinematics of the A1 through Pinocchio, in world-aligned axes.

    Call ``update(q, v)`` once per control tick (Pinocchio layout), then read the arrays:
    ``positions`` (4, 3) m, world frame; ``velocities`` (4, 3) m/s; ``jacobians`` (4, 3, 18) with
    respect to Pinocchio's v; ``leg_jacobians`` (4, 3, 3) with respect to each leg's own joint rates
    (project joint order).  Also ``com`` (3,) whole-body centre of mass, world frame, m.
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


# --- closed-form leg kinematics (controller.md section 4; knee-backward branch) -------------------


class UnreachableError(ValueError):
    """A foot position outside a leg's reachable workspace."""


def _abduction(side: int) -> float:
    return ABDUCTION_OFFSET * side


def leg_fk(q: np.ndarray, side: int) -> np.ndarray:
    """Foot-sphere centre relative to the leg's hip (abduction) joint, trunk frame, m.

    ``q`` = (hip, thigh, calf) rad; ``side`` = +1 for left legs, -1 for right legs.
    """
    q1, q2, q3 = q
    l1, l2, l3 = _abduction(side), THIGH_LENGTH, CALF_LENGTH
    s1, c1 = math.sin(q1), math.cos(q1)
    x = -l2 * math.sin(q2) - l3 * math.sin(q2 + q3)
    zp = -l2 * math.cos(q2) - l3 * math.cos(q2 + q3)
    return np.array([x, l1 * c1 - zp * s1, l1 * s1 + zp * c1])


def leg_jacobian(q: np.ndarray, side: int) -> np.ndarray:
    """d leg_fk / d q (3x3), trunk frame."""
    q1, q2, q3 = q
    l1, l2, l3 = _abduction(side), THIGH_LENGTH, CALF_LENGTH
    s1, c1 = math.sin(q1), math.cos(q1)
    s2, c2 = math.sin(q2), math.cos(q2)
    s23, c23 = math.sin(q2 + q3), math.cos(q2 + q3)
    zp = -l2 * c2 - l3 * c23
    dx = (-l2 * c2 - l3 * c23, -l3 * c23)
    dzp = (l2 * s2 + l3 * s23, l3 * s23)
    return np.array(
        [
            [0.0, dx[0], dx[1]],
            [-l1 * s1 - zp * c1, -dzp[0] * s1, -dzp[1] * s1],
            [l1 * c1 - zp * s1, dzp[0] * c1, dzp[1] * c1],
        ]
    )


def leg_ik(p: np.ndarray, side: int, *, clamp: bool = False) -> np.ndarray:
    """Joint angles (hip, thigh, calf) placing the foot at ``p`` (relative to the hip joint, trunk
    frame, m), knee-backward branch (calf angle in [-pi, 0]).

    An unreachable ``p`` raises ``UnreachableError`` unless ``clamp`` is true; then the documented clamp
    applies: the point is pulled radially (about the thigh joint's sagittal circle) onto the workspace
    boundary, i.e. the leg is fully stretched (or fully folded) towards ``p``, and a point closer to
    the abduction axis than the abduction offset is treated as lying on that cylinder.  Never NaN.
    """
    px, py, pz = float(p[0]), float(p[1]), float(p[2])
    l1, l2, l3 = _abduction(side), THIGH_LENGTH, CALF_LENGTH
    if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(pz)):
        raise UnreachableError(f"foot position must be finite, got {p!r}")
    q1, q2, q3, status = leg_ik_core(px, py, pz, l1, l2, l3)
    if status != IK_OK and not clamp:
        if status == IK_INSIDE_ABDUCTION:
            raise UnreachableError(f"foot position {p!r} lies within {abs(l1)} m of the abduction axis")
        reach = math.sqrt(px * px + py * py + pz * pz - l1 * l1)
        raise UnreachableError(
            f"foot position {p!r} is {reach:.4f} m from the thigh joint; reachable is "
            f"[{abs(l2 - l3):.3f}, {l2 + l3:.3f}] m"
        )
    return np.array([q1, q2, q3])


class ChainKinematics:
    """The controller's per-tick kinematics, compiled: ``controller.compiled.robot_state`` evaluates the
    A1's kinematic tree taken from a Pinocchio model (joint placements and axes, link masses and COMs,
    foot frames), straight from MuJoCo's qpos / qvel.

    Pinocchio called from Python cost 15-50 us a tick (the physics of a tick is about 70 us), so the
    loop uses this instead; ``FootKinematics`` stays the reference it is tested against (positions,
    velocities, Jacobians and COM to 1e-12 at random states).  Takes only models whose legs are serial
    chains of three revolute joints on the free-flyer root, named as ``JOINT_NAMES``.
    """

    def __init__(self, model: pin.Model) -> None:
        shape = (4, 3)
        self.placement_translation = np.zeros((*shape, 3))
        self.placement_rotation = np.zeros((*shape, 3, 3))
        self.axis = np.zeros(shape, dtype=np.int64)
        self.link_mass = np.zeros(shape)
        self.link_lever = np.zeros((*shape, 3))
        self.foot_offset = np.zeros((4, 3))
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
                self.axis[leg, k] = axes[kind]
                self.placement_translation[leg, k] = model.jointPlacements[j].translation
                self.placement_rotation[leg, k] = model.jointPlacements[j].rotation
                self.link_mass[leg, k] = model.inertias[j].mass
                self.link_lever[leg, k] = model.inertias[j].lever
            self.foot_offset[leg] = frame.placement.translation
        self.base_mass = float(model.inertias[1].mass)
        self.base_lever = np.array(model.inertias[1].lever)
        self.mass = self.base_mass + float(self.link_mass.sum())

    def state(
        self, qpos: np.ndarray, qvel: np.ndarray, belt_x: float = 0.0, belt_v: float = 0.0
    ) -> tuple[np.ndarray, bool]:
        """(state vector in the ``controller.compiled.S_*`` layout, finite) from MuJoCo's qpos (19) and
        qvel (18); on a treadmill in the belt's frame (``robot_state``)."""
        out = np.empty(S_SIZE)
        finite = robot_state(
            qpos,
            qvel,
            belt_x,
            belt_v,
            self.base_mass,
            self.base_lever,
            self.placement_translation,
            self.placement_rotation,
            self.axis,
            self.link_mass,
            self.link_lever,
            self.foot_offset,
            out,
        )
        return out, finite
