"""The MuJoCo plant driven by the controller: state read-out, joint commands, physics sub-steps, contact
measurement.

``Plant.read_state()`` gives the controller's ``RobotState`` (ground truth, world frame) through the one
MuJoCo -> Pinocchio conversion.  ``Plant.apply(command)`` sets the feed-forward torques, joint targets and
per-joint PD gains; ``Plant.advance(control_dt)`` runs the physics sub-steps of one control tick (and
averages the foot
contact forces over them: ``foot_force``), during
which MuJoCo evaluates the joint PD at every physics step and clamps each joint's total torque to
+-33.5 N m.  It accumulates, per joint, the exact physics-rate absolute work  sum |tau qd| dt  of the
tick, the reference against which the 500 Hz energy estimate is checked.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from controller.bounding import JointCommand, RobotState
from controller.kinematics import FootKinematics, quat_wxyz_to_matrix
from robot.constants import JOINT_NAMES, TORQUE_LIMIT, VELOCITY_LIMIT
from robot.model import MujocoIndex, build_pinocchio_model, set_joint_gains


@dataclass(frozen=True)
class ActuatorSettings:
    """The joints' actuator model.  ``ideal``: torque sources within +-33.5 N m (the paper's simulation).
    ``motor`` (conf/actuator/motor.yaml): the values there, each with its source."""

    coulomb_friction: float = 0.0  # N m, joint dry friction (A1 URDF: 0.2)
    viscous_damping: float = 0.0  # N m s/rad (A1 URDF: 0.01)
    rotor_inertia: float = 0.0  # kg m^2, reflected rotor inertia at the joint (MuJoCo armature)
    knee_speed: float | None = None  # rad/s: full torque up to here, falling linearly to 0 at max_speed
    max_speed: float = VELOCITY_LIMIT  # rad/s, no-load speed of the torque-speed line
    torque_noise: float = 0.0  # N m, standard deviation of the reported torque estimate (tauEst)
    seed: int = 0  # of the tauEst noise (the same configuration gives the same numbers)

    def __post_init__(self) -> None:
        for name in ("coulomb_friction", "viscous_damping", "rotor_inertia", "torque_noise"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if self.knee_speed is not None and not 0 < self.knee_speed < self.max_speed:
            raise ValueError(f"knee_speed must be in (0, max_speed = {self.max_speed}) rad/s, got {self.knee_speed}")


class Plant:
    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData | None = None,
        actuator: ActuatorSettings | None = None,
        belt_speed: float = 0.0,
    ) -> None:
        self.model = model
        self.data = data if data is not None else mujoco.MjData(model)
        self.index = MujocoIndex.from_model(model)
        self.actuator = actuator or ActuatorSettings()
        self.belt_speed = float(belt_speed)
        if self.belt_speed and self.index.belt_dof < 0:
            raise ValueError("a belt speed needs the treadmill scene")
        a = self.actuator
        dofs = self.index.qvel_joint
        model.dof_frictionloss[dofs] = a.coulomb_friction
        model.dof_damping[dofs] = a.viscous_damping
        model.dof_armature[dofs] = a.rotor_inertia
        self._jnt = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in JOINT_NAMES])
        self._rng = np.random.default_rng(a.seed)
        self.torque_estimate = np.zeros(12)  # what the robot reports (tauEst): applied torque + noise, N m
        self.kin = FootKinematics(build_pinocchio_model())
        ix = self.index
        self._qj, self._vj = ix.qpos_joint, ix.qvel_joint
        self._foot_geom_to_leg = {int(g): leg for leg, g in enumerate(ix.foot_geom)}
        self._ground = ix.ground_geom
        self._force6 = np.zeros(6)
        self.applied_torque = np.zeros(12)  # applied at the first physics step of the last tick, N m
        self.tick_abs_work = np.zeros(12)  # physics-rate sum |tau qd| dt of the last tick, J
        self.max_penetration = 0.0
        self.foot_force = np.zeros((4, 3))  # ground-on-foot force at the last physics step, N
        self.foot_normal_force = np.zeros(4)  # foot sensors: mean normal force over the last tick, N
        self.body_contact = ""  # a non-foot geom touching the ground at the last physics step
        assert list(self._vj) == list(range(6, 18)), "joints must follow the free joint in order"

    def start_belt(self) -> None:
        """Set the treadmill belt running at ``belt_speed`` (the robot's forward direction is +x; the
        belt surface moves towards -x)."""
        if self.index.belt_dof >= 0:
            self.data.qvel[self.index.belt_dof] = -self.belt_speed
            self.data.ctrl[self.index.belt_actuator] = -self.belt_speed

    @property
    def belt_x(self) -> float:
        """Belt displacement along x, m (0 on flat ground)."""
        return float(self.data.qpos[self.index.belt_qpos]) if self.index.belt_qpos >= 0 else 0.0

    def read_state(self, foot_contact: np.ndarray | None = None) -> RobotState:
        """The state the controller sees.  On a treadmill it is expressed in the belt's frame (positions
        minus the belt's displacement, velocities minus its velocity): the ground the feet push on."""
        d = self.data
        qpos, qvel = d.qpos, d.qvel
        q, v = self.kin.state_map.mujoco_to_pinocchio(qpos, qvel)
        self.kin.update(q, v)
        rot = quat_wxyz_to_matrix(qpos[3:7])
        state = RobotState(
            time=float(d.time),
            position=qpos[0:3].copy(),
            rotation=rot,
            quaternion=qpos[3:7].copy(),
            velocity=qvel[0:3].copy(),
            angular_velocity=rot @ qvel[3:6],
            joint_position=qpos[self._qj].copy(),
            joint_velocity=qvel[self._vj].copy(),
            foot_position=self.kin.positions.copy(),
            foot_velocity=self.kin.velocities.copy(),
            leg_jacobian=self.kin.leg_jacobians.copy(),
            com=self.kin.com.copy(),
            foot_contact=foot_contact,
        )
        if self.index.belt_dof >= 0:
            bx, bv = qpos[self.index.belt_qpos], qvel[self.index.belt_dof]
            state.position[0] -= bx
            state.com[0] -= bx
            state.foot_position[:, 0] -= bx
            state.velocity[0] -= bv
            state.foot_velocity[:, 0] -= bv
        return state

    def apply(self, cmd: JointCommand) -> None:
        d, ix = self.data, self.index
        d.ctrl[ix.act_tau] = cmd.tau_ff
        d.ctrl[ix.act_kp] = cmd.q_des
        d.ctrl[ix.act_kd] = cmd.qd_des
        set_joint_gains(self.model, ix, cmd.kp, cmd.kd)
        a = self.actuator
        if a.knee_speed is not None:
            # torque-speed line: the torque that speeds a joint up falls from 33.5 N m at knee_speed to 0
            # at max_speed; braking torque stays available
            w = d.qvel[6:18]
            avail = TORQUE_LIMIT * np.clip((a.max_speed - np.abs(w)) / (a.max_speed - a.knee_speed), 0.0, 1.0)
            hi = np.where(w > 0, avail, TORQUE_LIMIT)
            lo = np.where(w < 0, -avail, -TORQUE_LIMIT)
            self.model.jnt_actfrcrange[self._jnt, 0] = lo
            self.model.jnt_actfrcrange[self._jnt, 1] = hi

    def advance(self, control_dt: float) -> None:
        m, d = self.model, self.data
        touch = self.index.foot_touch
        work = np.zeros(12)
        normal = np.zeros(4)
        n = round(control_dt / m.opt.timestep)
        for k in range(n):
            v_pre = d.qvel[6:18].copy()
            mujoco.mj_step(m, d)
            # qfrc_actuator was computed from the pre-step state (after MuJoCo's torque clamp)
            tau = d.qfrc_actuator[6:18]
            if k == 0:
                self.applied_torque = tau.copy()
            work += np.abs(tau * v_pre)
            normal += d.sensordata[touch]
        self.tick_abs_work = work * m.opt.timestep
        # the foot sensors, with the bandwidth of the control loop: the stiff contact chatters at the
        # physics rate, so a single physics step can read zero force on a planted foot
        self.foot_normal_force = normal / n
        if d.ncon:
            self.max_penetration = max(self.max_penetration, -float(d.contact.dist[: d.ncon].min()))
        self.foot_force, self.body_contact = self.contact_forces()
        noise = self.actuator.torque_noise
        self.torque_estimate = self.applied_torque + (self._rng.normal(0.0, noise, 12) if noise else 0.0)

    def contact_forces(self) -> tuple[np.ndarray, str]:
        """(ground-on-foot force per foot (4, 3), world frame, N; the name of a non-foot geom touching
        the ground, or "") from the contacts of the last physics step."""
        m, d = self.model, self.data
        out = np.zeros((4, 3))
        body_contact = ""
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            if g1 == self._ground:
                other, sign = g2, 1.0
            elif g2 == self._ground:
                other, sign = g1, -1.0
            else:
                continue
            leg = self._foot_geom_to_leg.get(other)
            if leg is None:
                body_contact = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, other) or f"geom {other}"
                continue
            mujoco.mj_contactForce(m, d, i, self._force6)
            frame = c.frame.reshape(3, 3)
            # contact frame rows: normal from geom1 to geom2 first; force on geom2 is +f, on geom1 -f
            out[leg] += sign * (frame.T @ self._force6[:3])
        return out, body_contact
