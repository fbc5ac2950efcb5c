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

import math
import time
from dataclasses import dataclass

import mujoco
import numpy as np
from numba import njit

from controller.bounding import JointCommand, RobotState
from controller.kinematics import ChainKinematics
from robot.constants import JOINT_NAMES, TORQUE_LIMIT, VELOCITY_LIMIT
from robot.model import MujocoIndex, build_pinocchio_model

_jit = njit(cache=True, nogil=True)


@_jit
def _apply_command(ctrl, gainprm, biasprm, act_tau, act_kp, act_kd, command):
    """Feed-forward torques, PD targets and per-joint PD gains (``command``: ``JointCommand.vector``)
    into MuJoCo's actuators (the layout of ``robot.model.set_joint_gains``: gain kp, bias -kp q on the
    position actuator; kd, -kd qd on the velocity actuator)."""
    tau_ff, q_des, qd_des, kp, kd = command[0:12], command[12:24], command[24:36], command[36:48], command[48:60]
    for j in range(12):
        ctrl[act_tau[j]] = tau_ff[j]
        ctrl[act_kp[j]] = q_des[j]
        ctrl[act_kd[j]] = qd_des[j]
        gainprm[act_kp[j], 0] = kp[j]
        biasprm[act_kp[j], 1] = -kp[j]
        gainprm[act_kd[j], 0] = kd[j]
        biasprm[act_kd[j], 2] = -kd[j]


@_jit
def _after_substep(qfrc_actuator, qvel, v_pre, acc, sensordata, touch, first):
    """Accumulate one physics step into ``acc``: |tau qd| per joint (0:12) with qd from before the step
    (``v_pre``), the foot sensors' normal force (12:16); the applied torque of the tick's ``first`` step
    (16:28).  Then keep this step's joint rates in ``v_pre`` for the next one."""
    for i in range(12):
        acc[i] += abs(qfrc_actuator[6 + i] * v_pre[i])
        v_pre[i] = qvel[6 + i]
        if first:
            acc[16 + i] = qfrc_actuator[6 + i]
    for leg in range(4):
        acc[12 + leg] += sensordata[touch[leg]]


@_jit
def _contacts(ncon, geom, frame, efc_address, dim, dist, efc_force, ground, foot_leg, qpos, qvel, out):
    """Ground-on-foot force per foot (``out`` (4, 3), world) from the contacts of the last physics step
    (MuJoCo's elliptic cones: the constraint force of a contact is its contact-frame force, normal
    first, as ``mj_contactForce`` gives it).  Returns (a non-foot geom touching the ground or -1, the
    deepest penetration (m, 0 without contacts), whether qpos and qvel are finite)."""
    out[:, :] = 0.0
    body_geom = -1
    deepest = 0.0
    for i in range(ncon):
        deepest = max(deepest, -dist[i])
        g1, g2 = geom[i, 0], geom[i, 1]
        if g1 == ground:
            other, sign = g2, 1.0
        elif g2 == ground:
            other, sign = g1, -1.0
        else:
            continue
        leg = foot_leg[other]
        if leg < 0:
            body_geom = other
            continue
        adr = efc_address[i]
        if adr < 0:
            continue
        # contact frame rows: normal from geom1 to geom2 first; force on geom2 is +f, on geom1 -f
        for k in range(min(dim[i], 3)):
            f = sign * efc_force[adr + k]
            for a in range(3):
                out[leg, a] += f * frame[i, 3 * k + a]
    finite = True
    for i in range(qpos.shape[0]):
        finite = finite and math.isfinite(qpos[i])
    for i in range(qvel.shape[0]):
        finite = finite and math.isfinite(qvel[i])
    return body_geom, deepest, finite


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
        if model.opt.cone != mujoco.mjtCone.mjCONE_ELLIPTIC:
            raise ValueError("the plant reads contact forces of elliptic friction cones (robot.model's setting)")
        self.kin = ChainKinematics(build_pinocchio_model())
        ix = self.index
        self._qj, self._vj = ix.qpos_joint, ix.qvel_joint
        self._foot_leg = np.full(model.ngeom, -1, dtype=np.int64)
        self._foot_leg[np.asarray(ix.foot_geom)] = np.arange(4)
        self._ground = int(ix.ground_geom)
        self._touch = np.asarray(ix.foot_touch, dtype=np.int64)
        self._act = tuple(np.asarray(a, dtype=np.int64) for a in (ix.act_tau, ix.act_kp, ix.act_kd))
        self._v_pre = np.zeros(12)
        # MuJoCo's arrays of the plant's data, as views kept for the physics loop
        self._views = (self.data.qfrc_actuator, self.data.qvel, self.data.sensordata, self._v_pre, self._touch)
        self._actuator_views = (self.data.ctrl, model.actuator_gainprm, model.actuator_biasprm)
        self._timestep = float(model.opt.timestep)
        self._substeps: dict[float, int] = {}
        # benchmarks: time the MuJoCo steps alone (wall s in ``step_time``)
        self.time_steps = False
        self.step_time = 0.0
        self.finite = True  # qpos and qvel finite after the last tick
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
        bx = bv = 0.0
        if self.index.belt_dof >= 0:
            bx, bv = float(d.qpos[self.index.belt_qpos]), float(d.qvel[self.index.belt_dof])
        x, _ = self.kin.state(d.qpos, d.qvel, bx, bv)
        return RobotState(float(d.time), x, foot_contact)

    def apply(self, cmd: JointCommand) -> None:
        d = self.data
        _apply_command(*self._actuator_views, *self._act, cmd.vector)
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
        n = self._substeps.get(control_dt)
        if n is None:
            n = self._substeps[control_dt] = round(control_dt / self._timestep)
        acc = np.zeros(28)
        qfrc, qvel, sensordata, v_pre, touch = self._views
        step, after = mujoco.mj_step, _after_substep
        v_pre[:] = qvel[6:18]
        if self.time_steps:
            perf = time.perf_counter
            for k in range(n):
                t0 = perf()
                step(m, d)
                self.step_time += perf() - t0
                after(qfrc, qvel, v_pre, acc, sensordata, touch, k == 0)
        else:
            for k in range(n):
                step(m, d)
                # qfrc_actuator was computed from the pre-step state (after MuJoCo's torque clamp)
                after(qfrc, qvel, v_pre, acc, sensordata, touch, k == 0)
        acc[0:12] *= self._timestep
        # the foot sensors, with the bandwidth of the control loop: the stiff contact chatters at the
        # physics rate, so a single physics step can read zero force on a planted foot
        acc[12:16] /= n
        self.tick_abs_work, self.foot_normal_force, self.applied_torque = acc[0:12], acc[12:16], acc[16:28]
        self.foot_force, self.body_contact, deepest, self.finite = self.contact_forces()
        if deepest > self.max_penetration:
            self.max_penetration = deepest
        noise = self.actuator.torque_noise
        applied = self.applied_torque
        self.torque_estimate = applied + self._rng.normal(0.0, noise, 12) if noise else applied

    def contact_forces(self) -> tuple[np.ndarray, str, float, bool]:
        """(ground-on-foot force per foot (4, 3), world frame, N; the name of a non-foot geom touching
        the ground, or ""; the deepest penetration, m; whether the state is finite) after the last
        physics step."""
        m, d = self.model, self.data
        out = np.zeros((4, 3))
        c = d.contact
        body, deepest, finite = _contacts(
            d.ncon,
            c.geom,
            c.frame,
            c.efc_address,
            c.dim,
            c.dist,
            d.efc_force,
            self._ground,
            self._foot_leg,
            d.qpos,
            d.qvel,
            out,
        )
        name = ""
        if body >= 0:
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, body) or f"geom {body}"
        return out, name, deepest, finite
