"""Build the MuJoCo plant and the Pinocchio model of the A1 from the one description, ``a1.urdf``.

MuJoCo: the URDF is read with ``MjSpec``; this module adds the free joint, the scene (flat ground), the
foot sites at the foot-sphere centres, the joint-level actuators and the contact settings.  Pinocchio:
the same URDF with a free-flyer root; the four ``<leg>_foot`` links are frames.

Actuation.  Each joint has three MuJoCo actuators whose forces add up on the joint, and MuJoCo clamps
the *sum* to the joint's effort limit (``actuatorfrcrange`` = 33.5 N m, read from the URDF):

* ``<joint>_tau``:  feed-forward torque, ctrl = tau_ff (N m), clamped to +-33.5 N m like Gazebo's
  joint controller clamps its feed-forward term;
* ``<joint>_kp``:   position servo, force = kp (q_des - q), ctrl = q_des (rad) clamped to the joint range;
* ``<joint>_kd``:   velocity servo, force = kd (qd_des - qd), ctrl = qd_des (rad/s) clamped to +-21 rad/s.

kp and kd are changed per control tick by writing the model's gain arrays (see ``MujocoIndex``).  So the
joint PD is evaluated by MuJoCo at every physics step, as the authors' Gazebo joint controller was, and
the velocity term is integrated implicitly (``implicitfast``), which keeps stiff gains stable.

Contact (``ContactSettings``).  Only the ground collides with the robot (no self-collision: contype 2,
conaffinity 1 on robot geoms; contype 1, conaffinity 2 on the ground), which removes leg-leg contacts
that a sagittal bound never needs and keeps the contact count at the feet in normal running.  MuJoCo
combines friction of two geoms with the maximum, so the ground carries the lowest coefficient (0.2, the
Gazebo value of non-foot links) and the foot spheres 0.6, giving foot-ground mu = 0.6 (the paper) and
body-ground 0.2.  Contacts are soft; MuJoCo's default (time constant 0.02 s) lets the 13 kg robot sink
about a centimetre when it lands, and even the shortest time constant the 0.5 ms step allows (two steps)
still gave 8 mm in the 0.4 m drop test.  The feet therefore use MuJoCo's direct form, solref =
(-stiffness, -damping) = (-2e5, -1000) with solimp (0.95, 0.99, 0.001): a stiff, slightly over-damped
contact (natural frequency about 450 rad/s, well inside the 0.5 ms step) close to Gazebo's stiff foot
contact (kp 1e6, kd 1), measured at about 1 mm landing and 0.1 mm standing penetration.  The friction
cone is elliptic with impratio 10, which suppresses the slow creep of soft-contact friction under
sustained tangential force (the feet of a bounding robot push and brake hard).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import mujoco
import numpy as np
import pinocchio as pin

from robot.constants import (
    DESCRIPTION_PATH,
    FOOT_GEOM_NAMES,
    FOOT_NAMES,
    FOOT_RADIUS,
    GRAVITY,
    JOINT_LOWER,
    JOINT_NAMES,
    JOINT_UPPER,
    STAND_KD_LEG,
    STAND_KP_LEG,
    STAND_POSE,
    STAND_POSE_LEG,
    TORQUE_LIMIT,
    TRUNK_NAME,
    VELOCITY_LIMIT,
)
from robot.legs import leg_fk
from robot.schema import number, section

SCENES = ("flat", "treadmill")
BELT_JOINT = "belt_x"


@section
class ContactSettings:
    """Foot-ground contact and solver settings of the MuJoCo plant (see module docstring)."""

    foot_friction: number(gt=0.0, le=5.0) = 0.6
    body_friction: number(gt=0.0, le=5.0) = 0.2
    # MuJoCo's solref: (-stiffness N/m, -damping N s/m) in the direct form, or (time constant s, damping
    # ratio) when both are positive
    foot_solref: tuple[number(ge=-1e9, le=1e9), number(ge=-1e9, le=1e9)] = (-2.0e5, -1000.0)
    # solimp (d0, dwidth, width m) + MuJoCo's default midpoint 0.5, power 2
    foot_solimp: tuple[number(gt=0.0, lt=1.0), number(gt=0.0, lt=1.0), number(gt=0.0, le=1.0, unit="m")] = (
        0.95,
        0.99,
        0.001,
    )
    cone: Literal["elliptic", "pyramidal"] = "elliptic"
    impratio: number(ge=1.0, le=1000.0) = 10.0

    def __post_init__(self) -> None:
        a, b = self.foot_solref
        if not ((a < 0 and b < 0) or (a > 0 and b > 0)):
            raise ValueError(
                f"foot_solref must be two negative numbers (-stiffness, -damping) or two positive ones "
                f"(time constant, damping ratio), got {self.foot_solref}"
            )


@section
class SceneSettings:
    """The ground the robot runs on: flat, or a treadmill whose belt moves at ``belt_speed`` (m/s)."""

    name: Literal["flat", "treadmill"] = "flat"
    belt_speed: number(ge=0.0, le=4.0, unit="m/s") = 0.0
    contact: ContactSettings = field(default_factory=ContactSettings)

    def __post_init__(self) -> None:
        if self.belt_speed and self.name != "treadmill":
            raise ValueError(f"belt_speed {self.belt_speed} m/s needs name: treadmill")


@dataclass(frozen=True)
class MujocoIndex:
    """Integer ids into a compiled MuJoCo A1 model, resolved once from names (never in the loop).

    All arrays follow the project's joint order (``robot.constants.JOINT_NAMES``) or leg order.
    """

    qpos_joint: np.ndarray  # (12,) qpos addresses of the joints
    qvel_joint: np.ndarray  # (12,) qvel addresses of the joints
    act_tau: np.ndarray  # (12,) feed-forward torque actuators
    act_kp: np.ndarray  # (12,) position servos
    act_kd: np.ndarray  # (12,) velocity servos
    foot_site: np.ndarray  # (4,) foot-sphere centre sites
    foot_geom: np.ndarray  # (4,) foot spheres
    foot_body: np.ndarray  # (4,)
    foot_touch: np.ndarray  # (4,) sensordata addresses of the foot touch sensors
    foot_grf: np.ndarray  # (4,) sensordata addresses of the foot-ground contact sensors (found, force xyz)
    robot_ground: int  # sensordata address: how many robot-ground contacts there are
    deepest: int  # sensordata address: the smallest contact distance (the deepest penetration, < 0)
    trunk_body: int
    ground_geom: int
    belt_qpos: int  # -1 without a treadmill
    belt_dof: int
    belt_actuator: int
    robot_geoms: np.ndarray = field(repr=False)

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> MujocoIndex:
        def jid(n: str) -> int:
            return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)

        def aid(n: str) -> int:
            return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n)

        def sensor(n: str) -> int:
            return int(model.sensor_adr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, n)])

        joints = [jid(n) for n in JOINT_NAMES]
        trunk = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, TRUNK_NAME)
        ground = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "ground")
        belt_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "belt")
        robot_geoms = np.array([g for g in range(model.ngeom) if model.geom_bodyid[g] not in (0, belt_body)])
        belt_joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, BELT_JOINT)
        return cls(
            qpos_joint=np.array([model.jnt_qposadr[j] for j in joints]),
            qvel_joint=np.array([model.jnt_dofadr[j] for j in joints]),
            act_tau=np.array([aid(f"{n}_tau") for n in JOINT_NAMES]),
            act_kp=np.array([aid(f"{n}_kp") for n in JOINT_NAMES]),
            act_kd=np.array([aid(f"{n}_kd") for n in JOINT_NAMES]),
            foot_site=np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{n}_site") for n in FOOT_NAMES]),
            foot_geom=np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in FOOT_GEOM_NAMES]),
            foot_body=np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in FOOT_NAMES]),
            foot_touch=np.array(
                [
                    model.sensor_adr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"{n}_touch")]
                    for n in FOOT_NAMES
                ]
            ),
            foot_grf=np.array([sensor(f"{n}_grf") for n in FOOT_GEOM_NAMES]),
            robot_ground=sensor("robot_ground"),
            deepest=sensor("deepest_contact"),
            trunk_body=trunk,
            ground_geom=ground,
            belt_qpos=int(model.jnt_qposadr[belt_joint]) if belt_joint >= 0 else -1,
            belt_dof=int(model.jnt_dofadr[belt_joint]) if belt_joint >= 0 else -1,
            belt_actuator=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "belt_drive"),
            robot_geoms=robot_geoms,
        )


def load_description() -> str:
    """The A1 description (URDF text) shared by both engines."""
    return DESCRIPTION_PATH.read_text()


def build_mujoco_spec(
    scene: str = "flat",
    timestep: float = 0.0005,
    contact: ContactSettings | None = None,
) -> mujoco.MjSpec:
    """MuJoCo spec of the A1 in a scene.  ``timestep``: physics step, s (at most 0.5 ms)."""
    if scene not in SCENES:
        raise ValueError(f"scene must be one of {SCENES}, got {scene!r}")
    if not 0.0 < timestep <= 0.0005:
        raise ValueError(f"timestep must be in (0, 0.0005] s, got {timestep}")
    contact = contact or ContactSettings()
    spec = mujoco.MjSpec.from_string(load_description())
    spec.modelname = "a1"
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = {
        "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC,
        "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL,
    }[contact.cone]
    spec.option.impratio = contact.impratio
    spec.option.gravity = [0.0, 0.0, -GRAVITY]

    trunk = spec.body(TRUNK_NAME)
    trunk.add_freejoint(name="root")
    trunk.pos = [0.0, 0.0, 0.3]

    for geom in spec.geoms:
        geom.contype = 2
        geom.conaffinity = 1
        geom.condim = 3
        geom.friction = [contact.body_friction, 0.005, 0.0001]
    for name in FOOT_GEOM_NAMES:
        g = spec.geom(name)
        g.friction = [contact.foot_friction, 0.005, 0.0001]
        g.solref = list(contact.foot_solref)
        g.solimp = [*contact.foot_solimp, 0.5, 2.0]
    for name in FOOT_NAMES:
        body = spec.body(name)
        body.add_site(name=f"{name}_site", pos=[0.0, 0.0, 0.0], size=[0.005, 0, 0])
        # foot force sensor: the normal force of contacts inside a sphere enclosing the foot sphere
        body.add_site(name=f"{name}_touch", pos=[0.0, 0.0, 0.0], size=[0.026, 0, 0], group=4)
        spec.add_sensor(
            name=f"{name}_touch",
            type=mujoco.mjtSensor.mjSENS_TOUCH,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=f"{name}_touch",
        )

    # flat: a fixed ground plane.  treadmill: the surface is a long thin box (planes must be static in
    # MuJoCo) on a heavy "belt" body that slides along x, driven by a stiff velocity servo (ctrl = belt
    # velocity, m/s): contacts see the belt's velocity, so a robot running at the belt speed relative to
    # the belt stays in place.
    ground = dict(name="ground", contype=1, conaffinity=2, condim=3, friction=[contact.body_friction, 0.005, 0.0001])
    if scene == "treadmill":
        belt = spec.worldbody.add_body(name="belt", pos=[0.0, 0.0, 0.0])
        belt.add_joint(name=BELT_JOINT, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1.0, 0.0, 0.0])
        belt.add_geom(
            type=mujoco.mjtGeom.mjGEOM_BOX, size=[200.0, 1.0, 0.01], pos=[0.0, 0.0, -0.01], mass=1000.0, **ground
        )
    else:
        spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 1.0], **ground)
    spec.worldbody.add_light(pos=[0, 0, 3], dir=[0, 0, -1])
    _add_contact_sensors(spec)

    for i, name in enumerate(JOINT_NAMES):
        tau = spec.add_actuator(name=f"{name}_tau", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        tau.ctrllimited = True
        tau.ctrlrange = [-TORQUE_LIMIT, TORQUE_LIMIT]
        kp = spec.add_actuator(name=f"{name}_kp", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        kp.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        kp.ctrllimited = True
        kp.ctrlrange = [JOINT_LOWER[i], JOINT_UPPER[i]]
        kd = spec.add_actuator(name=f"{name}_kd", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        kd.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        kd.ctrllimited = True
        kd.ctrlrange = [-VELOCITY_LIMIT, VELOCITY_LIMIT]
    if scene == "treadmill":
        belt = spec.add_actuator(name="belt_drive", target=BELT_JOINT, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        belt.gainprm[0] = 1.0e6
        belt.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        belt.biasprm[2] = -1.0e6
    return spec


def _add_contact_sensors(spec: mujoco.MjSpec) -> None:
    """MuJoCo contact sensors (computed inside ``mj_step`` from the step's contacts, the read-out of
    ``mjData.contact`` and ``efc_force`` in fixed-size form): per foot the number of foot-ground contacts
    and their net force, world frame, on the ground (the normal points from the foot to the ground);
    how many contacts the robot's bodies have with the ground (more than the feet's: another body
    touches it); the smallest distance of any contact (negative: the deepest penetration)."""
    sensor, obj = mujoco.mjtSensor, mujoco.mjtObj
    field = mujoco.mjtConDataField
    found, force, dist = (1 << int(f) for f in (field.mjCONDATA_FOUND, field.mjCONDATA_FORCE, field.mjCONDATA_DIST))
    none, mindist, netforce = 0, 1, 3  # reductions, in the order of the XML reference's sensor/contact/reduce
    for name in FOOT_GEOM_NAMES:
        spec.add_sensor(
            name=f"{name}_grf",
            type=sensor.mjSENS_CONTACT,
            objtype=obj.mjOBJ_GEOM,
            objname=name,
            reftype=obj.mjOBJ_GEOM,
            refname="ground",
            intprm=[found | force, netforce, 1],
        )
    spec.add_sensor(
        name="robot_ground",
        type=sensor.mjSENS_CONTACT,
        objtype=obj.mjOBJ_XBODY,
        objname=TRUNK_NAME,
        reftype=obj.mjOBJ_GEOM,
        refname="ground",
        intprm=[found, none, 1],
    )
    spec.add_sensor(name="deepest_contact", type=sensor.mjSENS_CONTACT, intprm=[dist, mindist, 1])


def build_mujoco_model(
    scene: str = "flat",
    timestep: float = 0.0005,
    contact: ContactSettings | None = None,
) -> mujoco.MjModel:
    """Compiled MuJoCo model of the A1 in ``scene`` (see ``build_mujoco_spec``)."""
    return build_mujoco_spec(scene, timestep, contact).compile()


def set_joint_gains(model: mujoco.MjModel, index: MujocoIndex, kp: np.ndarray, kd: np.ndarray) -> None:
    """Set the physics-rate joint PD gains (per joint, project order) of a compiled model."""
    model.actuator_gainprm[index.act_kp, 0] = kp
    model.actuator_biasprm[index.act_kp, 1] = -kp
    model.actuator_gainprm[index.act_kd, 0] = kd
    model.actuator_biasprm[index.act_kd, 2] = -kd


def build_pinocchio_model() -> pin.Model:
    """Pinocchio model of the A1 with a free-flyer root joint; feet are the ``<leg>_foot`` frames."""
    return pin.buildModelFromXML(load_description(), pin.JointModelFreeFlyer())


def stand_trunk_height() -> float:
    """Trunk-origin height, m, at which the nominal stand pose puts the foot spheres on flat ground."""
    return float(-leg_fk(STAND_POSE_LEG, 1)[2] + FOOT_RADIUS)


def reset_to_stand(model: mujoco.MjModel, data: mujoco.MjData, index: MujocoIndex, height: float | None = None) -> None:
    """Put the A1 in the nominal stand pose, level, at rest, trunk origin at ``height`` m (default: feet
    just touching the ground), and hold the pose with the FixedStand joint PD."""

    mujoco.mj_resetData(model, data)
    data.qpos[0:3] = [0.0, 0.0, stand_trunk_height() if height is None else height]
    data.qpos[3:7] = [1.0, 0.0, 0.0, 0.0]
    data.qpos[index.qpos_joint] = STAND_POSE
    set_joint_gains(model, index, np.tile(STAND_KP_LEG, 4), np.tile(STAND_KD_LEG, 4))
    data.ctrl[index.act_kp] = STAND_POSE
    data.ctrl[index.act_kd] = 0.0
    data.ctrl[index.act_tau] = 0.0
    mujoco.mj_forward(model, data)
