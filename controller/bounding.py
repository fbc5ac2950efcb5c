"""The paper's bounding controller (section II.C): gait schedule -> SLIP hip reference -> single-rigid-body
force QP -> swing legs -> joint commands.  Pure code: the plant and its loop live in ``pipeline``.

One control tick (``BoundingController.step``), in named phases:

1. gait phase: scheduled contact and phase of each leg on the simulation clock (``PeriodicGait``);
2. references: the stance pair's hip centre follows paper eq. 2 in height and the commanded speed
   forward (hip targets integrate the command); the pitch reference;
3. desired wrench of the stance pair and the force QP (paper eq. 4) over the scheduled stance feet;
4. swing legs: cycloid to a Raibert foothold, Cartesian PD force plus joint targets by IK;
5. joint commands: stance tau = -J^T lam (lam = ground-on-foot force) with the authors' tanh force ramp,
   swing tau = J^T f_swing, joint PD targets and per-joint gains (evaluated by the plant at the physics
   rate).

Two laws give the desired wrench of step 3 (``ControllerParams.stance_law``):

* ``"impulse"`` (default): built at force level.  Vertical: a planned impulse profile per stance that
  carries the stride's weight (``ImpulsePlan``), plus the stance hip's PD on paper eq. 2.  Forward: the
  speed PD, and the pitch PD through the horizontal force.  Moment: the one the pair's feet produce with
  that force (so the QP is asked for a wrench two feet can give), plus roll and yaw PD.
* ``"authors"``: the authors' PD laws on the trunk accelerations, b_d = [m (a - g); R I R^T alpha].  At
  the paper's default gait (gamma = 0.22) it cannot carry the weight in MuJoCo: the trunk drops below
  0.15 m within 0.3 s of bounding (see docs/deviations.md).

Frames: world (x forward, y left, z up) unless a name says body.  Forces and moments of the single rigid
body are about the whole-body centre of mass (the authors used the trunk origin).  Heights of the SLIP law
are above the foot-centre plane (``foot_plane_height`` above the world origin: the foot radius on flat
ground).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from controller import compiled
from controller.compiled import rotation_log
from controller.gait import PeriodicGait
from controller.qp import ForceQP, QPWeights
from controller.reference import (
    ImpulsePlan,
    PitchReference,
    SlipCoefficients,
    com_reference_from_hip,
    hip_height_reference,
)
from controller.swing import SwingParameters
from robot.constants import (
    ABDUCTION_OFFSET,
    CALF_LENGTH,
    FOOT_RADIUS,
    HIP_OFFSETS,
    HIP_X,
    LEG_SIDE,
    THIGH_LENGTH,
    TOTAL_MASS,
)

#: Nominal foot positions in the trunk frame, x-y (controller.md section 4: (+-0.1805, +-0.1308)).
NOMINAL_FEET_XY = HIP_OFFSETS[:, :2] + np.array([[0.0, 0.0838 * s] for s in LEG_SIDE])
#: Hip centres (midpoint of a pair's hip joints) in the trunk frame, m.
HIP_CENTRE_BODY = {"front": np.array([HIP_X, 0.0, 0.0]), "rear": np.array([-HIP_X, 0.0, 0.0])}
PAIRS = {"front": (0, 1), "rear": (2, 3)}
STANCE_LAWS = ("impulse", "authors")
#: the stance set (FR, FL, RR, RL) of each contact bit mask (bit ``leg`` set: in stance)
STANCE_SETS = tuple(tuple(bool(m >> leg & 1) for leg in range(4)) for m in range(16))
_NO_FORCES = np.zeros((4, 3))  # the QP's forces in flight (read only)


@dataclass(frozen=True)
class StanceGains:
    """Task-space PD gains of one stance case (x, y, z): COM position/velocity, orientation/rate."""

    kp_position: tuple[float, float, float]
    kd_position: tuple[float, float, float]
    kp_orientation: tuple[float, float, float]
    kd_orientation: tuple[float, float, float]


#: The authors' simulation gain schedule (controller.md section 2.5, counter > 2000 rows).
EARLY_STANCE = StanceGains((70, 70, 70), (20, 20, 20), (400, 100, 400), (50, 10, 50))
FRONT_LATE_STANCE = StanceGains((150, 70, 200), (20, 20, 30), (400, 800, 400), (50, 50, 50))
REAR_LATE_STANCE = StanceGains((70, 70, 70), (20, 20, 20), (400, 800, 400), (50, 50, 50))


@dataclass(frozen=True)
class ControllerParams:
    """Every number of the controller.  Defaults: the authors' values (controller.md) except where a
    comment says otherwise; each exception is in docs/deviations.md."""

    mass: float = TOTAL_MASS  # SRB mass, kg: the simulated model's (authors: 13.4)
    inertia: tuple[float, float, float] = (0.132, 0.3475, 0.3775)  # SRB inertia, body frame, kg m^2
    qp: QPWeights = field(default_factory=QPWeights)
    slip: SlipCoefficients = field(default_factory=SlipCoefficients)
    pitch: PitchReference = field(default_factory=PitchReference)
    swing: SwingParameters = field(default_factory=SwingParameters)
    stance_law: str = "impulse"
    early_stance: StanceGains = EARLY_STANCE
    front_late_stance: StanceGains = FRONT_LATE_STANCE
    rear_late_stance: StanceGains = REAR_LATE_STANCE
    late_stance_phase: float = 0.39  # stance phase after which the "late" gains apply
    linear_acceleration_limit: tuple[float, float, float] = (70.0, 50.0, 90.0)  # m/s^2
    angular_acceleration_limit: tuple[float, float, float] = (160.0, 660.0, 160.0)  # rad/s^2
    hip_x_window: tuple[float, float] = (0.05, 0.01)  # hip target within +-(c0 + c1 v) m of measured
    hip_y_window: float = 0.05  # m
    velocity_window: tuple[float, float] = (1.9, 0.2)  # authors' law: v_des within +-(x, y) m/s of v
    force_ramp: float = 5.0  # stance forces times tanh(c * stance fraction); 0 disables
    swing_kp_cartesian: float = 400.0  # N/m
    swing_kd_cartesian: float = 10.0  # N s/m
    swing_joint_kp: tuple[float, float, float] = (70.0, 100.0, 90.0)  # N m/rad (hip, thigh, calf)
    swing_joint_kd: tuple[float, float, float] = (5.0, 5.0, 5.0)  # N m s/rad
    stance_joint_kp: float = 0.8  # N m/rad
    stance_joint_kd: float = 0.8  # N m s/rad
    hip_height_feedforward: bool = True  # feed eq. 2's dz/dt into the hip's desired velocity
    # Early touchdown (not in the authors' code): a swing foot that its sensor finds on the ground after
    # this swing phase stops swinging and waits for its scheduled stance with the stance joint gains,
    # instead of being pulled back up by the swing PD (which made it bounce).  None disables.
    early_contact_phase: float | None = 0.75
    # Impulse law.  Shape of the stance force profile, sin^p: p = 0.5 peaks at 1.31 times the mean (a
    # half sine: 1.57), which keeps the A1's knees under 33.5 N m at the paper's short stances.
    impulse_profile_exponent: float = 0.5
    # Fraction c of the planned vertical forces' pitching moment the trunk follows (ImpulsePlan); the
    # rest is cancelled with horizontal force.  1 lets the torso rotate freely, as the paper says.
    pitch_freedom: float = 1.0
    # ... but the planned peak-to-peak pitch stays within this (rad): the free oscillation grows as T^2,
    # and at T = 0.3 s it already swung the legs into the ground.  None: no limit.
    max_pitch_amplitude: float | None = 0.45
    # A pitch error (pitch_ref - pitch) moves share_gain per rad of the stride's weight impulse from
    # the front pair to the rear pair (nose-up error loads the rear), at most share_max.
    share_gain: float = 1.5
    share_max: float = 0.3
    # Pitch PD through the horizontal force, rad/s^2 per rad and per rad/s (force = (I / h) alpha).
    pitch_force_kp: float = 100.0
    pitch_force_kd: float = 10.0

    def __post_init__(self) -> None:
        if self.stance_law not in STANCE_LAWS:
            raise ValueError(f"stance_law must be one of {STANCE_LAWS}, got {self.stance_law!r}")
        if not self.mass > 0.0:
            raise ValueError(f"mass must be > 0 kg, got {self.mass}")
        if not 0.0 <= self.pitch_freedom <= 1.0:
            raise ValueError(f"pitch_freedom must be in [0, 1], got {self.pitch_freedom}")
        if not 0.0 < self.impulse_profile_exponent <= 2.0:
            raise ValueError(f"impulse_profile_exponent must be in (0, 2], got {self.impulse_profile_exponent}")
        if self.early_contact_phase is not None and not 0.0 <= self.early_contact_phase <= 1.0:
            raise ValueError(f"early_contact_phase must be in [0, 1] or None, got {self.early_contact_phase}")


def _view(part: slice, shape: tuple[int, ...], doc: str) -> property:
    if len(shape) == 1:
        return property(lambda self: self.vector[part], doc=doc)
    return property(lambda self: self.vector[part].reshape(shape), doc=doc)


class RobotState:
    """What the controller sees each tick (ground truth by default).  World frame unless noted.

    The quantities are views of one vector, ``vector``, in the ``controller.compiled.S_*`` layout (what
    ``ChainKinematics.state`` fills), which the compiled kernels read directly."""

    __slots__ = ("time", "vector", "foot_contact")

    def __init__(self, time: float, vector: np.ndarray, foot_contact: np.ndarray | None = None) -> None:
        self.time = time  # s
        self.vector = vector
        self.foot_contact = foot_contact  # (4,) bool, the foot sensors (None: not available)

    position = _view(compiled.S_POSITION, (3,), "trunk origin, m")
    rotation = _view(compiled.S_ROTATION, (3, 3), "trunk to world")
    quaternion = _view(compiled.S_QUATERNION, (4,), "the same rotation, (w, x, y, z)")
    velocity = _view(compiled.S_VELOCITY, (3,), "trunk origin, m/s")
    angular_velocity = _view(compiled.S_OMEGA, (3,), "rad/s, world frame")
    joint_position = _view(compiled.S_JOINT_POSITION, (12,), "rad")
    joint_velocity = _view(compiled.S_JOINT_VELOCITY, (12,), "rad/s")
    foot_position = _view(compiled.S_FOOT_POSITION, (4, 3), "foot-sphere centres, m")
    foot_velocity = _view(compiled.S_FOOT_VELOCITY, (4, 3), "m/s")
    leg_jacobian = _view(compiled.S_LEG_JACOBIAN, (4, 3, 3), "d foot / d leg joints, world-aligned")
    com = _view(compiled.S_COM, (3,), "whole-body centre of mass, m")


class JointCommand:
    """Per-joint command for the plant's joint controller:
    tau = tau_ff + kp (q_des - q) + kd (qd_des - qd), all (12,), project joint order.

    Stored as one vector (``vector``: tau_ff, q_des, qd_des, kp, kd, 12 each); the fields are views."""

    __slots__ = ("vector",)

    def __init__(self, tau_ff, q_des, qd_des, kp, kd) -> None:  # each (12,), or broadcast to it
        self.vector = np.empty(60)
        for k, v in enumerate((tau_ff, q_des, qd_des, kp, kd)):
            self.vector[12 * k : 12 * k + 12] = v

    @classmethod
    def from_vector(cls, vector: np.ndarray) -> JointCommand:
        """The command stored in ``vector`` (at least 60 entries, the layout above), not copied."""
        cmd = cls.__new__(cls)
        cmd.vector = vector
        return cmd

    tau_ff = _view(slice(0, 12), (12,), "feed-forward torque, N m")
    q_des = _view(slice(12, 24), (12,), "joint position targets, rad")
    qd_des = _view(slice(24, 36), (12,), "joint velocity targets, rad/s")
    kp = _view(slice(36, 48), (12,), "N m/rad")
    kd = _view(slice(48, 60), (12,), "N m s/rad")


class TickInfo:
    """What the controller decided this tick, for the log: views of the tick's decision vector
    (``vector``, the ``controller.compiled.D_*`` layout, which also holds the joint command)."""

    __slots__ = ("vector",)

    def __init__(self, vector: np.ndarray) -> None:
        self.vector = vector

    @property
    def scheduled_contact(self) -> np.ndarray:
        """(4,) bool"""
        return self.vector[compiled.D_CONTACT : compiled.D_CONTACT + 4] > 0.5

    leg_phase = _view(slice(compiled.D_LEG_PHASE, compiled.D_LEG_PHASE + 4), (4,), "(4,) phase in stance or swing")
    stance_pair = property(lambda self: int(self.vector[compiled.D_PAIR]), doc="0 flight, 1 front, 2 rear")
    stride_index = property(lambda self: int(self.vector[compiled.D_STRIDE]), doc="strides since bounding began")
    stride_phase = property(lambda self: float(self.vector[compiled.D_STRIDE_PHASE]))
    qp_forces = _view(
        slice(compiled.D_QP_FORCES, compiled.D_QP_FORCES + 12),
        (4, 3),
        "ground forces asked of the QP, N (before the ramp)",
    )
    qp_ok = property(lambda self: bool(self.vector[compiled.D_QP_OK]))
    hip_reference = _view(
        slice(compiled.D_HIP, compiled.D_HIP + 3), (3,), "desired stance hip centre, m (nan in flight)"
    )
    hip_height_reference = property(
        lambda self: float(self.vector[compiled.D_HIP_HEIGHT]), doc="m above the foot-centre plane (nan in flight)"
    )
    pitch_reference = property(lambda self: float(self.vector[compiled.D_PITCH]), doc="rad")
    foot_targets = _view(slice(compiled.D_TARGETS, compiled.D_TARGETS + 12), (4, 3), "swing targets (stance: foot), m")
    wrench_des = _view(
        slice(compiled.D_WRENCH, compiled.D_WRENCH + 6), (6,), "desired wrench about the COM (0 in flight)"
    )


def pitch_of(r: np.ndarray) -> float:
    """Pitch of a rotation matrix, ZYX convention, positive nose down (rad)."""
    return math.asin(max(-1.0, min(1.0, -r[2, 0])))


class BoundingController:
    """One bounding controller instance.  It carries state across ticks (the QP's previous forces, the
    swing start points, the hip targets, the gait clock): make one per run."""

    def __init__(
        self,
        params: ControllerParams,
        gait: PeriodicGait,
        control_dt: float,
        start_time: float = 0.0,
        foot_plane_height: float = FOOT_RADIUS,
    ) -> None:
        self.p = params
        self.dt = control_dt
        self.gait = gait
        self.gait_start = start_time
        self.foot_plane = foot_plane_height
        self.qp = ForceQP(params.qp, params.mass, np.diag(params.inertia))
        self.qp_failures_in_a_row = 0
        self.gait_switched = False
        self._pending: list[PeriodicGait] = []
        self._switch_from = 0
        self._stride_base = 0
        self._last_tg = 0.0
        self.stride_count = gait.stride_index(0.0)  # strides started since bounding began (``step``)
        # each pair's hip target (front, rear; x, y): integrates the command (``compiled.tick_references``)
        self._hip_targets = np.zeros((2, 2))
        self._hip_targets_set = False
        # this tick's heading frame, commanded velocity, desired orientation and angular velocity
        # (3, 3, 3): heading frame, desired orientation; row 2: commanded velocity, desired angular velocity
        self._refs = np.zeros((3, 3, 3))
        self._heading, self._velocity_ref = self._refs[0], self._refs[2, 0]  # views, for the legs kernel
        self._swing_start = np.zeros((4, 3))
        self._was_stance = np.ones(4, dtype=bool)
        self._stance_ticks = np.zeros(4, dtype=int)
        self._plans: dict[PeriodicGait, ImpulsePlan] = {}
        self._last_speed: float | None = None
        self._speed_rate = 0.0
        self._lin_limit = np.asarray(params.linear_acceleration_limit, dtype=float)
        self._ang_limit = np.asarray(params.angular_acceleration_limit, dtype=float)
        self._no_sensor = np.zeros(4, dtype=bool)
        prm = np.zeros(compiled.LP_SIZE)
        prm[compiled.LP_FORCE_RAMP] = params.force_ramp
        prm[compiled.LP_STANCE_KP] = params.stance_joint_kp
        prm[compiled.LP_STANCE_KD] = params.stance_joint_kd
        prm[compiled.LP_SWING_KP_CART] = params.swing_kp_cartesian
        prm[compiled.LP_SWING_KD_CART] = params.swing_kd_cartesian
        prm[compiled.LP_STEP_HEIGHT] = params.swing.step_height
        prm[compiled.LP_K_LATERAL] = params.swing.k_lateral
        prm[compiled.LP_TOUCHDOWN_Z] = foot_plane_height + params.swing.touchdown_height
        early = params.early_contact_phase
        prm[compiled.LP_EARLY_CONTACT] = math.nan if early is None else early
        prm[compiled.LP_L1], prm[compiled.LP_L2], prm[compiled.LP_L3] = ABDUCTION_OFFSET, THIGH_LENGTH, CALF_LENGTH
        prm[compiled.LP_SWING_JOINT_KP : compiled.LP_SWING_JOINT_KP + 3] = params.swing_joint_kp
        prm[compiled.LP_SWING_JOINT_KD : compiled.LP_SWING_JOINT_KD + 3] = params.swing_joint_kd
        self._legs_prm = prm
        wp = np.zeros(compiled.WP_SIZE)
        wp[compiled.WP_MASS] = params.mass
        wp[compiled.WP_PITCH_INERTIA] = params.inertia[1]
        wp[compiled.WP_PITCH_FORCE_KP] = params.pitch_force_kp
        wp[compiled.WP_PITCH_FORCE_KD] = params.pitch_force_kd
        wp[compiled.WP_SHARE_GAIN] = params.share_gain
        wp[compiled.WP_SHARE_MAX] = params.share_max
        wp[compiled.WP_A1], wp[compiled.WP_A2] = params.slip.a1, params.slip.a2
        wp[compiled.WP_A3], wp[compiled.WP_A4] = params.slip.a3, params.slip.a4
        wp[compiled.WP_FOOT_PLANE] = foot_plane_height
        wp[compiled.WP_LATE_PHASE] = params.late_stance_phase
        wp[compiled.WP_FEEDFORWARD] = 1.0 if params.hip_height_feedforward else 0.0
        self._limits = np.array([params.linear_acceleration_limit, params.angular_acceleration_limit, params.inertia])
        self._wrench_prm = wp
        offsets = np.array([params.swing.foothold_offset_front] * 2 + [params.swing.foothold_offset_rear] * 2)
        neutral = np.column_stack([NOMINAL_FEET_XY[:, 0] + offsets, NOMINAL_FEET_XY[:, 1], np.zeros(4)])
        k_forward = [params.swing.k_forward_front] * 2 + [params.swing.k_forward_rear] * 2
        self._legs_const = np.column_stack([neutral, HIP_OFFSETS, LEG_SIDE, k_forward])
        self._context_for: PeriodicGait | None = None
        self._contact, self._phase = np.empty(4, dtype=bool), np.empty(4)  # scheduled contact, leg phase
        self._context: tuple = ()
        # the stance gains (kp, kd of the hip position; kp, kd of the orientation: rows) per (pair, late)
        table = {
            k: np.array([g.kp_position, g.kd_position, g.kp_orientation, g.kd_orientation], dtype=float)
            for k, g in (
                ("early", params.early_stance),
                ("front", params.front_late_stance),
                ("rear", params.rear_late_stance),
            )
        }
        # (pair: front, rear; late: no, yes; 4, 3)
        self._gain_table = np.array([[table["early"], table[pair]] for pair in ("front", "rear")])

    # --- gait -----------------------------------------------------------------------------------
    def request_gait(self, gait: PeriodicGait | list[PeriodicGait], now: float) -> None:
        """Switch to ``gait`` at the next stride boundary (front touchdown), so both gaits join; a list
        of gaits is taken one per stride (a gradual transition), the last one staying."""
        self._pending = list(gait) if isinstance(gait, (list, tuple)) else [gait]
        self.gait_switched = False
        self._switch_from = self.gait.stride_index(now - self.gait_start + 0.5 * self.dt)

    @property
    def gait_switch_pending(self) -> bool:
        return bool(self._pending)

    def _gait_time(self, t: float) -> float:
        """Gait time of the current gait, applying a pending switch at a stride boundary."""
        tg = t - self.gait_start
        if self._pending:
            k = self.gait.stride_index(tg + 0.5 * self.dt)
            if k > self._switch_from:
                # the first tick of a new stride: the next gait starts at this stride's start
                start = self.gait_start + (k + self.gait.offsets[0]) * self.gait.stride_duration
                self._stride_base += k
                self.gait, self.gait_start = self._pending.pop(0), start
                self._switch_from = 0
                self.gait_switched = not self._pending
                tg = t - self.gait_start
        return tg

    def _plan(self, gait: PeriodicGait, s: RobotState) -> ImpulsePlan:
        """The impulse plan of ``gait``, made once per gait (from the COM offset of its first tick)."""
        plan = self._plans.get(gait)
        if plan is None:
            com_x = float((s.rotation.T @ (s.com - s.position))[0])
            plan = ImpulsePlan(
                gait.duty_factors[0],
                gait.duty_factors[2],
                (gait.offsets[2] - gait.offsets[0]) % 1.0,
                gait.stride_duration,
                self.p.mass,
                self.p.inertia[1],
                com_x,
                HIP_X,
                self.p.pitch.mean_pitch,
                self.p.impulse_profile_exponent,
                self.p.pitch_freedom,
                self.p.max_pitch_amplitude,
            )
            self._plans[gait] = plan
        return plan

    # --- one tick ------------------------------------------------------------------------------
    def step(self, s: RobotState, speed: float) -> tuple[JointCommand, TickInfo]:
        """Joint command for state ``s`` at commanded forward ``speed`` (m/s, along the heading)."""
        p = self.p
        if self._last_speed is not None:
            self._speed_rate = (speed - self._last_speed) / self.dt
        self._last_speed = speed
        D = compiled  # noqa: N806  (the decision vector's layout)
        d = np.empty(D.D_SIZE)

        # 1-2. gait phase, pitch reference, references (heading, orientation, hip targets)
        tg = self._gait_time(s.time)
        self._last_tg = tg
        gait = self.gait
        if gait is not self._context_for:  # the gait's arrays, impulse plan and its parameter vector
            plan = self._plan(gait, s)
            offsets, duty = np.asarray(gait.offsets, dtype=float), np.asarray(gait.duty_factors, dtype=float)
            self._context = offsets, duty, plan, self._impulse_prm(plan)
            self._context_for = gait
        offsets, duty, plan, w = self._context
        contact, phase = self._contact, self._phase  # scratch of this tick (the decision vector keeps them)
        pitch_given = math.nan if p.pitch.law == "impulse" else p.pitch(speed, gait.stride_phase(tg))
        impulse = p.stance_law == "impulse"
        mask, _, _ = compiled.controller_tick(
            s.vector,
            tg,
            gait.stride_duration,
            offsets,
            duty,
            speed,
            self._speed_rate,
            self.dt,
            *plan.samples,
            p.pitch.scale,
            pitch_given,
            p.hip_x_window[0] + p.hip_x_window[1] * abs(speed),
            p.hip_y_window,
            not self._hip_targets_set,
            self._hip_targets,
            contact,
            phase,
            self._refs,
            self._stride_base,
            impulse,
            self._gain_table,
            self._limits,
            w,
            d,
        )
        self._hip_targets_set = True
        #: strides started since bounding began, across gait switches
        self.stride_count = int(d[D.D_STRIDE])
        pair_code = int(d[D.D_PAIR])

        # 3. stance wrench (the impulse law's: in ``controller_tick``) and force QP
        forces = _NO_FORCES
        if pair_code:
            if not impulse:
                self._authors_stance(s, contact, phase, pair_code == 2, tg, speed, d)
            res = self.qp.solve_wrench(
                STANCE_SETS[mask],
                s.foot_position,
                d[D.D_WRENCH : D.D_WRENCH + 6],
                s.leg_jacobian if p.qp.torque_limit is not None else None,
                com=s.com,
            )
            forces = res.forces
            d[D.D_QP_OK] = res.ok
            self.qp_failures_in_a_row = 0 if res.ok else self.qp_failures_in_a_row + 1
        else:
            self.qp.reset()

        # 4-5. legs (the joint command and the foot targets into the decision vector)
        self._legs(s, contact, phase, forces, duty, d)
        return JointCommand.from_vector(d), TickInfo(d)

    def _impulse_prm(self, plan: ImpulsePlan) -> np.ndarray:
        """The impulse law's parameter vector (``compiled.WP_*``) with ``plan``'s entries."""
        w = self._wrench_prm
        w[compiled.WP_SHARE_FRONT], w[compiled.WP_SHARE_REAR] = plan.share_front, plan.share_rear
        w[compiled.WP_DUTY_FRONT], w[compiled.WP_DUTY_REAR] = plan.duty
        w[compiled.WP_STRIDE], w[compiled.WP_PROFILE_MEAN] = plan.T, plan.profile_mean
        w[compiled.WP_EXPONENT], w[compiled.WP_BALANCE] = plan.exponent, 1.0 - plan.pitch_freedom
        return w

    def _authors_stance(
        self, s: RobotState, contact: np.ndarray, phase: np.ndarray, rear: bool, tg: float, speed: float, d: np.ndarray
    ) -> None:
        """Step 3 under the authors' law (not compiled: not the default): the hip reference of eq. 2 and
        the desired wrench, into the decision vector."""
        p, gait = self.p, self.gait
        pair = "rear" if rear else "front"
        legs = PAIRS[pair]
        lead = legs[0] if contact[legs[0]] else legs[1]
        stance_duration = gait.duty_factors[lead] * gait.stride_duration
        z, zd = hip_height_reference(gait.time_in_stance(lead, tg), stance_duration, speed, p.slip)
        target = self._hip_targets[1 if rear else 0]
        v_cmd = self._refs[2, 0]
        hip_des = np.array([target[0], target[1], z + self.foot_plane])
        hip_vel_des = np.array([v_cmd[0], v_cmd[1], zd if p.hip_height_feedforward else 0.0])
        late = bool(phase[legs[0] if rear else legs[1]] > p.late_stance_phase)
        wrench = self._authors_wrench(
            s,
            pair,
            self._gain_table[1 if rear else 0, int(late)],
            hip_des,
            hip_vel_des,
            self._refs[1],
            self._refs[2, 1],
        )
        d[compiled.D_HIP_HEIGHT] = z
        d[compiled.D_HIP : compiled.D_HIP + 3] = hip_des
        d[compiled.D_WRENCH : compiled.D_WRENCH + 6] = wrench

    def _authors_wrench(
        self,
        s: RobotState,
        pair: str,
        gains: np.ndarray,
        hip_des: np.ndarray,
        hip_vel_des: np.ndarray,
        rot_des: np.ndarray,
        omega_des: np.ndarray,
    ) -> np.ndarray:
        """b_d of the authors' law: PD accelerations of the trunk origin towards the reference that the
        hip reference implies (paper section II.C), b_d = [m (a - g); R I R^T alpha]."""
        p = self.p
        rot, omega = s.rotation, s.angular_velocity
        kp, kd, kpw, kdw = gains
        com_ref, vel_des = com_reference_from_hip(hip_des, hip_vel_des, HIP_CENTRE_BODY[pair], rot, omega)
        vel_des[2] = 0.0 if not p.hip_height_feedforward else vel_des[2]
        for i in (0, 1):
            w = p.velocity_window[i]
            vel_des[i] = min(max(vel_des[i], s.velocity[i] - w), s.velocity[i] + w)
        acc = kp * (com_ref - s.position) + kd * (vel_des - s.velocity)
        acc = np.minimum(np.maximum(acc, -self._lin_limit), self._lin_limit)
        ang = kpw * rotation_log(rot_des @ rot.T) + kdw * (omega_des - omega)
        ang = np.minimum(np.maximum(ang, -self._ang_limit), self._ang_limit)
        return self.qp.desired_wrench(rot, acc, ang)

    def _legs(
        self, s: RobotState, contact: np.ndarray, phase: np.ndarray, forces: np.ndarray, duty: np.ndarray, d: np.ndarray
    ) -> None:
        """Stance torques from the QP forces; swing legs on the cycloid to their footholds; joint
        targets and gains (``compiled.legs_command``), into the decision vector ``d``."""
        gait = self.gait
        sensor = s.foot_contact
        compiled.legs_command(
            contact,
            phase,
            forces,
            self._heading,
            self._velocity_ref,
            s.vector,
            sensor if sensor is not None else self._no_sensor,
            sensor is not None,
            duty,
            gait.stride_duration,
            self.dt,
            self._stance_ticks,
            self._was_stance,
            self._swing_start,
            self._legs_const,
            self._legs_prm,
            d,
        )
