"""The A1's rigid-body dynamics as CasADi expressions, for the collocation programme's exact derivatives.

Pinocchio parses ``robot/a1.urdf`` (the simulation's model) with a root joint of three translations and
Z-Y-X Euler angles, so that the 18 generalised coordinates q = (x, y, z, yaw, pitch, roll, 12 joints) have
q̇ = v: a periodic stride is then q(T) = q(0) + (Δx, 0, ...), with no quaternion to normalise.  The trunk
stays far from pitch ±90°, where those angles would be singular.

The published ``pin`` wheels are built without Pinocchio's CasADi scalar, so the equations of motion are
written here from Pinocchio's kinematic tree and inertias: each body's world pose from the joint
placements, and the projected Newton-Euler equations

    ID(q, v, a) = Σ_b J_b^T m_b (c̈_b + g e_z) + J_ω,b^T (I_b ω̇_b + ω_b × I_b ω_b) + armature · a,

with c_b the body's centre of mass, J_b = ∂c_b/∂q, ω_b = J_ω,b v its angular velocity (world frame) and
I_b its inertia about c_b in the world frame.  They are the same law as Pinocchio's RNEA (tests/
test_trajopt_model.py checks ID against ``pin.rnea``, and the foot points against Pinocchio's frames, at
random states).  Frames: world, z up; units SI.  Joint order: Pinocchio's (FL, FR, RL, RR); ``JOINTS``
maps the project's order (FR, FL, RR, RL, ``robot.constants``) onto it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np
import pinocchio as pin

from robot.constants import FOOT_NAMES, FOOT_RADIUS, GRAVITY, JOINT_NAMES, TOTAL_MASS
from robot.model import load_description

#: coordinates of the root joint: trunk position (m, world) and Z-Y-X Euler angles (rad)
BASE = ("x", "y", "z", "yaw", "pitch", "roll")
NQ = 18


def euler_root() -> pin.JointModelComposite:
    """The root joint whose 6 coordinates integrate as q̇ = v."""
    root = pin.JointModelComposite(pin.JointModelTranslation())
    root.addJoint(pin.JointModelSphericalZYX())
    return root


def pinocchio_model(armature: float = 0.0) -> pin.Model:
    """Pinocchio's model of the A1 on the Euler root, ``armature`` (kg m^2) on each of the 12 joints."""
    model = pin.buildModelFromXML(load_description(), euler_root())
    arm = np.zeros(model.nv)
    arm[6:] = armature
    model.armature = arm
    return model


_BODY_EPS = 1e-4  # m: the smoothing of ``SymbolicA1.body_lowest``


def collision_model(model: pin.Model) -> pin.GeometryModel:
    """The collision geometries of ``robot/a1.urdf`` on ``model`` (Pinocchio's, with coal's shapes)."""
    return pin.buildGeomFromUrdfString(model, load_description(), pin.COLLISION)


def body_objects(geometry: pin.GeometryModel) -> list[pin.GeometryObject]:
    """The collision objects of every body but the feet (the URDF's feet are its only spheres)."""
    return [obj for obj in geometry.geometryObjects if type(obj.geometry).__name__ != "Sphere"]


def body_geometries(model: pin.Model) -> list[tuple[int, pin.SE3, str, tuple[float, ...]]]:
    """Every collision geometry but the feet's spheres: (parent joint, placement in the joint's frame,
    "box" with its half-sides or "cylinder" with (radius, half-length) about its z axis).  The simulation's
    fall test counts any of these touching the ground (``controller.protocol``)."""
    out = []
    for obj in body_objects(collision_model(model)):
        shape = type(obj.geometry).__name__
        if shape == "Box":
            out.append((obj.parentJoint, obj.placement, "box", tuple(float(h) for h in obj.geometry.halfSide)))
        elif shape == "Cylinder":
            size = (float(obj.geometry.radius), float(obj.geometry.halfLength))
            out.append((obj.parentJoint, obj.placement, "cylinder", size))
        else:
            raise ValueError(f"robot/a1.urdf: collision {obj.name} is a {shape}, neither a box nor a cylinder")
    return out


def _rot(axis: int, angle) -> ca.SX:
    c, s = ca.cos(angle), ca.sin(angle)
    if axis == 0:
        return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))
    if axis == 1:
        return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


_AXIS = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}
_UNIT = np.eye(3)


def _skew(w) -> ca.SX:
    return ca.vertcat(ca.horzcat(0, -w[2], w[1]), ca.horzcat(w[2], 0, -w[0]), ca.horzcat(-w[1], w[0], 0))


@dataclass(frozen=True)
class SymbolicA1:
    """The A1's kinematics and dynamics as CasADi functions of (q, v, a), 18 coordinates each.

    ``armature``: reflected rotor inertia on each joint, kg m^2 (``ActuatorSettings.armature``)."""

    armature: float = 0.0

    @cached_property
    def model(self) -> pin.Model:
        return pinocchio_model(self.armature)

    @cached_property
    def joints(self) -> np.ndarray:
        """Index into v (and q) of each joint, in the project's order (``robot.constants.JOINT_NAMES``)."""
        m = self.model
        return np.array([m.joints[m.getJointId(n)].idx_v for n in JOINT_NAMES])

    @cached_property
    def mass(self) -> float:
        return float(sum(i.mass for i in self.model.inertias))

    @cached_property
    def _tree(self) -> dict:
        """World rotation, origin, centre of mass and angular-velocity Jacobian of every body, and each
        foot's sphere centre and calf angular-velocity Jacobian, as SX of the symbol q."""
        m = self.model
        q = ca.SX.sym("q", NQ)
        rot: list = [ca.SX.eye(3)]
        pos: list = [ca.SX.zeros(3)]
        jw: list = [ca.SX.zeros(3, NQ)]
        for i in range(1, m.njoints):
            joint = m.joints[i]
            place = m.jointPlacements[i]
            parent = m.parents[i]
            r_parent, p_parent, jw_parent = rot[parent], pos[parent], jw[parent]
            r0 = r_parent @ ca.DM(place.rotation)
            p0 = p_parent + r_parent @ ca.DM(place.translation)
            jwi = ca.SX(jw_parent)
            if i == 1:  # the Euler root: translation, then R = Rz(yaw) Ry(pitch) Rx(roll)
                if joint.idx_q != 0 or parent != 0:
                    raise ValueError("the root joint must be the model's first")
                r = ca.SX(r0)
                for k, axis in ((3, 2), (4, 1), (5, 0)):
                    jwi[:, k] = r @ _UNIT[axis]
                    r = r @ _rot(axis, q[k])
                p = p0 + q[0:3]
            else:
                name = joint.shortname()
                if name not in _AXIS:
                    raise ValueError(f"joint {m.names[i]}: {name} is not a revolute joint about a frame axis")
                axis, k = _AXIS[name], joint.idx_q
                jwi[:, k] = r0 @ _UNIT[axis]
                r, p = r0 @ _rot(axis, q[k]), p0
            rot.append(r)
            pos.append(p)
            jw.append(jwi)
        com = [pos[i] + rot[i] @ ca.DM(m.inertias[i].lever) for i in range(m.njoints)]
        feet, foot_jw = [], []
        for name in FOOT_NAMES:
            frame = m.frames[m.getFrameId(name)]
            j = frame.parentJoint
            feet.append(pos[j] + rot[j] @ ca.DM(frame.placement.translation))
            foot_jw.append(jw[j])
        return {"q": q, "rot": rot, "pos": pos, "jw": jw, "com": com, "feet": feet, "foot_jw": foot_jw}

    @cached_property
    def inverse_dynamics(self) -> ca.Function:
        """ID(q, v, a): the generalised forces (18) that give acceleration a at (q, v) with no contact:
        N and N m on the trunk's coordinates, N m on the joints (Pinocchio's order)."""
        t = self._tree
        q = t["q"]
        v, a = ca.SX.sym("v", NQ), ca.SX.sym("a", NQ)
        g = ca.DM([0.0, 0.0, GRAVITY])
        tau = ca.SX.zeros(NQ)
        for i in range(1, self.model.njoints):
            inertia = self.model.inertias[i]
            jc = ca.jacobian(t["com"][i], q)
            cd = jc @ v
            cdd = jc @ a + ca.jtimes(cd, q, v)
            jw = t["jw"][i]
            w = jw @ v
            wd = jw @ a + ca.jtimes(w, q, v)
            i_world = t["rot"][i] @ ca.DM(inertia.inertia) @ t["rot"][i].T
            tau += jc.T @ (inertia.mass * (cdd + g)) + jw.T @ (i_world @ wd + ca.cross(w, i_world @ w))
        arm = np.zeros(NQ)
        arm[6:] = self.armature
        tau += ca.DM(arm) * a
        return ca.Function("inverse_dynamics", [q, v, a], [ca.simplify(tau)], ["q", "v", "a"], ["tau"])

    @cached_property
    def foot_centres(self) -> ca.Function:
        """Each foot sphere's centre in the world frame, m: (3, 4), columns in the project's leg order."""
        t = self._tree
        return ca.Function("foot_centres", [t["q"]], [ca.horzcat(*t["feet"])], ["q"], ["p"])

    @cached_property
    def centre_jacobians(self) -> ca.Function:
        """The velocity of each foot sphere's centre in the world frame, d p / d q (on the Euler root
        q̇ = v): J (3, 18) per foot, stacked (12, 18) in the leg order."""
        t = self._tree
        q = t["q"]
        rows = [ca.jacobian(centre, q) for centre in t["feet"]]
        return ca.Function("centre_jacobians", [q], [ca.vertcat(*rows)], ["q"], ["J"])

    @cached_property
    def contact_jacobians(self) -> ca.Function:
        """The velocity of the calf's material point at each foot's lowest point (the sphere's contact with
        flat ground, r below its centre): J (3, 18) per foot, stacked (12, 18) in the leg order.  A foot in
        contact with J v = 0 rolls without slipping; J^T f is the generalised force of a ground force f
        there."""
        t = self._tree
        q = t["q"]
        rows = []
        offset = ca.DM([0.0, 0.0, -FOOT_RADIUS])
        for centre, jw in zip(t["feet"], t["foot_jw"], strict=True):
            # v_point = v_centre + ω × (−r e_z) = v_centre + r e_z × ω
            rows.append(ca.jacobian(centre, q) - _skew(offset) @ jw)
        return ca.Function("contact_jacobians", [q], [ca.vertcat(*rows)], ["q"], ["J"])

    @cached_property
    def body_lowest(self) -> ca.Function:
        """The lowest point (world z, m) of every collision geometry of ``robot/a1.urdf`` but the feet, in
        the order of ``body_geometries``: a box of half-sides h at centre c and rotation R reaches down to
        c_z - Σ_i h_i |R_zi|, a cylinder of radius r and half-length l about its axis a (world) to
        c_z - r sqrt(1 - a_z²) - l |a_z|.  |x| is sqrt(x² + ε²) and sqrt(y) is sqrt(y + ε²), ε = 1e-4, so
        that the rows are smooth: the value is at most 0.1 mm below the exact one, never above it."""
        t = self._tree
        eps2 = _BODY_EPS**2
        out = []
        for joint, placement, shape, size in body_geometries(self.model):
            rot = t["rot"][joint] @ ca.DM(placement.rotation)
            centre = t["pos"][joint] + t["rot"][joint] @ ca.DM(placement.translation)
            if shape == "box":
                reach = sum(size[i] * ca.sqrt(rot[2, i] ** 2 + eps2) for i in range(3))
            else:
                radius, half = size
                reach = radius * ca.sqrt(1 - rot[2, 2] ** 2 + eps2) + half * ca.sqrt(rot[2, 2] ** 2 + eps2)
            out.append(centre[2] - reach)
        return ca.Function("body_lowest", [t["q"]], [ca.vertcat(*out)], ["q"], ["z"])

    def check_mass(self) -> None:
        """The model is the study's: its mass is ``robot.constants.TOTAL_MASS``."""
        if abs(self.mass - TOTAL_MASS) > 1e-6:
            raise ValueError(f"robot/a1.urdf weighs {self.mass} kg, the study's model {TOTAL_MASS} kg")
