"""The paper's bounding controller (section II.C): gait schedule -> SLIP hip reference -> single-rigid-body
force QP -> swing legs -> joint commands.  Pure code: the plant and its loop live in ``pipeline``.

One control tick (``BoundingController.step``), in named phases:

1. gait phase: scheduled contact and phase of each leg on the simulation clock;
2. references: the stance pair's hip centre follows paper eq. 2 in height and the commanded speed
   forward; the desired COM position and velocity follow from the hip (section II.C); the pitch
   reference; desired accelerations from PD laws with the authors' scheduled gains;
3. force QP (paper eq. 4) over the scheduled stance feet;
4. swing legs: cycloid to a Raibert foothold, Cartesian PD force plus joint targets by IK;
5. joint commands: stance tau = -J^T lam (lam = ground-on-foot force) with the authors' tanh force ramp,
   swing tau = J^T f_swing, joint PD targets and per-joint gains (evaluated by the plant at the physics
   rate).

Frames: world (x forward, y left, z up) unless a name says body.  Position and velocity feedback act on
the trunk origin (as the authors'); forces and moments of the single rigid body are taken about the
whole-body centre of mass (the authors used the trunk origin, p_cb = 0).  Heights of the SLIP law are
above the foot-centre plane
(``foot_plane_height`` above the world origin, the foot radius on flat ground).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from controller.gait import PeriodicGait
from controller.kinematics import leg_ik
from controller.qp import ForceQP, QPWeights
from controller.reference import (
    ImpulsePlan,
    PitchReference,
    SlipCoefficients,
    com_reference_from_hip,
    hip_height_reference,
)
from controller.swing import SwingParameters, cycloid, raibert_foothold
from robot.constants import FOOT_RADIUS, HIP_OFFSETS, HIP_X, LEG_SIDE, TOTAL_MASS

#: Nominal foot positions in the trunk frame, x-y (controller.md section 4: (+-0.1805, +-0.1308)).
NOMINAL_FEET_XY = HIP_OFFSETS[:, :2] + np.array([[0.0, 0.0838 * s] for s in LEG_SIDE])
HIP_CENTRE_BODY = {"front": np.array([HIP_X, 0.0, 0.0]), "rear": np.array([-HIP_X, 0.0, 0.0])}
PAIRS = {"front": (0, 1), "rear": (2, 3)}


@dataclass(frozen=True)
class StanceGains:
    """Task-space PD gains of one stance case (x, y, z): COM position/velocity, orientation/rate."""

    kp_position: tuple[float, float, float]
    kd_position: tuple[float, float, float]
    kp_orientation: tuple[float, float, float]
    kd_orientation: tuple[float, float, float]


#: The authors' simulation gain schedule (controller.md section 2.5, counter > 2000 rows), except the
#: forward-velocity gain (x of kd_position): 150 instead of 20 (see docs/deviations.md).
EARLY_STANCE = StanceGains((70, 70, 70), (150, 20, 20), (400, 100, 400), (50, 10, 50))
FRONT_LATE_STANCE = StanceGains((150, 70, 200), (150, 20, 30), (400, 800, 400), (50, 50, 50))
REAR_LATE_STANCE = StanceGains((70, 70, 70), (150, 20, 20), (400, 800, 400), (50, 50, 50))


@dataclass(frozen=True)
class ControllerParams:
    """Every number of the controller, with the authors' values as defaults (controller.md)."""

    mass: float = TOTAL_MASS  # SRB mass, kg (the simulated model's; authors 13.4)
    inertia: tuple[float, float, float] = (0.132, 0.3475, 0.3775)  # SRB inertia, body frame, kg m^2
    qp: QPWeights = field(default_factory=QPWeights)
    slip: SlipCoefficients = field(default_factory=SlipCoefficients)
    pitch: PitchReference = field(default_factory=PitchReference)
    swing: SwingParameters = field(default_factory=SwingParameters)
    early_stance: StanceGains = EARLY_STANCE
    front_late_stance: StanceGains = FRONT_LATE_STANCE
    rear_late_stance: StanceGains = REAR_LATE_STANCE
    late_stance_phase: float = 0.39
    linear_acceleration_limit: tuple[float, float, float] = (70.0, 50.0, 90.0)  # m/s^2
    angular_acceleration_limit: tuple[float, float, float] = (160.0, 660.0, 160.0)  # rad/s^2
    hip_x_window: tuple[float, float] = (0.05, 0.01)  # hip target within +-(c0 + c1 v) m of measured
    hip_y_window: float = 0.05  # m
    velocity_window: tuple[float, float] = (1.9, 0.2)  # desired v within +- (x, y) m/s of measured
    force_ramp: float = 5.0  # stance forces times tanh(c * stance fraction); 0 disables
    swing_kp_cartesian: float = 400.0  # N/m
    swing_kd_cartesian: float = 10.0  # N s/m
    swing_joint_kp: tuple[float, float, float] = (70.0, 100.0, 90.0)  # N m/rad (hip, thigh, calf)
    swing_joint_kd: tuple[float, float, float] = (5.0, 5.0, 5.0)  # N m s/rad
    stance_joint_kp: float = 0.8
    stance_joint_kd: float = 0.8
    hip_height_feedforward: bool = True  # feed the SLIP law's dz/dt into the desired COM velocity
    # v_com,des = v_hip,des + omega x r_{hip/com} (paper section II.C) with omega the *planned* trunk rate
    # (true) or the measured one (false: then the hip-height PD resists the planned pitch oscillation)
    rotation_reference_in_com: bool = True
    # Early touchdown (not in the authors' code): a swing foot that its sensor finds on the ground after
    # this swing phase stops swinging and waits for its scheduled stance with the stance joint gains,
    # instead of being pulled back up by the swing PD (which made it bounce).  None disables.
    early_contact_phase: float | None = 0.75
    # Vertical impulse feed-forward (not in the authors' code; see docs/deviations.md): during a pair's
    # stance of duration t_s, add F_z = s m g (T / t_s) sin(pi t / t_s)^p / c_p to the desired wrench
    # (in place of m g) with its moment about the COM, so that the pairs deliver the stride's weight
    # impulse m g T between them, in shares s that cancel their pitching impulses about the COM
    # (s_front = d_rear / (d_front + d_rear), d the pair's hip distance from the COM along the trunk).
    impulse_feedforward: bool = True
    # "impulse": the desired wrench is built at force level (_impulse_wrench); "authors": the authors'
    # PD laws on the trunk's accelerations (paper eq. 4's b_d = [m (a - g); R I R^T alpha]).
    stance_law: str = "impulse"
    # Raibert neutral point under the hip as the trunk is (true) or as a level trunk would have it
    # (false, the authors': yaw only)
    foothold_follows_pitch: bool = False
    # Shape of the stance force profile, sin^p: p = 0.5 has a peak 1.31 times the mean (a half sine:
    # 1.57), which keeps the knees of the A1 under their 33.5 N m at the paper's short stances.
    impulse_profile_exponent: float = 0.5
    # Fraction of the vertical forces' pitching moment the trunk is let to follow (ImpulsePlan).
    pitch_freedom: float = 1.0
    # The shares use the pairs' measured levers (force-weighted foot distance from the COM along the
    # heading, averaged over past stances with this weight per tick) rather than the hip distances,
    # and move share_gain * (pitch_ref - pitch) (per rad, limited to +-share_max) of the weight impulse
    # from the front pair to the rear pair: a nose-up error loads the rear.
    lever_filter: float = 0.05
    share_gain: float = 1.5
    share_rate_gain: float = 0.0  # per rad/s
    # Impulse law: pitch PD through the horizontal force (rad/s^2 per rad and per rad/s; times I/h)
    pitch_force_kp: float = 100.0
    pitch_force_kd: float = 10.0
    share_max: float = 0.3


@dataclass
class RobotState:
    """What the controller sees each tick (ground truth by default).  World frame unless noted."""

    time: float  # s
    position: np.ndarray  # trunk origin, m
    rotation: np.ndarray  # trunk to world
    quaternion: np.ndarray  # the same rotation, (w, x, y, z)
    velocity: np.ndarray  # trunk origin, m/s
    angular_velocity: np.ndarray  # rad/s, world frame
    joint_position: np.ndarray  # (12,) rad
    joint_velocity: np.ndarray  # (12,) rad/s
    foot_position: np.ndarray  # (4, 3) foot-sphere centres, m
    foot_velocity: np.ndarray  # (4, 3) m/s
    leg_jacobian: np.ndarray  # (4, 3, 3) d foot / d leg joints, world-aligned
    com: np.ndarray  # (3,) whole-body centre of mass, m
    foot_contact: np.ndarray | None = None  # (4,) bool, the foot sensors (None: not available)


@dataclass
class JointCommand:
    """Per-joint command for the plant's joint controller:
    tau = tau_ff + kp (q_des - q) + kd (qd_des - qd)."""

    tau_ff: np.ndarray
    q_des: np.ndarray
    qd_des: np.ndarray
    kp: np.ndarray
    kd: np.ndarray


@dataclass
class TickInfo:
    """What the controller decided this tick, for the log."""

    scheduled_contact: np.ndarray  # (4,) bool
    leg_phase: np.ndarray  # (4,)
    stance_pair: int  # 0 flight, 1 front, 2 rear
    stride_index: int
    stride_phase: float
    qp_forces: np.ndarray  # (4, 3) ground reaction forces asked of the QP, N (before the ramp)
    qp_ok: bool
    com_reference: np.ndarray  # (3,) desired trunk-origin position, m
    hip_height_reference: float  # m above the foot-centre plane (nan in flight)
    pitch_reference: float  # rad
    foot_targets: np.ndarray  # (4, 3) swing targets (stance: foot position), m
    acceleration_des: np.ndarray  # (3,) desired trunk acceleration from the PD laws, m/s^2 (0 in flight)
    velocity_des: np.ndarray  # (3,) desired trunk velocity, m/s


def _rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_log(r: np.ndarray) -> np.ndarray:
    """Axis-angle vector of a rotation matrix (rad)."""
    cos_angle = max(-1.0, min(1.0, (r[0, 0] + r[1, 1] + r[2, 2] - 1.0) / 2.0))
    angle = math.acos(cos_angle)
    axis = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if angle < 1e-6:
        return 0.5 * axis
    if math.pi - angle < 1e-6:
        # near pi: take the axis from the symmetric part
        m = (r + np.eye(3)) / 2.0
        k = int(np.argmax(np.diag(m)))
        v = m[:, k] / math.sqrt(max(m[k, k], 1e-12))
        return angle * v
    return angle / (2.0 * math.sin(angle)) * axis


def pitch_of(r: np.ndarray) -> float:
    """Pitch of a rotation matrix, ZYX convention, positive nose down (rad)."""
    return math.asin(max(-1.0, min(1.0, -r[2, 0])))


def _clip(v: np.ndarray, limit: np.ndarray) -> np.ndarray:
    return np.minimum(np.maximum(v, -limit), limit)


class BoundingController:
    """One bounding controller instance (it keeps the QP's previous forces, the swing start points and
    the hip targets: make one per run)."""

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
        self._pending: PeriodicGait | None = None
        self._switch_from = 0
        self._stride_base = 0
        self._last_tg = 0.0
        self.gait_switched = False
        self.foot_plane = foot_plane_height
        self.qp = ForceQP(params.qp, params.mass, np.diag(params.inertia))
        self.hip_target_xy = None
        self.swing_start = np.zeros((4, 3))
        self.was_stance = np.ones(4, dtype=bool)
        self.stance_ticks = np.zeros(4, dtype=int)
        self.qp_failures_in_a_row = 0
        self._plans: dict[PeriodicGait, ImpulsePlan] = {}
        self.levers: dict[str, float] = {}
        self._last_speed: float | None = None
        self._speed_rate = 0.0
        self._lin_limit = np.asarray(params.linear_acceleration_limit)
        self._ang_limit = np.asarray(params.angular_acceleration_limit)
        self._swing_kp = np.asarray(params.swing_joint_kp)
        self._swing_kd = np.asarray(params.swing_joint_kd)

    # --- gait -----------------------------------------------------------------------------------
    def request_gait(self, gait: PeriodicGait, now: float) -> None:
        """Switch to ``gait`` at the next stride boundary (front touchdown), so both gaits join."""
        self._pending = gait
        self._switch_from = self.gait.stride_index(now - self.gait_start + 0.5 * self.dt)

    @property
    def gait_switch_pending(self) -> bool:
        return self._pending is not None

    def _gait_time(self, t: float) -> float:
        """Gait time of the current gait, applying a pending switch at a stride boundary."""
        tg = t - self.gait_start
        if self._pending is not None:
            k = self.gait.stride_index(tg + 0.5 * self.dt)
            if k > self._switch_from:
                # the first tick of a new stride: the new gait starts at this stride's start
                start = self.gait_start + (k + self.gait.offsets[0]) * self.gait.stride_duration
                self._stride_base += k
                self.gait, self._pending, self.gait_start = self._pending, None, start
                self.gait_switched = True
                tg = t - self.gait_start
        return tg

    @property
    def stride_count(self) -> int:
        """Strides started since bounding began, across gait switches (0 during the first stride)."""
        return self._stride_base + self.gait.stride_index(self._last_tg)

    def _impulse_wrench(
        self,
        s: RobotState,
        pair: str,
        contact: np.ndarray,
        plan: ImpulsePlan,
        gains: StanceGains,
        t_stance: float,
        stance_duration: float,
        hip_des: np.ndarray,
        hip_vel_des: np.ndarray,
        pitch_ref: float,
        pitch_rate_ref: float,
        rot_des: np.ndarray,
        omega_des: np.ndarray,
        heading: np.ndarray,
        v_cmd_world: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Desired wrench (force; moment about the COM; world, N and N m) of the stance pair under the
        impulse law, and the feedback acceleration it contains (m/s^2, for the log).

        Vertical: the planned impulse profile with the pitch-corrected share, plus the stance hip's
        height PD on paper eq. 2.  Forward: the speed PD, the horizontal force that cancels (1 - c) of
        the planned vertical force's pitching moment (c = ``pitch_freedom``: front pair brakes, rear
        pair pushes) and the pitch PD (through the horizontal force, whose moment arm is the COM
        height).  Lateral: PD.  Moment: that of the force at the pair's feet, so the QP is asked for a
        wrench the pair can produce, plus roll and yaw PD.
        """
        p = self.p
        m = p.mass
        rot, omega = s.rotation, s.angular_velocity
        stance_feet = [leg for leg in PAIRS[pair] if contact[leg]]
        lever = s.foot_position[stance_feet].mean(axis=0) - s.com
        forward, lateral = heading[:, 0], heading[:, 1]
        height = max(-lever[2], 0.1)
        arm = abs(float(forward @ lever))
        pitch_rate = float(lateral @ omega)
        pitch_error = pitch_ref - pitch_of(rot)
        rate_error = pitch_rate_ref - pitch_rate

        shift = p.share_gain * pitch_error + p.share_rate_gain * rate_error
        shift = min(max(shift, -p.share_max), p.share_max)
        share = plan.share_front - shift if pair == "front" else plan.share_rear + shift
        fz_plan = plan.vertical_force(pair, t_stance, share)

        hip_body = rot @ HIP_CENTRE_BODY[pair]
        hip = s.position + hip_body
        hip_vel = s.velocity + np.cross(omega, hip_body)
        kp, kd = np.asarray(gains.kp_position), np.asarray(gains.kd_position)
        acc = np.zeros(3)
        acc[2] = kp[2] * (hip_des[2] - hip[2]) + kd[2] * (hip_vel_des[2] - hip_vel[2])
        e_pos = hip_des[:2] - hip[:2]
        e_vel = v_cmd_world[:2] - s.velocity[:2]
        acc[0:2] = heading[:2, :2] @ (
            kp[:2] * (heading[:2, :2].T @ e_pos) + kd[:2] * (heading[:2, :2].T @ e_vel)
        )
        # the commanded speed's rate, spread over the stance time of the stride (both pairs together
        # are in stance for about 2 gamma of it)
        acc[0:2] += forward[:2] * self._speed_rate / max(2.0 * stance_duration / plan.T, 0.05)
        acc = _clip(acc, self._lin_limit)

        balance = (1.0 - p.pitch_freedom) * fz_plan * arm / height
        balance *= -1.0 if pair == "front" else 1.0
        kpw, kdw = np.asarray(gains.kp_orientation), np.asarray(gains.kd_orientation)
        pitch_fx = -(p.inertia[1] / height) * (p.pitch_force_kp * pitch_error + p.pitch_force_kd * rate_error)
        force = m * acc + forward * (balance + pitch_fx)
        force[2] += fz_plan

        # roll and yaw PD (the pitch component is carried by the forces above)
        ang = kpw * rotation_log(rot_des @ rot.T) + kdw * (omega_des - omega)
        ang -= lateral * float(lateral @ ang)
        ang = _clip(ang, self._ang_limit)
        moment = np.cross(lever, force) + rot @ np.diag(p.inertia) @ rot.T @ ang
        return np.concatenate([force, moment]), acc

    def _update_lever(self, pair: str, lever_x: float, stance_fraction: float) -> None:
        """Running force-weighted mean of a pair's lever (foot x from the COM along the heading), m."""
        w = self.p.lever_filter * math.sin(math.pi * min(max(stance_fraction, 0.0), 1.0))
        self.levers[pair] += w * (lever_x - self.levers[pair])

    def _plan(self, gait: PeriodicGait, s: RobotState) -> ImpulsePlan:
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
            )
            self._plans[gait] = plan
            if not self.levers:
                self.levers = {"front": plan.d_front, "rear": -plan.d_rear}
        return plan

    # --- one tick ------------------------------------------------------------------------------
    def step(self, s: RobotState, speed: float) -> tuple[JointCommand, TickInfo]:
        p = self.p
        if self._last_speed is not None:
            self._speed_rate = (speed - self._last_speed) / self.dt
        self._last_speed = speed
        tg = self._gait_time(s.time)
        self._last_tg = tg
        gait = self.gait
        T = gait.stride_duration
        contact = np.zeros(4, dtype=bool)
        phase = np.zeros(4)
        for leg in range(4):
            contact[leg], phase[leg] = gait.leg_state(leg, tg)
        stride_phase = gait.stride_phase(tg)
        if contact[0] or contact[1]:
            pair_name, pair_code = "front", 1
        elif contact[2] or contact[3]:
            pair_name, pair_code = "rear", 2
        else:
            pair_name, pair_code = None, 0

        rot = s.rotation
        yaw = math.atan2(rot[1, 0], rot[0, 0])
        heading = _rot_z(yaw)
        v_cmd_world = heading @ np.array([speed, 0.0, 0.0])

        # hip-centre targets (x, y) of each pair integrate the command, kept within a window of the
        # pair's measured hip centre
        hip_meas = {k: s.position + rot @ HIP_CENTRE_BODY[k] for k in PAIRS}
        if self.hip_target_xy is None:
            self.hip_target_xy = {k: hip_meas[k][:2].copy() for k in PAIRS}
        wx = p.hip_x_window[0] + p.hip_x_window[1] * abs(speed)
        for k, target in self.hip_target_xy.items():
            target += v_cmd_world[:2] * self.dt
            target[0] = min(max(target[0], hip_meas[k][0] - wx), hip_meas[k][0] + wx)
            target[1] = min(max(target[1], hip_meas[k][1] - p.hip_y_window), hip_meas[k][1] + p.hip_y_window)

        plan = self._plan(gait, s)
        if p.pitch.law == "impulse":
            pitch_ref, pitch_rate_ref = plan.pitch(stride_phase)
            pitch_ref *= p.pitch.scale
            pitch_rate_ref *= p.pitch.scale
        else:
            pitch_ref, pitch_rate_ref = p.pitch(speed, stride_phase), 0.0
        rot_des = heading @ _rot_y(pitch_ref)
        omega = s.angular_velocity
        omega_des = heading @ np.array([0.0, pitch_rate_ref, 0.0])

        forces = np.zeros((4, 3))
        qp_ok = True
        hip_z_ref = math.nan
        com_ref = s.position.copy()
        vel_des = s.velocity.copy()
        acc_fb = np.zeros(3)
        if pair_name is not None:
            legs = PAIRS[pair_name]
            lead = legs[0] if contact[legs[0]] else legs[1]
            t_stance = gait.time_in_stance(lead, tg)
            stance_duration = gait.duty_factors[lead] * T
            hip_z_ref, hip_zd_ref = hip_height_reference(t_stance, stance_duration, speed, p.slip)
            target = self.hip_target_xy[pair_name]
            hip_des = np.array([target[0], target[1], hip_z_ref + self.foot_plane])
            hip_vel_des = v_cmd_world.copy()
            if p.hip_height_feedforward:
                hip_vel_des[2] = hip_zd_ref
            com_ref, vel_des = com_reference_from_hip(
                hip_des,
                hip_vel_des,
                HIP_CENTRE_BODY[pair_name],
                rot,
                omega_des if p.rotation_reference_in_com else omega,
            )
            vel_des[0] = min(
                max(vel_des[0], s.velocity[0] - p.velocity_window[0]), s.velocity[0] + p.velocity_window[0]
            )
            vel_des[1] = min(
                max(vel_des[1], s.velocity[1] - p.velocity_window[1]), s.velocity[1] + p.velocity_window[1]
            )
            late = phase[legs[1] if pair_name == "front" else legs[0]] > p.late_stance_phase
            if not late:
                gains = p.early_stance
            elif pair_name == "front":
                gains = p.front_late_stance
            else:
                gains = p.rear_late_stance
            if p.stance_law == "impulse":
                b_d, acc_fb = self._impulse_wrench(
                    s,
                    pair_name,
                    contact,
                    plan,
                    gains,
                    t_stance,
                    stance_duration,
                    hip_des,
                    hip_vel_des,
                    pitch_ref,
                    pitch_rate_ref,
                    rot_des,
                    omega_des,
                    heading,
                    v_cmd_world,
                )
                res = self.qp.solve_wrench(
                    tuple(contact),
                    s.foot_position - s.com,
                    b_d,
                    s.leg_jacobian if p.qp.torque_limit is not None else None,
                )
            else:
                acc = np.asarray(gains.kp_position) * (com_ref - s.position) + np.asarray(
                    gains.kd_position
                ) * (vel_des - s.velocity)
                acc = _clip(acc, self._lin_limit)
                acc_fb = acc.copy()
                ang = np.asarray(gains.kp_orientation) * rotation_log(rot_des @ rot.T) + np.asarray(
                    gains.kd_orientation
                ) * (omega_des - omega)
                ang = _clip(ang, self._ang_limit)
                res = self.qp.solve(
                    tuple(contact),
                    s.foot_position - s.com,
                    rot,
                    acc,
                    ang,
                    None,
                    s.leg_jacobian if p.qp.torque_limit is not None else None,
                )
            forces = res.forces
            qp_ok = res.ok
            self.qp_failures_in_a_row = 0 if res.ok else self.qp_failures_in_a_row + 1
        else:
            self.qp.reset()

        # --- swing legs and joint commands ---------------------------------------------------------
        tau = np.zeros(12)
        q_des = s.joint_position.copy()
        qd_des = np.zeros(12)
        kp = np.full(12, p.stance_joint_kp)
        kd = np.full(12, p.stance_joint_kd)
        targets = s.foot_position.copy()
        swing_duration = (1.0 - np.asarray(gait.duty_factors)) * T
        stance_duration_legs = np.asarray(gait.duty_factors) * T
        for leg in range(4):
            j = slice(3 * leg, 3 * leg + 3)
            jac = s.leg_jacobian[leg]
            if contact[leg]:
                self.stance_ticks[leg] = self.stance_ticks[leg] + 1 if self.was_stance[leg] else 1
                ramp = 1.0
                if p.force_ramp > 0.0:
                    frac = self.stance_ticks[leg] * self.dt / stance_duration_legs[leg]
                    ramp = math.tanh(p.force_ramp * frac)
                tau[j] = -(jac.T @ forces[leg]) * ramp
                self.was_stance[leg] = True
                continue
            if self.was_stance[leg]:
                self.swing_start[leg] = s.foot_position[leg]
                self.was_stance[leg] = False
            if (
                p.early_contact_phase is not None
                and s.foot_contact is not None
                and s.foot_contact[leg]
                and phase[leg] >= p.early_contact_phase
            ):
                continue  # landed early: hold (stance joint gains, no swing force) until stance
            frame = rot if p.foothold_follows_pitch else heading
            offset = p.swing.foothold_offset_front if leg < 2 else p.swing.foothold_offset_rear
            neutral = s.position + frame @ np.array(
                [NOMINAL_FEET_XY[leg, 0] + offset, NOMINAL_FEET_XY[leg, 1], 0.0]
            )
            k_fwd = p.swing.k_forward_front if leg < 2 else p.swing.k_forward_rear
            end = raibert_foothold(
                neutral,
                np.array([s.velocity[0], s.velocity[1], 0.0]),
                v_cmd_world,
                (1.0 - phase[leg]) * swing_duration[leg],
                stance_duration_legs[leg],
                k_fwd,
                p.swing.k_lateral,
                self.foot_plane + p.swing.touchdown_height,
            )
            goal, goal_vel = cycloid(
                self.swing_start[leg], end, phase[leg], swing_duration[leg], p.swing.step_height
            )
            targets[leg] = goal
            f = p.swing_kp_cartesian * (goal - s.foot_position[leg]) + p.swing_kd_cartesian * (
                goal_vel - s.foot_velocity[leg]
            )
            tau[j] = jac.T @ f
            # joint targets: IK of the goal relative to the hip, trunk frame
            p_body = rot.T @ (goal - s.position) - HIP_OFFSETS[leg]
            q_des[j] = leg_ik(p_body, LEG_SIDE[leg], clamp=True)
            rel_vel = goal_vel - s.velocity - np.cross(omega, s.foot_position[leg] - s.position)
            qd_des[j] = np.linalg.solve(jac.T @ jac + 1e-4 * np.eye(3), jac.T @ rel_vel)
            kp[j] = self._swing_kp
            kd[j] = self._swing_kd

        info = TickInfo(
            scheduled_contact=contact,
            leg_phase=phase,
            stance_pair=pair_code,
            stride_index=self._stride_base + gait.stride_index(tg),
            stride_phase=stride_phase,
            qp_forces=forces,
            qp_ok=qp_ok,
            com_reference=com_ref,
            hip_height_reference=hip_z_ref,
            pitch_reference=pitch_ref,
            foot_targets=targets,
            acceleration_des=acc_fb,
            velocity_des=vel_des,
        )
        return JointCommand(tau, q_des, qd_des, kp, kd), info
