"""The MuJoCo plant driven by the controller: state read-out, joint commands, physics sub-steps, contact
measurement.

``Plant.read_state()`` gives the controller's ``RobotState`` (ground truth, world frame) through the one
MuJoCo -> Pinocchio conversion.  ``Plant.apply(command)`` sets the joint command (feed-forward torques,
joint targets, per-joint PD gains) of the next tick; ``Plant.advance(control_dt)`` runs the physics of
one control tick, during which MuJoCo evaluates the joint PD at every physics step and clamps each
joint's total torque to +-33.5 N m.  It accumulates, per joint, the exact physics-rate absolute work
sum |tau qd| dt of the tick (the reference against which the 500 Hz energy estimate is checked),
averages the foot sensors' normal force over the steps and reads MuJoCo's contact sensors after the last
(ground reaction force per foot, another body on the ground, the deepest penetration).

The tick is one compiled call (``_physics_tick``) that calls MuJoCo's ``mj_step`` from compiled code:
the C function of the shared library the ``mujoco`` package ships, the one its bindings call, given
the ``mjModel`` and ``mjData`` structs' addresses (``tests/test_compiled.py`` checks it against the
bindings' ``mj_step`` bit for bit).  A Python loop over the physics steps cost more than the
controller's kinematics and QP together.
"""

from __future__ import annotations

import ctypes
import math
import time
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from controller.bounding import JointCommand, RobotState
from controller.compiled import S_SIZE, robot_state
from controller.kinematics import ChainKinematics
from robot.constants import JOINT_NAMES, TORQUE_LIMIT, VELOCITY_LIMIT
from robot.model import MujocoIndex, build_pinocchio_model

_jit = njit(cache=True)  # one thread runs the loop: no GIL release per call (it costs 0.05 us)


def _mujoco_library() -> ctypes.CDLL:
    """The MuJoCo shared library that the ``mujoco`` bindings ship and load (the same copy: loading it
    again returns the bindings' handle), for the compiled physics loop to call ``mj_step`` directly."""
    folder = Path(mujoco.__file__).parent
    names = (
        sorted(folder.glob("libmujoco.so*"))
        + sorted(folder.glob("libmujoco*.dylib"))
        + sorted(folder.glob("mujoco.dll"))
    )
    if not names:
        raise RuntimeError(f"the MuJoCo shared library is not in {folder} (the mujoco package's own copy)")
    lib = ctypes.CDLL(str(names[0]))
    if lib.mj_version() != mujoco.mj_version():
        raise RuntimeError(f"{names[0]} is MuJoCo {lib.mj_version()}, the bindings are {mujoco.mj_version()}")
    return lib


_MUJOCO = _mujoco_library()
_LIBC = ctypes.CDLL(None)
#: addresses of ``void mj_step(const mjModel*, mjData*)`` and of the timer of the tick's parts ``int
#: clock_gettime(clockid_t, struct timespec*)``, called from compiled code through ``_call_step`` and
#: ``_call_clock`` (an address is a plain argument: the compiled functions stay cacheable)
MJ_STEP = ctypes.cast(_MUJOCO.mj_step, ctypes.c_void_p).value
CLOCK = ctypes.cast(_LIBC.clock_gettime, ctypes.c_void_p).value
CLOCK_ID = time.CLOCK_MONOTONIC


@intrinsic
def _call_step(typingctx, fn, m, d):
    """``fn(m, d)`` for C functions ``void fn(void*, void*)`` given by address (all int64)."""

    def codegen(context, builder, signature, args):
        byte_ptr = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [byte_ptr, byte_ptr])
        f = builder.inttoptr(args[0], fnty.as_pointer())
        builder.call(f, [builder.inttoptr(args[1], byte_ptr), builder.inttoptr(args[2], byte_ptr)])
        return context.get_dummy_value()

    return types.void(types.int64, types.int64, types.int64), codegen


@intrinsic
def _call_clock(typingctx, fn, clock_id, timespec):
    """``fn(clock_id, timespec)`` for ``int clock_gettime(clockid_t, struct timespec*)`` by address."""

    def codegen(context, builder, signature, args):
        int_t = ir.IntType(32)
        byte_ptr = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(int_t, [int_t, byte_ptr])
        f = builder.inttoptr(args[0], fnty.as_pointer())
        return builder.sext(
            builder.call(f, [builder.trunc(args[1], int_t), builder.inttoptr(args[2], byte_ptr)]), ir.IntType(64)
        )

    return types.int64(types.int64, types.int64, types.int64), codegen


@_jit
def _apply_command(ctrl, gainprm, biasprm, act, command):
    """Feed-forward torques, PD targets and per-joint PD gains (``command``: ``JointCommand.vector``)
    into MuJoCo's actuators (the layout of ``robot.model.set_joint_gains``: gain kp, bias -kp q on the
    position actuator; kd, -kd qd on the velocity actuator; ``act``: (3, 12) actuator ids: torque,
    position, velocity)."""
    for j in range(12):
        a_tau, a_kp, a_kd = act[0, j], act[1, j], act[2, j]
        kp, kd = command[36 + j], command[48 + j]
        ctrl[a_tau] = command[j]
        ctrl[a_kp] = command[12 + j]
        ctrl[a_kd] = command[24 + j]
        gainprm[a_kp, 0] = kp
        biasprm[a_kp, 1] = -kp
        gainprm[a_kd, 0] = kd
        biasprm[a_kd, 2] = -kd


@_jit
def _now_ns(clock, clock_id, timing):
    """The clock's time, ns (``timing[0:2]``: its ``struct timespec``)."""
    _call_clock(clock, clock_id, timing.ctypes.data)
    return timing[0] * 1_000_000_000 + timing[1]


#: layout of the physics tick's output vector (``_physics_tick``)
A_ABS_WORK, A_NORMAL_FORCE, A_APPLIED, A_GRF = slice(0, 12), slice(12, 16), slice(16, 28), slice(28, 40)
A_BODY_CONTACTS, A_DEEPEST, A_FINITE, A_TAU_EST, A_SIZE = 40, 41, 42, slice(43, 55), 55


@_jit
def _physics_tick(
    mj_step, clock, clock_id, timed, m, d, n, timestep, command, ctrl, gainprm, biasprm, act,
    qfrc_actuator, qpos, qvel, sensordata, sensors, out, timing,
    belt_qpos, belt_dof, kin_base_mass, kin_base_lever, kin_translation, kin_rotation, kin_axis, kin_link_mass,
    kin_link_lever, kin_foot_offset, state,
):  # fmt: skip
    """One control tick of physics: the joint command (``command``, none if empty) into the actuators,
    then ``n`` MuJoCo steps (``mj_step(m, d)``, ``m`` and ``d`` the structs' addresses), then the
    read-outs, into ``out`` (the ``A_*`` layout):

    - the absolute work sum |tau qd| dt per joint, tau MuJoCo's clamped actuator torque and qd the
      joint rate the step started from; the torque applied at the tick's first step;
    - the foot sensors' mean normal force over the steps (``sensors[0:4]``: the touch sensors'
      sensordata addresses);
    - from the contact sensors of the last step (``sensors[4:8]``: per foot, found and force on the
      ground; ``sensors[8]``: robot-ground contacts; ``sensors[9]``: smallest distance): the
      ground-on-foot force per foot (world), the number of robot-ground contacts that are not a foot's,
      the deepest penetration (m, 0 without contacts); and whether qpos and qvel are finite (1 or 0);
    - the torque estimate (tauEst) without its noise: the applied torque.

    Then the controller's view of the new state into ``state`` (``controller.compiled.robot_state``
    with the ``kin_*`` arrays of ``ChainKinematics``; in the belt's frame when ``belt_qpos`` >= 0).
    Adds to ``timing[3]`` the nanoseconds spent on the state and, with ``timed`` (benchmarks), to
    ``timing[2]`` those spent inside ``mj_step`` (``timing[0:2]``: the clock's scratch)."""
    if command.shape[0]:
        _apply_command(ctrl, gainprm, biasprm, act, command)
    v_pre = qvel[6:18].copy()
    out[:] = 0.0
    for k in range(n):
        if timed:
            t0 = _now_ns(clock, clock_id, timing)
            _call_step(mj_step, m, d)
            timing[2] += _now_ns(clock, clock_id, timing) - t0
        else:
            _call_step(mj_step, m, d)
        # qfrc_actuator was computed from the pre-step state (after MuJoCo's torque clamp)
        for i in range(12):
            out[i] += abs(qfrc_actuator[6 + i] * v_pre[i])
            v_pre[i] = qvel[6 + i]
            if k == 0:
                out[16 + i] = qfrc_actuator[6 + i]
        for leg in range(4):
            out[12 + leg] += sensordata[sensors[leg]]
    for i in range(12):
        out[i] *= timestep
    feet = 0.0
    for leg in range(4):
        out[12 + leg] /= n
        adr = sensors[4 + leg]
        feet += sensordata[adr]
        for a in range(3):
            out[28 + 3 * leg + a] = -sensordata[adr + 1 + a]  # the sensor's force is the foot's on the ground
    out[A_BODY_CONTACTS] = sensordata[sensors[8]] - feet
    out[A_DEEPEST] = max(0.0, -sensordata[sensors[9]])
    finite = True
    for i in range(qpos.shape[0]):
        finite = finite and math.isfinite(qpos[i])
    for i in range(qvel.shape[0]):
        finite = finite and math.isfinite(qvel[i])
    out[A_FINITE] = 1.0 if finite else 0.0
    for i in range(12):
        out[43 + i] = out[16 + i]
    t0 = _now_ns(clock, clock_id, timing)
    belt_x = qpos[belt_qpos] if belt_qpos >= 0 else 0.0
    belt_v = qvel[belt_dof] if belt_dof >= 0 else 0.0
    robot_state(
        qpos, qvel, belt_x, belt_v, kin_base_mass, kin_base_lever, kin_translation, kin_rotation, kin_axis,
        kin_link_mass, kin_link_lever, kin_foot_offset, state,
    )  # fmt: skip
    timing[3] += _now_ns(clock, clock_id, timing) - t0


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
        self._model = model
        self._data = data if data is not None else mujoco.MjData(model)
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
        if model.opt.cone != mujoco.mjtCone.mjCONE_ELLIPTIC:
            raise ValueError("the plant reads contact forces of elliptic friction cones (robot.model's setting)")
        self.kin = ChainKinematics(build_pinocchio_model())
        ix = self.index
        self._foot_leg = np.full(model.ngeom, -1, dtype=np.int64)
        self._foot_leg[np.asarray(ix.foot_geom)] = np.arange(4)
        self._ground = int(ix.ground_geom)
        self._act = np.array([ix.act_tau, ix.act_kp, ix.act_kd], dtype=np.int64)
        # what the compiled physics tick reads and writes: the structs' addresses (``model`` and ``data``
        # are read-only attributes, so the addresses stay those of live structs), MuJoCo's arrays
        self._physics_args = (model._address, self.data._address)
        self._actuator_views = (self.data.ctrl, model.actuator_gainprm, model.actuator_biasprm, self._act)
        self._sensors = np.array([*ix.foot_touch, *ix.foot_grf, ix.robot_ground, ix.deepest], dtype=np.int64)
        d = self.data
        self._step_views = (d.qfrc_actuator, d.qpos, d.qvel, d.sensordata, self._sensors)
        self._timing = np.zeros(4, dtype=np.int64)  # clock scratch, ns in mj_step, ns in the state
        k = self.kin
        belt = (int(ix.belt_qpos), int(ix.belt_dof))
        self._state_args = (*belt, k.base_mass, k.base_lever, k.placement_translation, k.placement_rotation,
                            k.axis, k.link_mass, k.link_lever, k.foot_offset)  # fmt: skip
        #: the controller's state vector after the last tick (``controller.compiled.S_*``), None before
        self.state_vector: np.ndarray | None = None
        self._command = np.zeros(0)  # the joint command the next tick applies (none yet)
        self._timestep = float(model.opt.timestep)
        self._belt_qpos = int(ix.belt_qpos)
        self._noise = float(self.actuator.torque_noise)
        self._substeps: dict[float, int] = {}
        # benchmarks: time the MuJoCo steps and the state alone (``step_time``, ``state_time``)
        self.time_steps = False
        self.finite = True  # qpos and qvel finite after the last tick
        self.max_penetration = 0.0
        self.body_contact = ""  # a non-foot geom touching the ground at the last physics step
        #: the last tick's read-outs (``_physics_tick``'s ``A_*`` layout); the attributes below are views
        self.out = np.zeros(A_SIZE)
        assert list(ix.qvel_joint) == list(range(6, 18)), "joints must follow the free joint in order"

    @property
    def model(self) -> mujoco.MjModel:
        return self._model

    @property
    def data(self) -> mujoco.MjData:
        return self._data

    def start_belt(self) -> None:
        """Set the treadmill belt running at ``belt_speed`` (the robot's forward direction is +x; the
        belt surface moves towards -x)."""
        if self.index.belt_dof >= 0:
            self.data.qvel[self.index.belt_dof] = -self.belt_speed
            self.data.ctrl[self.index.belt_actuator] = -self.belt_speed

    @property
    def belt_x(self) -> float:
        """Belt displacement along x, m (0 on flat ground)."""
        return float(self._data.qpos[self._belt_qpos]) if self._belt_qpos >= 0 else 0.0

    def read_state(self, foot_contact: np.ndarray | None = None) -> RobotState:
        """The state the controller sees.  On a treadmill it is expressed in the belt's frame (positions
        minus the belt's displacement, velocities minus its velocity): the ground the feet push on."""
        d = self._data
        bx = bv = 0.0
        if self._belt_qpos >= 0:
            bx, bv = float(d.qpos[self._belt_qpos]), float(d.qvel[self.index.belt_dof])
        x, _ = self.kin.state(d.qpos, d.qvel, bx, bv)
        return RobotState(d.time, x, foot_contact)

    def apply(self, cmd: JointCommand) -> None:
        """The joint command of the next tick(s): ``advance`` writes it into the actuators before its
        physics steps (the plant keeps a reference to ``cmd.vector``; commands are not changed once
        made)."""
        self._command = cmd.vector
        a = self.actuator
        if a.knee_speed is not None:
            # torque-speed line: the torque that speeds a joint up falls from 33.5 N m at knee_speed to 0
            # at max_speed; braking torque stays available
            w = self.data.qvel[6:18]
            avail = TORQUE_LIMIT * np.clip((a.max_speed - np.abs(w)) / (a.max_speed - a.knee_speed), 0.0, 1.0)
            hi = np.where(w > 0, avail, TORQUE_LIMIT)
            lo = np.where(w < 0, -avail, -TORQUE_LIMIT)
            self.model.jnt_actfrcrange[self._jnt, 0] = lo
            self.model.jnt_actfrcrange[self._jnt, 1] = hi

    def advance(self, control_dt: float) -> None:
        """The physics of one control tick: the applied command, then MuJoCo's steps (one compiled call,
        ``_physics_tick``), then the contact read-out."""
        n = self._substeps.get(control_dt)
        if n is None:
            n = self._substeps[control_dt] = round(control_dt / self._timestep)
        out, state = np.empty(A_SIZE), np.empty(S_SIZE)
        start = self._data.time
        _physics_tick(
            MJ_STEP, CLOCK, CLOCK_ID, self.time_steps, *self._physics_args, n, self._timestep, self._command,
            *self._actuator_views, *self._step_views, out, self._timing, *self._state_args, state,
        )  # fmt: skip
        self.out, self.state_vector = out, state
        # MuJoCo resets the simulation (time to 0) when it meets a non-finite or huge qpos, qvel or qacc
        self.finite = out[A_FINITE] == 1.0 and self._data.time > start
        if out[A_DEEPEST] > self.max_penetration:
            self.max_penetration = float(out[A_DEEPEST])
        # another body on the ground (a failure): its name from MuJoCo's contact list
        self.body_contact = self.contact_forces()[1] if out[A_BODY_CONTACTS] > 0 else ""
        if self._noise:
            out[A_TAU_EST] += self._rng.normal(0.0, self._noise, 12)

    @property
    def step_time(self) -> float:
        """Wall time spent inside MuJoCo's steps while ``time_steps`` was set, s."""
        return float(self._timing[2]) * 1e-9

    @property
    def state_time(self) -> float:
        """Wall time spent computing ``state_vector``, s."""
        return float(self._timing[3]) * 1e-9

    @property
    def tick_abs_work(self) -> np.ndarray:
        """Physics-rate sum |tau qd| dt per joint over the last tick, J."""
        return self.out[A_ABS_WORK]

    @property
    def applied_torque(self) -> np.ndarray:
        """Joint torque applied at the first physics step of the last tick (after the limits), N m."""
        return self.out[A_APPLIED]

    @property
    def torque_estimate(self) -> np.ndarray:
        """What the robot reports (tauEst): the applied torque plus the actuator's noise, N m."""
        return self.out[A_TAU_EST]

    @property
    def foot_normal_force(self) -> np.ndarray:
        """Foot sensors: the mean normal force over the last tick's physics steps, N (4,).  With the
        bandwidth of the control loop: the stiff contact chatters at the physics rate, so a single
        physics step can read zero force on a planted foot."""
        return self.out[A_NORMAL_FORCE]

    @property
    def foot_force(self) -> np.ndarray:
        """Ground-on-foot force per foot at the last physics step, world frame, N (4, 3)."""
        return self.out[A_GRF].reshape(4, 3)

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
