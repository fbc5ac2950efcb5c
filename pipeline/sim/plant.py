"""The MuJoCo plant driven by the controller: joint commands in, physics sub-steps, what the robot
measurably did out.

``Plant.apply(tick)`` sets the joint command of the next tick (feed-forward torques, joint targets,
per-joint PD gains: the controller's ``TICK`` record); ``Plant.advance(control_dt)`` runs the physics of
one control tick through MuJoCo's ``mj_step``, during which MuJoCo evaluates the joint PD at every physics
step and clamps each joint's total torque to the actuator's envelope at the step's joint speed
(``robot.actuator``: 33.5 N m, and the motor's voltage limit when it drives the joint), with the
actuator's reflected rotor inertia (armature) and joint friction in the dynamics.  After every physics
step a compiled kernel accumulates, per joint, the exact physics-rate absolute and positive work
sum |tau qd| dt, sum max(tau qd, 0) dt (the references against which the 500 Hz energy estimates are
checked), the copper loss and the electrical energy under both regeneration policies, the foot sensors'
normal force, and sets the envelope for the next step; after the last step it reads
MuJoCo's contact sensors (ground reaction force per foot, another body on the ground, the deepest
penetration) and computes the state the controller sees next (``controller.kinematics.robot_state``).
The read-outs of a tick are one ``PHYSICS`` record.

MuJoCo is called through its Python bindings only, so its errors stay errors: a fatal error raises
``mujoco.FatalError``, which the run loop turns into a failed run with its reason.
"""

from __future__ import annotations

import math
import time

import mujoco
import numpy as np
from numba import njit

from controller.kinematics import STATE, ChainKinematics, robot_state
from robot.actuator import ActuatorSettings, electrical_power, torque_bounds
from robot.constants import JOINT_NAMES
from robot.model import MujocoIndex, build_pinocchio_model

_jit = njit(cache=True)

#: what one control tick of physics did (``Plant.advance``), SI units
PHYSICS = np.dtype(
    [
        ("abs_work", "f8", 12),  # sum over the physics steps of |tau qd| dt per joint, J
        ("positive_work", "f8", 12),  # ... of max(tau qd, 0) dt per joint, J
        ("copper_loss", "f8", 12),  # ... of the motor's copper loss R (tau / (K_t N))^2 dt per joint, J
        # electrical energy the battery pays (robot.actuator): no regeneration, a shared bus, J
        ("electrical", "f8", 2),
        ("applied_torque", "f8", 12),  # joint torque applied at the tick's first physics step, N m
        ("tau_est", "f8", 12),  # what the robot reports (tauEst): the applied torque plus noise, N m
        ("torque_demand", "f8", 12),  # largest |tau| the joint's actuators asked for (before the clamp), N m
        ("joint_speed", "f8", 12),  # largest |qd| after any physics step of the tick, rad/s
        ("foot_normal_force", "f8", 4),  # foot sensors: mean normal force over the physics steps, N
        ("grf", "f8", (4, 3)),  # ground-on-foot force per foot, mean over the physics steps, world, N
        ("contact_steps", "i8", 4),  # bit k set: the foot's normal force was above the threshold in step k
        ("body_contacts", "f8"),  # robot-ground contacts that are not a foot's, at the last step
        ("deepest", "f8"),  # deepest penetration at the last step, m (0 without contacts)
        ("finite", "u1"),  # qpos and qvel finite after the tick
    ]
)

#: where the per-step kernels find what they read (``Plant``): sensordata addresses, actuator ids, the
#: contact threshold
SENSORS = np.dtype(
    [
        ("touch", "i8", 4),  # foot touch sensors (normal force)
        ("grf", "i8", 4),  # foot-ground contact sensors: found, then the force on the ground (x, y, z)
        ("robot_ground", "i8"),  # how many robot-ground contacts
        ("deepest", "i8"),  # the smallest contact distance
        ("joint_actuators", "i8", (12, 3)),  # each joint's torque, position and velocity actuators
        ("threshold", "f8"),  # N: a foot with more normal force is in contact
        ("copper", "f8"),  # W/(N m)^2: the motors' copper loss per squared joint torque
        ("envelope", "f8", 4),  # the torque envelope (robot.actuator.ActuatorSettings.envelope)
    ]
)


@_jit
def write_command(
    tick: np.ndarray, ctrl: np.ndarray, gainprm: np.ndarray, biasprm: np.ndarray, act: np.ndarray
) -> None:
    """The joint command of ``tick`` (a ``controller.bounding.TICK`` record) into MuJoCo's actuators: per
    joint, the feed-forward torque, the position servo (gain kp, bias -kp q, ctrl q_des) and the velocity
    servo (gain kd, bias -kd qd, ctrl qd_des), as ``robot.model.set_joint_gains`` lays them out.
    ``act`` (3, 12): the actuator ids (torque, position, velocity)."""
    c = tick[0]
    for j in range(12):
        a_tau, a_kp, a_kd = act[0, j], act[1, j], act[2, j]
        kp, kd = c.kp[j], c.kd[j]
        ctrl[a_tau] = c.tau_ff[j]
        ctrl[a_kp] = c.q_des[j]
        ctrl[a_kd] = c.qd_des[j]
        gainprm[a_kp, 0] = kp
        biasprm[a_kp, 1] = -kp
        gainprm[a_kd, 0] = kd
        biasprm[a_kd, 2] = -kd


@_jit
def after_step(
    physics: np.ndarray,
    step: int,
    qfrc_actuator: np.ndarray,
    actuator_force: np.ndarray,
    qvel: np.ndarray,
    rates: np.ndarray,
    sensordata: np.ndarray,
    sensors: np.ndarray,
    torque_range: np.ndarray,
    joints: np.ndarray,
) -> None:
    """Accounting of physics step ``step`` of a tick: per joint the mechanical power tau qd (its absolute
    value and positive part), the copper loss and the electrical power (``robot.actuator``), with tau the
    step's clamped actuator torque (``qfrc_actuator``, computed from the state the step started from) and
    qd the rate it started from (``rates``, then set to the new ``qvel``); the torque the joint's actuators
    asked for before the clamp (``actuator_force`` summed); the joint speeds the step ended with; the
    applied torque of the first step; the foot touch sensors' normal force and contact, the contact
    sensors' force.  Then the torque envelope at the new joint speeds into MuJoCo's per-joint actuator
    force range (``torque_range``, rows ``joints``), which clamps the next step's torques."""
    p, c = physics[0], sensors[0]
    first = step == 0
    tau = qfrc_actuator[6:18]
    none, bus, _ = electrical_power(tau, rates, c.copper)
    p.electrical[0] = none if first else p.electrical[0] + none
    p.electrical[1] = bus if first else p.electrical[1] + bus
    for i in range(12):
        power = tau[i] * rates[i]
        work, positive, copper = abs(power), max(power, 0.0), c.copper * tau[i] * tau[i]
        p.abs_work[i] = work if first else p.abs_work[i] + work
        p.positive_work[i] = positive if first else p.positive_work[i] + positive
        p.copper_loss[i] = copper if first else p.copper_loss[i] + copper
        rates[i] = qvel[6 + i]
        speed = abs(qvel[6 + i])
        a = c.joint_actuators[i]
        demand = abs(actuator_force[a[0]] + actuator_force[a[1]] + actuator_force[a[2]])
        if first:
            p.applied_torque[i] = qfrc_actuator[6 + i]
            p.joint_speed[i], p.torque_demand[i] = speed, demand
        else:
            p.joint_speed[i] = max(p.joint_speed[i], speed)
            p.torque_demand[i] = max(p.torque_demand[i], demand)
    for leg in range(4):
        force = sensordata[c.touch[leg]]
        p.foot_normal_force[leg] = force if first else p.foot_normal_force[leg] + force
        bit = (1 << step) if force > c.threshold else 0
        p.contact_steps[leg] = bit if first else p.contact_steps[leg] | bit
        adr = c.grf[leg]
        for k in range(3):
            f = -sensordata[adr + 1 + k]  # the sensor's force is the foot's on the ground
            p.grf[leg, k] = f if first else p.grf[leg, k] + f
    torque_bounds(c.envelope, rates, torque_range, joints)


@_jit
def end_tick(
    physics: np.ndarray,
    steps: int,
    timestep: float,
    sensordata: np.ndarray,
    sensors: np.ndarray,
    qpos: np.ndarray,
    qvel: np.ndarray,
) -> None:
    """The tick's read-outs after its ``steps`` physics steps of ``timestep`` s: work in J, the mean foot
    forces, and from the contact sensors of the last step the contacts of other bodies and the deepest
    penetration; whether qpos and qvel are finite."""
    p, c = physics[0], sensors[0]
    for i in range(12):
        p.abs_work[i] *= timestep
        p.positive_work[i] *= timestep
        p.copper_loss[i] *= timestep
    p.electrical[0] *= timestep
    p.electrical[1] *= timestep
    feet = 0.0
    for leg in range(4):
        p.foot_normal_force[leg] /= steps
        feet += sensordata[c.grf[leg]]
        for k in range(3):
            p.grf[leg, k] /= steps
    p.body_contacts = sensordata[c.robot_ground] - feet
    p.deepest = max(0.0, -sensordata[c.deepest])
    finite = True
    for i in range(qpos.shape[0]):
        finite = finite and math.isfinite(qpos[i])
    for i in range(qvel.shape[0]):
        finite = finite and math.isfinite(qvel[i])
    p.finite = 1 if finite else 0
    for i in range(12):
        p.tau_est[i] = p.applied_torque[i]


class Plant:
    """The A1 in MuJoCo as the controller drives it (module docstring)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData | None = None,
        actuator: ActuatorSettings | None = None,
        belt_speed: float = 0.0,
        contact_threshold: float = 1.0,
    ) -> None:
        """``contact_threshold``: the normal force (N) above which a foot counts as on the ground in a
        physics step (``PHYSICS.contact_steps``)."""
        self._model = model
        self._data = data if data is not None else mujoco.MjData(model)
        self.index = ix = MujocoIndex.from_model(model)
        self.actuator = a = actuator or ActuatorSettings()
        self.belt_speed = float(belt_speed)
        if self.belt_speed and ix.belt_dof < 0:
            raise ValueError("a belt speed needs the treadmill scene")
        dofs = ix.qvel_joint
        model.dof_frictionloss[dofs] = a.coulomb_friction
        model.dof_damping[dofs] = a.viscous_damping
        model.dof_armature[dofs] = a.armature
        if list(ix.qvel_joint) != list(range(6, 18)):
            raise ValueError("the plant expects the 12 joints right after the free joint, in project order")
        if model.opt.cone != mujoco.mjtCone.mjCONE_ELLIPTIC:
            raise ValueError("the plant reads contact forces of elliptic friction cones (robot.model's setting)")
        self._jnt = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in JOINT_NAMES])
        self._rng = np.random.default_rng(a.seed)
        self.kin = ChainKinematics(build_pinocchio_model())
        self._act = np.array([ix.act_tau, ix.act_kp, ix.act_kd], dtype=np.int64)
        self._sensors = np.zeros(1, SENSORS)
        c = self._sensors[0]
        c["touch"], c["grf"], c["robot_ground"], c["deepest"] = ix.foot_touch, ix.foot_grf, ix.robot_ground, ix.deepest
        c["joint_actuators"], c["threshold"] = self._act.T, contact_threshold
        c["copper"], c["envelope"] = a.copper_coefficient, a.envelope()
        # the envelope at the start state: the first step's torques are clamped like every later one's
        torque_bounds(c["envelope"], self._data.qvel[6:18].copy(), model.jnt_actfrcrange, self._jnt)
        self._foot_leg = {int(g): leg for leg, g in enumerate(ix.foot_geom)}
        self._rates = np.zeros(12)
        self._joint_rates = self._data.qvel[6:18]  # a view of MuJoCo's joint velocities
        self._timestep = float(model.opt.timestep)
        self._belt_qpos, self._belt_dof = int(ix.belt_qpos), int(ix.belt_dof)
        self._noise = float(a.torque_noise)
        self._command: np.ndarray | None = None  # the joint command the next tick applies (none yet)
        #: time the MuJoCo steps (benchmarks): ``step_time``
        self.time_steps = False
        self.step_time = 0.0  # s inside mj_step while ``time_steps`` was set
        self.state_time = 0.0  # s computing ``state`` while ``time_steps`` was set
        self.finite = True  # qpos and qvel finite after the last tick
        self.max_penetration = 0.0
        self.body_contact = ""  # a non-foot geom touching the ground at the last physics step
        # two records each, written in turn: a tick's read-outs and state stay valid through the next tick.
        # Each record an array of its own: a view at an odd offset of a two-record array would put its
        # floats off their 8-byte alignment, where BLAS takes other code paths (other roundings) than for
        # the same numbers in an array of their own, such as a warm start's unpickled copy
        self._buffers = tuple((np.zeros(1, PHYSICS), np.zeros(1, STATE)) for _ in range(2))
        self._turn = 0
        #: the last tick's read-outs (a ``PHYSICS`` record; valid until the tick after next)
        self.physics = np.zeros(1, PHYSICS)
        #: the controller's view of the state after the last tick (a ``STATE`` record), None before
        self.state: np.ndarray | None = None

    def __getstate__(self) -> dict:
        """Picklable (a warm start): MuJoCo's data as its full integration state (``mj_getState``), which
        is all that its next step reads; the rest of MjData is scratch, recomputed by that step."""
        state = self.__dict__.copy()
        sig = mujoco.mjtState.mjSTATE_INTEGRATION
        saved = np.empty(mujoco.mj_stateSize(self._model, sig))
        mujoco.mj_getState(self._model, self._data, saved, sig)
        state["_data"] = saved
        del state["_joint_rates"]
        return state

    def __setstate__(self, state: dict) -> None:
        """Unpickled: a new MjData set to the saved integration state, the joint-rate view into it."""
        self.__dict__.update(state)
        data = mujoco.MjData(self._model)
        mujoco.mj_setState(self._model, data, state["_data"], mujoco.mjtState.mjSTATE_INTEGRATION)
        self._data = data
        self._joint_rates = data.qvel[6:18]

    @property
    def model(self) -> mujoco.MjModel:
        return self._model

    @property
    def data(self) -> mujoco.MjData:
        return self._data

    def start_belt(self) -> None:
        """Set the treadmill belt running at ``belt_speed`` (the robot's forward direction is +x; the
        belt surface moves towards -x)."""
        if self._belt_dof >= 0:
            self.data.qvel[self._belt_dof] = -self.belt_speed
            self.data.ctrl[self.index.belt_actuator] = -self.belt_speed

    @property
    def belt_x(self) -> float:
        """Belt displacement along x, m (0 on flat ground)."""
        return float(self._data.qpos[self._belt_qpos]) if self._belt_qpos >= 0 else 0.0

    def _belt(self) -> tuple[float, float]:
        d = self._data
        if self._belt_qpos < 0:
            return 0.0, 0.0
        return float(d.qpos[self._belt_qpos]), float(d.qvel[self._belt_dof])

    def read_state(self) -> np.ndarray:
        """The state the controller sees now (a ``STATE`` record; its foot contacts unknown).  On a
        treadmill it is expressed in the belt's frame (positions minus the belt's displacement, velocities
        minus its velocity): the ground the feet push on."""
        d = self._data
        state, _ = self.kin.state(d.qpos, d.qvel, *self._belt(), time=d.time)
        return state

    def apply(self, tick: np.ndarray) -> None:
        """The joint command of the next tick(s) (a ``TICK`` record; the plant keeps a reference, and
        commands are not changed once made)."""
        self._command = tick

    def push(self, fx: float, fy: float) -> None:
        """A force (N, world x and y) on the trunk at its centre of mass from the next physics step on,
        until changed (MuJoCo's ``xfrc_applied``, part of the state a warm start carries)."""
        self._data.xfrc_applied[self.index.trunk_body, :2] = (fx, fy)

    def advance(self, control_dt: float) -> None:
        """The physics of one control tick: the applied command into the actuators, MuJoCo's steps with
        the per-step accounting, the read-outs and the next state.  Raises ``mujoco.FatalError`` on a
        MuJoCo error."""
        m, d = self._model, self._data
        n = round(control_dt / self._timestep)
        physics, state = self._buffers[self._turn]
        self._turn = 1 - self._turn
        if self._command is not None:
            write_command(self._command, d.ctrl, m.actuator_gainprm, m.actuator_biasprm, self._act)
        rates, qfrc, force, qvel, sensordata = self._rates, d.qfrc_actuator, d.actuator_force, d.qvel, d.sensordata
        sensors, frc_range, joints = self._sensors, m.jnt_actfrcrange, self._jnt
        np.copyto(rates, self._joint_rates)
        start = d.time
        timed = self.time_steps
        perf = time.perf_counter
        for k in range(n):
            if timed:
                t0 = perf()
                mujoco.mj_step(m, d)
                self.step_time += perf() - t0
            else:
                mujoco.mj_step(m, d)
            after_step(physics, k, qfrc, force, qvel, rates, sensordata, sensors, frc_range, joints)
        end_tick(physics, n, self._timestep, sensordata, sensors, d.qpos, d.qvel)
        if timed:
            t0 = perf()
        robot_state(d.qpos, d.qvel, *self._belt(), self.kin.record, state, d.time)
        if timed:
            self.state_time += perf() - t0
        self.physics, self.state = physics, state
        p = physics[0]
        # MuJoCo resets the simulation (time to 0) when it meets a non-finite or huge qpos, qvel or qacc
        self.finite = bool(p["finite"]) and d.time > start
        if p["deepest"] > self.max_penetration:
            self.max_penetration = float(p["deepest"])
        # another body on the ground (a failure): its name from MuJoCo's contact list
        self.body_contact = self._body_on_ground() if p["body_contacts"] > 0 else ""
        if self._noise:
            p["tau_est"] += self._rng.normal(0.0, self._noise, 12)

    def _body_on_ground(self) -> str:
        """The names of the robot geoms other than the feet touching the ground at the last physics step
        (in MuJoCo's contact order, joined by " and ")."""
        m, d = self._model, self._data
        ground = int(self.index.ground_geom)
        names = []
        for i in range(d.ncon):
            g1, g2 = int(d.contact.geom[i, 0]), int(d.contact.geom[i, 1])
            other = g2 if g1 == ground else (g1 if g2 == ground else -1)
            if other >= 0 and other not in self._foot_leg:
                name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, other) or f"geom {other}"
                if name not in names:
                    names.append(name)
        return " and ".join(names)

    def contact_forces(self, data: mujoco.MjData | None = None) -> np.ndarray:
        """Ground-on-foot force per foot (4, 3), world frame, N, in ``data`` (default: the plant's, after
        its last physics step), from MuJoCo's contact list (``mj_contactForce``): the reference the
        contact sensors are tested against."""
        m, d = self._model, (self._data if data is None else data)
        out = np.zeros((4, 3))
        ground = int(self.index.ground_geom)
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            if ground not in (g1, g2):
                continue
            other = g2 if g1 == ground else g1
            leg = self._foot_leg.get(other)
            if leg is None:
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            # contact frame rows: normal from geom1 to geom2 first; the force on geom2 is +f
            world = c.frame.reshape(3, 3).T @ f6[:3]
            out[leg] += world if other == g2 else -world
        return out
