"""The paper's bounding controller (section II.C): gait schedule -> SLIP hip reference -> single-rigid-body
force QP -> swing legs -> joint commands.  Pure code: the plant and its loop live in ``pipeline``.

One control tick (``Controller.step``), in named phases:

1. gait phase: scheduled contact and phase of each leg on the simulation clock (``controller.gait``);
2. references: heading, desired orientation (the pitch reference), the pair hip targets, which integrate
   the commanded speed (``controller.stance.references``);
3. the stance pair's hip reference (paper eq. 2) and desired wrench under the chosen law, then the force
   QP (paper eq. 4) over the scheduled stance feet (``controller.stance``, ``controller.qp``);
4. swing legs: cycloid to a Raibert foothold, Cartesian PD force plus joint targets by IK
   (``controller.swing``);
5. joint commands: stance tau = -J^T lam (lam = ground-on-foot force) with the authors' tanh force ramp,
   swing tau = J^T f_swing, joint PD targets and per-joint gains (evaluated by the plant at the physics
   rate).

Steps 1-3 up to the QP are one compiled call (``plan_tick``), steps 4-5 another (``legs``): they compose
the laws of the modules named above.  Everything a tick decides is written into its ``TICK`` record,
which is also the joint command the plant applies.

Frames: world (x forward, y left, z up) unless a name says body.  Forces and moments of the single rigid
body are about the whole-body centre of mass (the authors used the trunk origin).  Heights of the SLIP law
are above the foot-centre plane (``foot_plane_height`` above the world origin: the foot radius on flat
ground).
"""

from __future__ import annotations

import math
import time as wallclock
from dataclasses import field
from typing import Literal

import numpy as np
from numba import njit

from controller.gait import PeriodicGait, gait_phase, stride_index
from controller.kinematics import CentroidalView
from controller.linalg import mat_mul, mat_tvec, solve3
from controller.mpc import MPCParameters, PredictiveStance, plan_wrench, settings_record
from controller.qp import ForceQP, QPWeights
from controller.stance import (
    LAW_AUTHORS,
    LAW_IMPULSE,
    PITCH_AUTHORS,
    PITCH_IMPULSE,
    PITCH_LAWS,
    RATE_COMMANDED,
    RATE_PLANTED,
    RATE_TARGETS,
    REFERENCE,
    STANCE,
    STANCE_LAWS,
    ImpulsePlan,
    PitchReference,
    SlipCoefficients,
    authors_pitch,
    authors_stance,
    impulse_stance,
    plan_pitch,
    references,
    stance_reference,
    stance_torque,
)
from controller.swing import SwingParameters, nominal_feet_xy, swing_leg
from robot.constants import FOOT_RADIUS, HIP_X, TOTAL_MASS
from robot.model import build_pinocchio_model
from robot.schema import Gain, Positive, number, section

#: what a control tick decided: the joint command (``tau_ff`` .. ``kd``, per joint, project order; the
#: plant applies tau = tau_ff + kp (q_des - q) + kd (qd_des - qd)), and the rest for the log
TICK = np.dtype(
    [
        ("tau_ff", "f8", 12),  # feed-forward torque, N m
        ("q_des", "f8", 12),  # joint position targets, rad
        ("qd_des", "f8", 12),  # joint velocity targets, rad/s
        ("kp", "f8", 12),  # N m/rad
        ("kd", "f8", 12),  # N m s/rad
        ("foot_target", "f8", (4, 3)),  # swing targets (stance: the foot), world, m
        ("qp_force", "f8", (4, 3)),  # ground forces asked of the QP, N (before the ramp)
        ("wrench", "f8", 6),  # desired wrench about the COM, N and N m (0 in flight)
        ("hip_ref", "f8", 3),  # desired stance hip centre, m (NaN in flight)
        ("leg_phase", "f8", 4),  # phase in stance or swing
        ("time", "f8"),  # gait time, s
        ("speed_cmd", "f8"),  # commanded forward speed, m/s
        ("speed_rate", "f8"),  # its rate, m/s^2
        ("stride_phase", "f8"),
        ("hip_height_ref", "f8"),  # m above the foot-centre plane (NaN in flight)
        ("pitch_ref", "f8"),  # rad
        ("pitch_rate_ref", "f8"),  # rad/s
        ("stride", "i8"),  # strides since bounding began
        ("stride_base", "i8"),  # strides of the gaits before this one
        ("stance_pair", "i8"),  # 0 flight, 1 front, 2 rear
        ("contact", "u1", 4),  # scheduled contact
        ("qp_ok", "u1"),
    ]
)

#: a controller's memory across ticks: per leg the ticks since touchdown (the force ramp), whether it was
#: in stance, and where its swing started (world, m)
LEG_MEMORY = np.dtype(
    [
        ("stance_ticks", "i8", 4),
        ("was_stance", "u1", 4),
        ("swing_start", "f8", (4, 3)),
        ("trim", "f8", 4),  # m: the touchdown servo's correction of each swing's end height
        ("landed", "u1", 4),  # this swing's landing was timed (the touchdown servo)
    ]
)

#: tick records a controller writes in turn: a tick's record stays valid for this many ticks (more than
#: the largest command latency, ``SimSettings.latency_ticks``)
TICK_RING = 16


def joint_command(tau_ff, q_des, qd_des, kp, kd) -> np.ndarray:
    """A ``TICK`` record holding only a joint command (each (12,) or broadcast to it)."""
    tick = np.zeros(1, TICK)
    t = tick[0]
    t["tau_ff"], t["q_des"], t["qd_des"], t["kp"], t["kd"] = tau_ff, q_des, qd_des, kp, kd
    return tick


Vector3 = tuple[float, float, float]


@section
class StanceGains:
    """Task-space PD gains of one stance case (x, y, z): COM position/velocity, orientation/rate."""

    kp_position: tuple[Gain, Gain, Gain]
    kd_position: tuple[Gain, Gain, Gain]
    kp_orientation: tuple[Gain, Gain, Gain]
    kd_orientation: tuple[Gain, Gain, Gain]


#: The authors' simulation gain schedule (docs/sources.md, "Stance gains").
EARLY_STANCE = StanceGains((70, 70, 70), (20, 20, 20), (400, 100, 400), (50, 10, 50))
FRONT_LATE_STANCE = StanceGains((150, 70, 200), (20, 20, 30), (400, 800, 400), (50, 50, 50))
REAR_LATE_STANCE = StanceGains((70, 70, 70), (20, 20, 20), (400, 800, 400), (50, 50, 50))


@section
class TaskSpacePD:
    """The task-space PD of the impulse and the authors' stance laws: the gain schedule by pair and stance
    phase, the acceleration limits, and eq. 2's rate fed into the hip's desired velocity."""

    early_stance: StanceGains = EARLY_STANCE
    front_late_stance: StanceGains = FRONT_LATE_STANCE
    rear_late_stance: StanceGains = REAR_LATE_STANCE
    late_stance_phase: number(ge=0.0, le=1.0) = 0.39  # stance phase after which the "late" gains apply
    linear_acceleration_limit: tuple[Positive, Positive, Positive] = (70.0, 50.0, 90.0)  # m/s^2
    angular_acceleration_limit: tuple[Positive, Positive, Positive] = (160.0, 660.0, 160.0)  # rad/s^2
    hip_height_feedforward: bool = True  # feed eq. 2's dz/dt into the hip's desired velocity


@section
class ImpulseLaw:
    """The impulse plan (``controller.stance.ImpulsePlan``): each stance pair's share of the stride's weight
    impulse and the pitch oscillation it drives.  The impulse stance law applies it; the ``impulse`` pitch
    reference is its free oscillation."""

    # Shape of the stance force profile, sin^p: p = 0.5 peaks at 1.31 times the mean (a half sine: 1.57),
    # which keeps the A1's knees under 33.5 N m at the paper's short stances.
    profile_exponent: number(gt=0.0, le=2.0) = 0.5
    # Fraction c of the planned vertical forces' pitching moment the trunk follows; the rest is cancelled
    # with horizontal force.  1 lets the torso rotate freely, as the paper says.
    pitch_freedom: number(ge=0.0, le=1.0) = 1.0
    # ... but the planned peak-to-peak pitch stays within this (rad): the free oscillation grows as T^2,
    # and at T = 0.3 s it already swung the legs into the ground.  None: no limit.
    max_pitch_amplitude: number(gt=0.0, le=2.0, unit="rad") | None = 0.45
    # A pitch error (pitch_ref - pitch) moves share_gain per rad of the stride's weight impulse from
    # the front pair to the rear pair (nose-up error loads the rear), at most share_max.
    share_gain: Gain = 1.5
    share_max: number(ge=0.0, le=1.0) = 0.3
    # Pitch PD through the horizontal force, rad/s^2 per rad and per rad/s (force = (I / h) alpha).
    pitch_force_kp: Gain = 100.0
    pitch_force_kd: Gain = 10.0


@section
class AuthorsLaw:
    """What only the authors' stance law reads."""

    velocity_window: tuple[Positive, Positive] = (1.9, 0.2)  # v_des within +-(x, y) m/s of v
    # b_d's gravity term is g (theirs: the PD must make up the weight of the flights from its error) or, a
    # documented change, g / (the fraction of the stride with a foot on the ground).
    gravity_over_support: bool = False


@section
class ControllerParams:
    """Every number of the controller, grouped by the law that reads it (``pd``: the impulse and the
    authors' laws; ``impulse``; ``authors``; ``mpc``); the rest every law reads.  Defaults: the authors'
    values (docs/sources.md) except where a comment says otherwise; each exception is in
    docs/deviations.md.  The study's controller is ``conf/controller/reference.yaml``."""

    mass: number(gt=1.0, le=100.0, unit="kg") = TOTAL_MASS  # SRB mass: the simulated model's (authors: 13.4)
    inertia: tuple[Positive, Positive, Positive] = (0.132, 0.3475, 0.3775)  # SRB inertia, body frame, kg m^2
    stance_law: Literal["impulse", "authors", "mpc"] = "impulse"
    qp: QPWeights = field(default_factory=QPWeights)
    slip: SlipCoefficients = field(default_factory=SlipCoefficients)
    pitch: PitchReference = field(default_factory=PitchReference)
    swing: SwingParameters = field(default_factory=SwingParameters)
    pd: TaskSpacePD = field(default_factory=TaskSpacePD)
    impulse: ImpulseLaw = field(default_factory=ImpulseLaw)
    authors: AuthorsLaw = field(default_factory=AuthorsLaw)
    mpc: MPCParameters = field(default_factory=MPCParameters)
    # hip target within +-(c0 + c1 v) m of the measured hip
    hip_x_window: tuple[number(ge=0.0, unit="m"), number(ge=0.0, unit="s")] = (0.05, 0.01)
    hip_y_window: number(ge=0.0, unit="m") = 0.05
    force_ramp: number(ge=0.0, le=100.0) = 5.0  # stance forces times tanh(c * stance fraction); 0 disables
    stance_joint_kp: Gain = 0.8  # N m/rad
    stance_joint_kd: Gain = 0.8  # N m s/rad
    # The stance joint PD's rate target: "still" (0, the authors': the damping brakes the leg's sweep under
    # a moving trunk, more the faster it runs) or "planted" (the joint rates that keep the foot where it
    # is, so the damping only resists the foot sliding) or "commanded" (the rates of a planted foot under
    # a trunk moving at the commanded velocity: the damping resists the trunk's departures from the
    # command, at the physics rate, but does not brake the commanded motion).
    stance_joint_target: Literal["still", "planted", "commanded"] = "still"

    def stance_record(self, control_dt: float, foot_plane_height: float) -> np.ndarray:
        """The ``STANCE`` record of these parameters."""
        rec = np.zeros(1, STANCE)
        r = rec[0]
        r["law"], r["pitch_law"] = STANCE_LAWS.index(self.stance_law), PITCH_LAWS.index(self.pitch.law)
        r["pitch_scale"], r["dt"] = self.pitch.scale, control_dt
        r["mass"], r["inertia"] = self.mass, self.inertia
        r["pitch_force_kp"], r["pitch_force_kd"] = self.impulse.pitch_force_kp, self.impulse.pitch_force_kd
        r["share_gain"], r["share_max"] = self.impulse.share_gain, self.impulse.share_max
        r["slip"] = (self.slip.a1, self.slip.a2, self.slip.a3, self.slip.a4)
        r["foot_plane"], r["late_phase"] = foot_plane_height, self.pd.late_stance_phase
        r["feedforward"] = self.pd.hip_height_feedforward
        # (pair: front, rear) x (late: no, yes) x (kp, kd of the hip; kp, kd of the orientation) x xyz
        rows = {
            k: np.array([g.kp_position, g.kd_position, g.kp_orientation, g.kd_orientation], dtype=float)
            for k, g in (("early", self.pd.early_stance), ("front", self.pd.front_late_stance),
                         ("rear", self.pd.rear_late_stance))
        }  # fmt: skip
        r["gains"] = np.array([[rows["early"], rows[pair]] for pair in ("front", "rear")])
        r["linear_limit"], r["angular_limit"] = self.pd.linear_acceleration_limit, self.pd.angular_acceleration_limit
        r["velocity_window"], r["hip_x"] = self.authors.velocity_window, HIP_X
        r["force_ramp"], r["stance_kp"], r["stance_kd"] = self.force_ramp, self.stance_joint_kp, self.stance_joint_kd
        r["planted"] = RATE_TARGETS.index(self.stance_joint_target)
        r["gravity_over_support"] = self.authors.gravity_over_support
        return rec


# --- the tick, compiled -----------------------------------------------------------------------------------


@njit(cache=True)
def plan_tick(
    state: np.ndarray,
    tick: np.ndarray,
    refs: np.ndarray,
    gait: np.ndarray,
    law: np.ndarray,
    plan: np.ndarray,
    t: float,
    speed: float,
    speed_rate: float,
    stride_base: int,
) -> tuple[int, int, int]:
    """Steps 1-3 up to the QP at gait time ``t`` (s), commanded ``speed`` (m/s) and its rate (m/s^2), with
    ``stride_base`` strides in the gaits before this one: the gait phase, the pitch reference, the
    references, the stride count and stance pair, and the stance pair's hip reference and wrench
    (``law.law``: impulse or authors), into ``tick``.  Returns (the scheduled contacts as bits, 1 << leg:
    in stance; the stride count; the stance pair)."""
    out, g, c = tick[0], gait[0], law[0]
    out.time, out.speed_cmd, out.speed_rate, out.stride_base = t, speed, speed_rate, stride_base
    mask = gait_phase(gait, t, tick)
    if c.pitch_law == PITCH_IMPULSE:
        pitch_ref, pitch_rate_ref = plan_pitch(plan[0].angle, plan[0].rate, out.stride_phase)
        pitch_ref *= c.pitch_scale
        pitch_rate_ref *= c.pitch_scale
    elif c.pitch_law == PITCH_AUTHORS:
        pitch_ref, pitch_rate_ref = authors_pitch(out.speed_cmd, out.stride_phase, c.pitch_scale), 0.0
    else:
        pitch_ref, pitch_rate_ref = 0.0, 0.0
    references(state, refs, out.speed_cmd, c.dt, pitch_ref, pitch_rate_ref)
    pair = 1 if mask & 3 else (2 if mask & 12 else 0)
    out.stride = out.stride_base + stride_index(t, g.stride_duration, g.offsets[0])
    out.stance_pair = pair
    out.pitch_ref, out.pitch_rate_ref = pitch_ref, pitch_rate_ref
    # in flight: no hip reference, no wrench, no forces (the stance step and the QP overwrite these)
    out.hip_height_ref = math.nan
    for i in range(3):
        out.hip_ref[i] = math.nan
    for i in range(6):
        out.wrench[i] = 0.0
    for leg in range(4):
        for i in range(3):
            out.qp_force[leg, i] = 0.0
    out.qp_ok = 1
    if pair:
        if c.law == LAW_IMPULSE:
            impulse_stance(
                state,
                tick,
                refs,
                gait,
                law,
                plan,
                pair == 2,
                t,
                out.speed_cmd,
                out.speed_rate,
                pitch_ref,
                pitch_rate_ref,
            )
        elif c.law == LAW_AUTHORS:
            authors_stance(state, tick, refs, gait, law, pair == 2, t, out.speed_cmd)
        else:  # the MPC: its wrench comes from its plan (``controller.mpc.plan_wrench``); eq. 2 for the log
            stance_reference(tick, refs, gait, pair == 2, t, out.speed_cmd, law)
    return mask, out.stride, pair


#: damping of the foot-slip rates' least squares, m (keeps them finite at a straight knee)
SLIP_DAMPING = 0.01


@njit(cache=True)
def foot_slip_rates(jacobian: np.ndarray, foot_velocity: np.ndarray) -> np.ndarray:
    """The leg's joint rates (rad/s) that account for its foot's velocity (m/s, world-aligned, the trunk's
    motion included), by damped least squares: the measured rates less these keep the foot where it is."""
    a = mat_mul(jacobian.T, jacobian)
    for i in range(3):
        a[i, i] += SLIP_DAMPING**2
    return solve3(a, mat_tvec(jacobian, foot_velocity))


@njit(cache=True)
def touchdown_servo(
    mem, leg: int, stance: bool, sensed: bool, phase: float, swing_time: float, stance_time: float, dt: float, sw
) -> None:
    """Time each landing against the schedule from the foot sensor (at the tick: a contact first seen at
    this tick's state happened within the tick before, -dt/2 on average) and move the leg's next swing
    end height (``mem.trim``, m) by ``sw.servo`` of the error times the descent speed: a foot that landed
    early aims higher, a late one lower, within +-``sw.trim_limit``.  Landings are looked for from
    mid-swing (lift-off chatter is not a landing) to mid-stance (not landed by then: late by that)."""
    if not stance and phase < 0.5:
        mem.landed[leg] = 0
        return
    if mem.landed[leg]:
        return
    if not stance:
        if not sensed:
            return
        error = -(1.0 - phase) * swing_time - 0.5 * dt
    else:
        late = (mem.stance_ticks[leg] - 1) * dt
        if sensed:
            error = late - 0.5 * dt
        elif late >= 0.5 * stance_time:
            error = late
        else:
            return
    mem.landed[leg] = 1
    speed = sw.descent if sw.descent > 0.0 else sw.servo_speed
    trim = mem.trim[leg] - sw.servo * speed * error
    mem.trim[leg] = min(max(trim, -sw.trim_limit), sw.trim_limit)


@njit(cache=True)
def stance_reserve(state: np.ndarray, refs: np.ndarray, law: np.ndarray) -> np.ndarray:
    """The torque (12,) N m each stance joint's PD damping takes at this state: kd times the difference of
    the joint's rate from the PD's target (``ControllerParams.stance_joint_target``)."""
    s, c = state[0], law[0]
    out = np.empty(12)
    minus_v = -refs[0].v_cmd
    for leg in range(4):
        if c.planted == RATE_PLANTED:
            rates = foot_slip_rates(s.leg_jacobian[leg], s.foot_velocity[leg])
        elif c.planted == RATE_COMMANDED:
            target = foot_slip_rates(s.leg_jacobian[leg], minus_v)
            rates = s.joint_velocity[3 * leg : 3 * leg + 3] - target
        else:
            rates = s.joint_velocity[3 * leg : 3 * leg + 3].copy()
        for i in range(3):
            out[3 * leg + i] = c.stance_kd * abs(rates[i])
    return out


@njit(cache=True)
def legs(
    state: np.ndarray,
    tick: np.ndarray,
    refs: np.ndarray,
    memory: np.ndarray,
    swing: np.ndarray,
    law: np.ndarray,
    gait: np.ndarray,
) -> None:
    """Steps 4-5: the joint commands of the four legs into ``tick``.  Stance legs (scheduled): -J^T of the
    QP's forces (the tick's ``qp_force``) with the force ramp, joint targets where the leg is, the stance
    joint gains.
    Swing legs (``controller.swing.swing_leg``) from their lift-off point; a swing foot that its sensor
    finds on the ground late in the swing waits there with the stance gains.  Updates ``memory``."""
    s, out, mem, sw, c, g = state[0], tick[0], memory[0], swing[0], law[0], gait[0]
    early = sw.early_contact
    forces = out.qp_force
    for leg in range(4):
        contact = out.contact[leg] != 0
        j0 = 3 * leg
        # stance bookkeeping: ticks since touchdown (the force ramp), swing start at lift-off
        if contact:
            mem.stance_ticks[leg] = mem.stance_ticks[leg] + 1 if mem.was_stance[leg] else 1
        else:
            mem.stance_ticks[leg] = 0
            if mem.was_stance[leg]:
                for i in range(3):
                    mem.swing_start[leg, i] = s.foot_position[leg, i]
        mem.was_stance[leg] = 1 if contact else 0
        swinging = not contact
        if swinging and s.has_sensor and not math.isnan(early):
            # landed early: hold with the stance gains, no swing force, until the stance
            swinging = not (s.foot_contact[leg] and out.leg_phase[leg] >= early)
        stance_time = g.duty[leg] * g.stride_duration
        swing_time = (1.0 - g.duty[leg]) * g.stride_duration
        if sw.servo > 0.0 and s.has_sensor:
            touchdown_servo(
                mem, leg, contact, s.foot_contact[leg] != 0, out.leg_phase[leg], swing_time, stance_time, c.dt, sw
            )
        for i in range(3):
            out.foot_target[leg, i] = s.foot_position[leg, i]
            out.q_des[j0 + i] = s.joint_position[j0 + i]
            out.qd_des[j0 + i] = 0.0
            out.kp[j0 + i] = c.stance_kp
            out.kd[j0 + i] = c.stance_kd
            out.tau_ff[j0 + i] = 0.0
        if contact and c.planted == RATE_PLANTED:
            slip = foot_slip_rates(s.leg_jacobian[leg], s.foot_velocity[leg])
            for i in range(3):
                out.qd_des[j0 + i] = s.joint_velocity[j0 + i] - slip[i]
        elif contact and c.planted == RATE_COMMANDED:
            # the rates of a planted foot under a trunk moving at the command (J qd = -v)
            v = refs[0].v_cmd
            rates = foot_slip_rates(s.leg_jacobian[leg], -v)
            for i in range(3):
                out.qd_des[j0 + i] = rates[i]
        if contact:
            stance_torque(
                s.leg_jacobian[leg],
                forces[leg],
                c.force_ramp,
                mem.stance_ticks[leg],
                c.dt,
                stance_time,
                out.tau_ff[j0 : j0 + 3],
            )
        if swinging:
            swing_leg(
                state,
                leg,
                mem.swing_start[leg],
                out.leg_phase[leg],
                stance_time,
                swing_time,
                refs[0].heading,
                refs[0].v_cmd,
                swing,
                tick,
                mem.trim[leg],
            )


# --- the controller ---------------------------------------------------------------------------------------


class Controller:
    """One controller instance, for any gait of ``controller.gait``.  It carries state across ticks (the
    QP's previous forces, the swing start points, the hip targets, the gait clock): make one per run."""

    def __init__(
        self,
        params: ControllerParams,
        gait: PeriodicGait,
        control_dt: float,
        start_time: float = 0.0,
        foot_plane_height: float = FOOT_RADIUS,
        actuator=None,
    ) -> None:
        """``actuator``: the joints' ``robot.actuator.ActuatorSettings``, which the swing's feed-forward
        compensates (None: ideal torque sources, nothing to compensate)."""
        self.p = params
        self.dt = control_dt
        self.gait = gait
        self.gait_start = start_time
        self.qp = ForceQP(params.qp, params.mass, np.diag(params.inertia))
        self.qp_failures_in_a_row = 0
        self.gait_switched = False
        self._pending: list[PeriodicGait] = []
        self._switch_from = 0
        self._stride_base = 0
        self.stride_count = gait.stride_index(0.0)  # strides started since bounding began (``step``)
        self._last_speed: float | None = None
        self._speed_rate = 0.0
        self.law = params.stance_record(control_dt, foot_plane_height)
        self.swing = params.swing.record(foot_plane_height, actuator)
        self.refs = np.zeros(1, REFERENCE)
        r = self.refs[0]
        r["window_x0"], r["window_x1"] = params.hip_x_window
        r["window_y"], r["hip_x"] = params.hip_y_window, HIP_X
        self.memory = np.zeros(1, LEG_MEMORY)
        self.memory[0]["was_stance"] = 1
        self._plans: dict[PeriodicGait, ImpulsePlan] = {}
        self._plan_for: PeriodicGait | None = None
        self._plan: np.ndarray | None = None
        self._torque_rows = params.qp.torque_limit is not None
        self.mpc: PredictiveStance | None = None
        self._momentum: CentroidalView | None = None
        self.plan_time = 0.0  # s, wall time of the MPC's plans (momentum, problem, PIQP)
        self._aligned = params.mpc.aligned
        if params.stance_law == "mpc":
            sw = params.swing
            xy = nominal_feet_xy()
            offsets = [sw.foothold_offset_front] * 2 + [sw.foothold_offset_rear] * 2
            neutral = np.column_stack([xy[:, 0] + offsets, xy[:, 1], np.zeros(4)])
            slip = (params.slip.a1, params.slip.a2, params.slip.a3, params.slip.a4)
            rec = settings_record(
                params.mpc, params.mass, params.inertia, slip, foot_plane_height, HIP_X, neutral, params.pitch.scale
            )
            self.mpc = PredictiveStance(params.mpc, rec)
            if params.mpc.rates == "momentum":
                self._momentum = CentroidalView(build_pinocchio_model())
        # the last TICK_RING ticks' records, each an array of its own (aligned floats: ``Plant``'s buffers)
        self._ticks = [np.zeros(1, TICK) for _ in range(TICK_RING)]
        self._next = 0

    def restart_solvers(self) -> None:
        """The force QP's and the MPC's PIQP solvers start afresh at their next solve (at the end of a
        run's hold, where a warm start continues: ``pipeline.sim.simulate``)."""
        self.qp.restart_solvers()
        if self.mpc is not None:
            self.mpc.restart_solvers()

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

    def _plan_of(self, gait: PeriodicGait, state: np.ndarray) -> np.ndarray:
        """The ``PLAN`` record of ``gait``'s impulse plan, made once per gait (from the COM offset of its
        first tick)."""
        plan = self._plans.get(gait)
        if plan is None:
            s = state[0]
            com_x = float((s["rotation"].T @ (s["com"] - s["position"]))[0])
            p = self.p
            plan = ImpulsePlan(
                gait.duty_factors[0],
                gait.duty_factors[2],
                (gait.offsets[2] - gait.offsets[0]) % 1.0,
                gait.stride_duration,
                p.mass,
                p.inertia[1],
                com_x,
                HIP_X,
                p.pitch.mean_pitch,
                p.impulse.profile_exponent,
                p.impulse.pitch_freedom,
                p.impulse.max_pitch_amplitude,
            )
            self._plans[gait] = plan
        return plan.record

    # --- one tick ------------------------------------------------------------------------------
    def step(self, state: np.ndarray, time: float, speed: float) -> np.ndarray:
        """The ``TICK`` record (joint command and what was decided) for the robot-state record ``state``
        (``controller.kinematics.STATE``) at simulation ``time`` (s, the state's) and commanded forward
        ``speed`` (m/s, along the heading).  The record stays valid for ``TICK_RING`` ticks."""
        if self._last_speed is not None:
            self._speed_rate = (speed - self._last_speed) / self.dt
        self._last_speed = speed
        tick = self._ticks[self._next]
        self._next = (self._next + 1) % TICK_RING
        tg = self._gait_time(time)
        gait = self.gait
        if gait is not self._plan_for:
            self._plan, self._plan_for = self._plan_of(gait, state), gait

        # 1-3. gait phase, references, the stance pair's hip reference and wrench (the MPC: from its plan)
        mask, self.stride_count, pair = plan_tick(
            state, tick, self.refs, gait.record, self.law, self._plan, tg, speed, self._speed_rate, self._stride_base
        )
        mpc = self.mpc
        if mpc is not None:
            yaw = float(self.refs[0]["yaw"])
            stride_tick = None
            if self._aligned:
                stride_tick = int(round(tick[0]["stride_phase"] * gait.stride_duration / self.dt))
            if mpc.due(stride_tick):
                t0 = wallclock.perf_counter()
                seen = state if self._momentum is None else self._momentum.view(state)
                since = self.dt * max(mpc.ticks_since_solve, 1)
                speed_ref = mpc.speed_reference(speed, seen, since, yaw)
                bias = mpc.hip_bias(state, gait, tg, speed, since)
                mpc.solve(seen, gait, tg, speed_ref, self._speed_rate, self._plan, yaw, bias)
                self.plan_time += wallclock.perf_counter() - t0
            mpc.tick()
        if mpc is not None and pair:
            plan_wrench(state, tick, mpc.groups, mpc.plan, mpc.settings, tg)

        # 3. force QP over the scheduled stance feet
        if pair:
            s = state[0]
            jacobians = s["leg_jacobian"] if self._torque_rows else None
            # the stance joint PD's damping takes this much of each joint's limit
            reserve = stance_reserve(state, self.refs, self.law) if self._torque_rows else None
            if self.qp.solve_tick(mask, state, tick, jacobians, reserve):
                self.qp_failures_in_a_row = 0
            else:
                tick[0]["qp_ok"] = 0
                self.qp_failures_in_a_row += 1
        else:
            self.qp.reset()

        # 4-5. legs
        legs(state, tick, self.refs, self.memory, self.swing, self.law, gait.record)
        return tick
