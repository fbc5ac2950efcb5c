"""Swing legs: a cycloid foot trajectory from lift-off to a Raibert foot placement, followed by a Cartesian
PD force through J^T and joint targets from the leg's inverse kinematics.

Positions in the world frame (m), velocities m/s, times s.  The authors' law (docs/sources.md, "Swing leg"):
x and y follow a cycloid start + (end - start)(s - sin s)/(2 pi), z rises by the step height h with
(1 - cos s)/2, with s = 2 pi * swing phase; the end point is recomputed every tick (neutral-point
stepping plus a small feedback on the speed error).

The laws are compiled (``cycloid_point``, ``raibert_foothold``, ``swing_leg``) and called per tick by
the controller (``controller.bounding``); ``cycloid`` and ``foothold`` are their Python entry points.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numba import njit

from controller.linalg import solve3
from robot.legs import ik
from robot.schema import Gain, number, section

_jit = njit(cache=True)
PROFILES = ("cycloid", "cubic", "trapezoid")  # the swing's horizontal profiles, by their record index
PROFILE_CYCLOID, PROFILE_CUBIC, PROFILE_TRAPEZOID = (PROFILES.index(n) for n in PROFILES)

#: the swing parameters as the compiled legs read them (``SwingParameters.record``): per leg the
#: foothold's neutral point (heading frame, from the trunk origin), the hip joint (trunk frame), the
#: side (+1 left), the forward Raibert gain; and the scalars
SWING = np.dtype(
    [
        ("neutral", "f8", (4, 3)),
        ("hip_offset", "f8", (4, 3)),
        ("side", "f8", 4),
        ("k_forward", "f8", 4),
        ("k_lateral", "f8"),
        ("step_height", "f8"),
        ("step_speed", "f8"),  # m/s: the bump's peak vertical speed at most (0: no limit)
        ("step_acceleration", "f8"),  # m/s^2: the bump's peak vertical acceleration at most (0: no limit)
        ("touchdown_z", "f8"),  # world height of the swing's end point, m
        ("descent", "f8"),  # m/s, the foot's downward speed at the end of the swing
        ("servo", "f8"),  # the touchdown servo's gain (0: off)
        ("profile", "u1"),  # the horizontal profile: 0 cycloid, 1 cubic, 2 trapezoid (``PROFILES``)
        ("gain_ramp", "f8"),  # s: the joint PD's gains grow over the swing's first gain_ramp s (0: off)
        ("servo_speed", "f8"),  # m/s: its height per second of timing error without a descent speed
        ("trim_limit", "f8"),  # m
        ("kp_cartesian", "f8"),
        ("kd_cartesian", "f8"),
        ("joint_kp", "f8", 3),
        ("joint_kd", "f8", 3),
        ("early_contact", "f8"),  # NaN: off
        ("abduction", "f8"),
        ("thigh", "f8"),
        ("calf", "f8"),
        ("torque_budget", "f8"),  # N m: the joint PD's gains shrink to keep the torque asked within it (0: off)
        ("joint_speed_limit", "f8"),  # rad/s: a swing joint's rate target and push stop at it (0: off)
        # the joints' actuator as the feed-forward compensates it (robot.actuator): reflected rotor inertia
        # kg m^2, Coulomb friction N m, viscous friction N m s/rad (all 0: no compensation)
        ("armature", "f8"),
        ("coulomb", "f8"),
        ("viscous", "f8"),
    ]
)

#: rad/s: below this planned joint rate the Coulomb compensation grows linearly from 0 (no chatter at rest)
COULOMB_RATE = 0.5


@section
class SwingParameters:
    """The swing legs' law and gains (authors' values, docs/sources.md, "Swing leg", except where noted)."""

    step_height: number(ge=0.0, le=0.2, unit="m") = 0.08  # h
    # The bump's peak vertical speed (pi h / swing time) at most this, m/s: a shorter swing steps lower,
    # so its knee stays within the A1's 21 rad/s (not in the authors' code).  None: h at every swing.
    step_speed: number(gt=0.0, le=10.0, unit="m/s") | None = None
    # The bump's peak vertical acceleration (2 pi^2 h / swing time^2) at most this, m/s^2: h is kept for
    # the long swings and falls with the square of a short swing's time, so a short swing's knee stays
    # within the A1's 21 rad/s without lowering the step of the longer ones (not in the authors' code).
    # Short swings step far lower than under the speed cap: at 55 m/s^2, 8 cm from 0.17 s, 2.8 cm at
    # 0.10 s and 1.4 cm at 0.07 s (a 1.5 m/s speed cap: 4.8 and 3.3 cm).
    # None: no such limit.  Both limits may apply; the lower step wins.
    step_acceleration: number(gt=0.0, le=500.0, unit="m/s^2") | None = None
    # Raibert feedback gains on the speed error (authors': 0.005 front, 0.001 rear, 0.005 lateral), s
    k_forward_front: number(ge=0.0, le=0.5, unit="s") = 0.005
    k_forward_rear: number(ge=0.0, le=0.5, unit="s") = 0.001
    k_lateral: number(ge=0.0, le=0.5, unit="s") = 0.005
    # The swing ends this high above the ground (m) and the stance force brings the foot down: a swing
    # aimed at the ground landed about 4 ticks early (the swing PD lags its target).
    touchdown_height: number(ge=-0.05, le=0.05, unit="m") = 0.003
    # The foot's downward speed as the swing ends, m/s (0: the cycloid's, which creeps the last
    # centimetres, so the lagging foot lands early by a share of the swing that grows with its length).
    touchdown_speed: number(ge=0.0, le=2.0, unit="m/s") = 0.0
    # Touchdown servo (not in the authors' code): the share of each landing's timing error against the
    # schedule (from the foot sensor) that the leg's next swing corrects by ending higher (early landing)
    # or lower (late), the error times the descent speed (or 0.3 m/s), within +-trim_limit.  0: off.
    touchdown_servo: number(ge=0.0, le=1.0) = 0.0
    # The foot's progress along the swing (x, y, and the base height under the bump): "cycloid" (the
    # authors'), "cubic" (3 s^2 - 2 s^3: a lower peak speed, so the swing's joints stay slower) or
    # "trapezoid" (the speed rising linearly over the first quarter, held, falling over the last: peak speed
    # 4/3 of the mean and peak acceleration 16/3 mean/T, the cubic's 1.5 and 6).
    profile: Literal["cycloid", "cubic", "trapezoid"] = "cycloid"
    # The swing joint PD's gains grow linearly over the swing's first gain_ramp s (from a tenth): at
    # lift-off the unloaded leg moves fast while the command of a tick ago applies, and the full gains
    # asked for more than 33.5 N m at the knee (not in the authors' code).  0: full gains at once.
    gain_ramp: number(ge=0.0, le=0.2, unit="s") = 0.0
    trim_limit: number(ge=0.0, le=0.05, unit="m") = 0.02
    # Foothold offsets along the heading from the hip's neutral point, front and rear pairs, m.  The A1's
    # knees point backward, so a foot carried behind its hip needs less knee torque for the same force:
    # with the rear feet 4 cm back the rear knees stay under 33.5 N m at 2.5 m/s (under the hip they
    # needed about 40 N m at the 95th percentile and the bound failed above about 1.6 m/s).
    foothold_offset_front: number(ge=-0.15, le=0.15, unit="m") = 0.0
    foothold_offset_rear: number(ge=-0.15, le=0.15, unit="m") = -0.04
    kp_cartesian: Gain = 400.0  # N/m
    kd_cartesian: Gain = 10.0  # N s/m
    joint_kp: tuple[Gain, Gain, Gain] = (70.0, 100.0, 90.0)  # N m/rad (hip, thigh, calf)
    joint_kd: tuple[Gain, Gain, Gain] = (5.0, 5.0, 5.0)  # N m s/rad
    # Early touchdown (not in the authors' code): a swing foot that its sensor finds on the ground after
    # this swing phase stops swinging and waits for its scheduled stance with the stance joint gains,
    # instead of being pulled back up by the swing PD (which made it bounce).  None disables.
    early_contact_phase: number(ge=0.0, le=1.0) | None = 0.75
    # The torque a swing joint may ask for at the tick's state, N m: where feed-forward plus the joint PD
    # would exceed it, the PD's gains shrink for that joint and tick (the controller respects the A1's
    # 33.5 N m instead of leaning on the clamp).  None: no budget (the authors').
    torque_budget: number(gt=0.0, le=100.0, unit="N m") | None = None
    # A swing joint's speed governor, rad/s (not in the authors' code): its rate target is held within
    # +-limit, and a joint already moving faster than the limit gets none of the Cartesian force's torque
    # that would speed it up further.  Late in a fast swing the thigh retracts while the trunk pitches,
    # and the joint, relative to the trunk, overshot the A1's 21 rad/s at touchdown (2.5 m/s, gamma 0.18:
    # 22.2 rad/s; at 17: 20.6, docs/controller_experiments.md, "Probes at those misses").  None: no governor.
    joint_speed_limit: number(gt=0.0, le=30.0, unit="rad/s") | None = None
    # The actuator's share of the swing joints' feed-forward (not in the authors' code): the joint's
    # reflected rotor inertia times its planned acceleration (the foot's along the swing trajectory,
    # through the leg's Jacobian) plus its friction at the planned rate, from the actuator the controller
    # drives (``robot.actuator``).  On the A1's actuator the armature is about three times the calf's own
    # inertia about the knee, and the swing's feedback alone lagged so far behind a fast swing that the
    # robot could not reach 2.5 m/s.  false: none (the feedback alone).
    actuator_feedforward: bool = True

    def record(self, foot_plane_height: float, actuator=None) -> np.ndarray:
        """The ``SWING`` record of these parameters (``foot_plane_height``: the foot-centre plane, m;
        ``actuator``: the ``robot.actuator.ActuatorSettings`` of the joints, None for ideal torque sources)."""
        from robot.constants import ABDUCTION_OFFSET, CALF_LENGTH, HIP_OFFSETS, LEG_SIDE, THIGH_LENGTH

        rec = np.zeros(1, SWING)
        r = rec[0]
        offsets = np.array([self.foothold_offset_front] * 2 + [self.foothold_offset_rear] * 2)
        nominal_xy = nominal_feet_xy()
        r["neutral"] = np.column_stack([nominal_xy[:, 0] + offsets, nominal_xy[:, 1], np.zeros(4)])
        r["hip_offset"] = HIP_OFFSETS
        r["side"] = LEG_SIDE
        r["k_forward"] = [self.k_forward_front] * 2 + [self.k_forward_rear] * 2
        r["k_lateral"] = self.k_lateral
        r["step_height"] = self.step_height
        r["step_speed"] = 0.0 if self.step_speed is None else self.step_speed
        r["step_acceleration"] = 0.0 if self.step_acceleration is None else self.step_acceleration
        r["touchdown_z"] = foot_plane_height + self.touchdown_height
        r["descent"] = self.touchdown_speed
        r["profile"] = PROFILES.index(self.profile)
        r["gain_ramp"] = self.gain_ramp
        r["servo"], r["servo_speed"], r["trim_limit"] = self.touchdown_servo, 0.3, self.trim_limit
        r["kp_cartesian"], r["kd_cartesian"] = self.kp_cartesian, self.kd_cartesian
        r["joint_kp"], r["joint_kd"] = self.joint_kp, self.joint_kd
        r["early_contact"] = math.nan if self.early_contact_phase is None else self.early_contact_phase
        r["abduction"], r["thigh"], r["calf"] = ABDUCTION_OFFSET, THIGH_LENGTH, CALF_LENGTH
        r["torque_budget"] = 0.0 if self.torque_budget is None else self.torque_budget
        r["joint_speed_limit"] = 0.0 if self.joint_speed_limit is None else self.joint_speed_limit
        if self.actuator_feedforward and actuator is not None:
            r["armature"], r["coulomb"] = actuator.armature, actuator.coulomb_friction
            r["viscous"] = actuator.viscous_damping
        return rec


def nominal_feet_xy() -> np.ndarray:
    """Nominal foot positions in the trunk frame, x-y (docs/sources.md, "Swing leg": (+-0.1805, +-0.1308)), m."""
    from robot.constants import ABDUCTION_OFFSET, HIP_OFFSETS, LEG_SIDE

    return HIP_OFFSETS[:, :2] + np.array([[0.0, ABDUCTION_OFFSET * s] for s in LEG_SIDE])


# --- the laws ---------------------------------------------------------------------------------------------


@_jit
def step_height(height: float, peak_speed: float, peak_acceleration: float, swing_duration: float) -> float:
    """The bump's height (m) of a swing lasting ``swing_duration`` s: ``height`` at most, lowered so that the
    bump h (1 - cos 2 pi s) / 2 peaks at ``peak_speed`` m/s at most (pi h / t) and ``peak_acceleration``
    m/s^2 at most (2 pi^2 h / t^2); a limit of 0 or less is none."""
    h = height
    if peak_speed > 0.0:
        h = min(h, peak_speed * swing_duration / math.pi)
    if peak_acceleration > 0.0:
        h = min(h, peak_acceleration * swing_duration * swing_duration / (2.0 * math.pi * math.pi))
    return h


@_jit
def cycloid_point(
    start: np.ndarray,
    end: np.ndarray,
    phase: float,
    swing_duration: float,
    step_height: float,
    goal: np.ndarray,
    goal_velocity: np.ndarray,
    descent: float = 0.0,
    profile: int = 0,
) -> None:
    """Foot position and velocity on the cycloid at ``phase`` in [0, 1] of a swing lasting
    ``swing_duration`` s into ``goal`` and ``goal_velocity``: x, y and the base height go from ``start``
    to ``end`` with the cycloid's weight, z adds a bump of ``step_height`` m and, for a ``descent`` speed
    (m/s), the bump that makes the foot end the swing falling at that speed.  ``profile`` (an index of
    ``PROFILES``) ``PROFILE_CUBIC``: x, y and the base height with the weight 3 s^2 - 2 s^3 instead (its
    peak speed 1.5 times the mean, the cycloid's 2: the swing's joints turn slower at the same stride);
    ``PROFILE_TRAPEZOID``: the trapezoid, its speed rising linearly over the first quarter of the swing,
    held at 4/3 of the mean, falling over the last quarter."""
    ph = min(max(phase, 0.0), 1.0)
    s = 2.0 * math.pi * ph
    if profile == PROFILE_CUBIC:
        w = ph * ph * (3.0 - 2.0 * ph)
        dw = 6.0 * ph * (1.0 - ph) / swing_duration
    elif profile == PROFILE_TRAPEZOID:
        ramp, peak = 0.25, 4.0 / 3.0  # the ramps' share of the swing, the held speed over the mean
        if ph < ramp:
            w, dw = peak * ph * ph / (2.0 * ramp), peak * ph / ramp
        elif ph <= 1.0 - ramp:
            w, dw = peak * (ph - 0.5 * ramp), peak
        else:
            w, dw = 1.0 - peak * (1.0 - ph) ** 2 / (2.0 * ramp), peak * (1.0 - ph) / ramp
        dw /= swing_duration
    else:
        w = (s - math.sin(s)) / (2.0 * math.pi)
        dw = (1.0 - math.cos(s)) / swing_duration
    for i in range(3):
        delta = end[i] - start[i]
        goal[i] = start[i] + delta * w
        goal_velocity[i] = delta * dw
    goal[2] += step_height * (1.0 - math.cos(s)) / 2.0
    goal_velocity[2] += step_height * math.pi * math.sin(s) / swing_duration
    if descent > 0.0:
        # + descent T ph^2 (1 - ph): zero at both ends, flat at the start, falling at ``descent`` at the end
        goal[2] += descent * swing_duration * ph * ph * (1.0 - ph)
        goal_velocity[2] += descent * ph * (2.0 - 3.0 * ph)


@_jit
def cycloid_acceleration(
    start: np.ndarray,
    end: np.ndarray,
    phase: float,
    swing_duration: float,
    step_height: float,
    acceleration: np.ndarray,
    descent: float = 0.0,
    profile: int = 0,
) -> None:
    """The time derivative of ``cycloid_point``'s velocity (the ends held still), m/s^2, into
    ``acceleration``; zero outside the swing (phase outside [0, 1], where the point is held)."""
    if phase < 0.0 or phase > 1.0:
        for i in range(3):
            acceleration[i] = 0.0
        return
    ph, T2 = phase, swing_duration * swing_duration
    s = 2.0 * math.pi * ph
    if profile == PROFILE_CUBIC:
        ddw = 6.0 * (1.0 - 2.0 * ph) / T2
    elif profile == PROFILE_TRAPEZOID:
        ramp, peak = 0.25, 4.0 / 3.0
        ddw = peak / ramp / T2 if ph < ramp else (0.0 if ph <= 1.0 - ramp else -peak / ramp / T2)
    else:
        ddw = 2.0 * math.pi * math.sin(s) / T2
    for i in range(3):
        acceleration[i] = (end[i] - start[i]) * ddw
    acceleration[2] += step_height * 2.0 * math.pi * math.pi * math.cos(s) / T2
    if descent > 0.0:
        acceleration[2] += descent * (2.0 - 6.0 * ph) / swing_duration


@_jit
def raibert_foothold(
    position: np.ndarray,
    velocity: np.ndarray,
    velocity_goal: np.ndarray,
    heading: np.ndarray,
    neutral: np.ndarray,
    k_forward: float,
    k_lateral: float,
    lead: float,
    ground_z: float,
    end: np.ndarray,
) -> None:
    """Touchdown point (world, m) into ``end``: the neutral point (``neutral``, heading frame, from the
    trunk origin ``position``) moved by the trunk's ``velocity`` over ``lead`` s (the rest of the swing
    plus half a stance), plus feedback on the error to ``velocity_goal``; at height ``ground_z``."""
    for i in range(3):
        end[i] = position[i] + (heading[i, 0] * neutral[0] + heading[i, 1] * neutral[1] + heading[i, 2] * neutral[2])
    end[0] += velocity[0] * lead + k_forward * (velocity[0] - velocity_goal[0])
    end[1] += velocity[1] * lead + k_lateral * (velocity[1] - velocity_goal[1])
    end[2] = ground_z


@_jit
def swing_leg(
    state: np.ndarray,
    leg: int,
    start: np.ndarray,
    phase: float,
    stance_time: float,
    swing_time: float,
    heading: np.ndarray,
    v_cmd: np.ndarray,
    swing: np.ndarray,
    tick: np.ndarray,
    trim: float = 0.0,
) -> None:
    """One swing leg's command into ``tick`` (a tick record: ``tau_ff``, ``q_des``, ``qd_des``, ``kp``,
    ``kd``, ``foot_target``): the cycloid from the lift-off point ``start`` to the Raibert foothold at
    swing ``phase``, a Cartesian PD force towards it through J^T, joint rates by damped least squares of
    the foot's velocity relative to the trunk, joint targets by IK.  ``state``: the robot-state record
    (``controller.kinematics.STATE``); ``swing``: the ``SWING`` record; ``trim``: the end height's
    correction (m, the touchdown servo's)."""
    s, p, out = state[0], swing[0], tick[0]
    position, velocity, omega, rotation = s.position, s.velocity, s.omega, s.rotation
    foot, foot_vel, jac = s.foot_position[leg], s.foot_velocity[leg], s.leg_jacobian[leg]
    j0 = 3 * leg
    lead = (1.0 - phase) * swing_time + 0.5 * stance_time
    end = np.empty(3)
    raibert_foothold(
        position,
        velocity,
        v_cmd,
        heading,
        p.neutral[leg],
        p.k_forward[leg],
        p.k_lateral,
        lead,
        p.touchdown_z + trim,
        end,
    )
    goal = np.empty(3)
    goal_vel = np.empty(3)
    height = step_height(p.step_height, p.step_speed, p.step_acceleration, swing_time)
    cycloid_point(start, end, phase, swing_time, height, goal, goal_vel, p.descent, p.profile)
    f = np.empty(3)
    rel = np.empty(3)
    for i in range(3):
        f[i] = p.kp_cartesian * (goal[i] - foot[i]) + p.kd_cartesian * (goal_vel[i] - foot_vel[i])
        out.foot_target[leg, i] = goal[i]
        rel[i] = foot[i] - position[i]
    for j in range(3):
        acc = 0.0
        for i in range(3):
            acc += jac[i, j] * f[i]
        out.tau_ff[j0 + j] = acc
    # joint rates: damped least squares of the foot's velocity relative to the trunk
    relative = np.empty(3)
    relative[0] = goal_vel[0] - velocity[0] - (omega[1] * rel[2] - omega[2] * rel[1])
    relative[1] = goal_vel[1] - velocity[1] - (omega[2] * rel[0] - omega[0] * rel[2])
    relative[2] = goal_vel[2] - velocity[2] - (omega[0] * rel[1] - omega[1] * rel[0])
    normal = np.empty((3, 3))
    rhs = np.empty(3)
    for a in range(3):
        acc = 0.0
        for i in range(3):
            acc += jac[i, a] * relative[i]
        rhs[a] = acc
        for b in range(3):
            acc = 0.0
            for i in range(3):
                acc += jac[i, a] * jac[i, b]
            normal[a, b] = acc + (1e-6 if a == b else 0.0)
    rates = solve3(normal, rhs)
    if p.armature > 0.0 or p.coulomb > 0.0 or p.viscous > 0.0:
        # the actuator's share: rotor inertia times the planned joint acceleration (the trajectory's, by the
        # same least squares; the trunk's own acceleration and the Jacobian's rate neglected) and the
        # friction at the planned rate
        goal_acc = np.empty(3)
        cycloid_acceleration(start, end, phase, swing_time, height, goal_acc, p.descent, p.profile)
        for a in range(3):
            acc = 0.0
            for i in range(3):
                acc += jac[i, a] * goal_acc[i]
            rhs[a] = acc
        joint_acc = solve3(normal, rhs)
        for j in range(3):
            coulomb = p.coulomb * min(max(rates[j] / COULOMB_RATE, -1.0), 1.0)
            out.tau_ff[j0 + j] += p.armature * joint_acc[j] + p.viscous * rates[j] + coulomb
    # joint targets: IK of the goal relative to the hip, trunk frame
    gb = np.empty(3)
    for i in range(3):
        gb[i] = (
            rotation[0, i] * (goal[0] - position[0])
            + rotation[1, i] * (goal[1] - position[1])
            + rotation[2, i] * (goal[2] - position[2])
            - p.hip_offset[leg, i]
        )
    q1, q2, q3, _ = ik(gb[0], gb[1], gb[2], p.abduction * p.side[leg], p.thigh, p.calf)
    out.q_des[j0], out.q_des[j0 + 1], out.q_des[j0 + 2] = q1, q2, q3
    limit = p.joint_speed_limit
    for i in range(3):
        if limit > 0.0:
            # the speed governor: the rate target within +-limit, and no push on a joint beyond it
            rates[i] = min(max(rates[i], -limit), limit)
            v = s.joint_velocity[j0 + i]
            if abs(v) > limit and out.tau_ff[j0 + i] * v > 0.0:
                out.tau_ff[j0 + i] = 0.0
        out.qd_des[j0 + i] = rates[i]
        kp, kd = p.joint_kp[i], p.joint_kd[i]
        if p.gain_ramp > 0.0:
            # the joint PD's gains grow over the swing's first ``gain_ramp`` s (the leg, just unloaded,
            # moves fast while the command of one tick ago applies)
            grow = min(1.0, max(phase * swing_time / p.gain_ramp, 0.1))
            kp, kd = kp * grow, kd * grow
        if p.torque_budget > 0.0:
            # the torque asked at this state within the budget: shrink the PD part where it would not fit
            pd = kp * (out.q_des[j0 + i] - s.joint_position[j0 + i]) + kd * (rates[i] - s.joint_velocity[j0 + i])
            room = p.torque_budget - abs(out.tau_ff[j0 + i])
            if abs(pd) > room:
                if room <= 0.0:
                    scale = 0.0
                    out.tau_ff[j0 + i] = math.copysign(p.torque_budget, out.tau_ff[j0 + i])
                else:
                    scale = room / abs(pd)
                kp, kd = kp * scale, kd * scale
        out.kp[j0 + i] = kp
        out.kd[j0 + i] = kd


# --- Python entry points ----------------------------------------------------------------------------------


def cycloid(
    start: np.ndarray,
    end: np.ndarray,
    phase: float,
    swing_duration: float,
    step_height: float,
    descent: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Foot position and velocity (world, m and m/s) on the cycloid (``cycloid_point``) from ``start`` to
    ``end`` (3,) at ``phase`` of a swing lasting ``swing_duration`` s, ending at ``descent`` m/s down."""
    if not swing_duration > 0.0:
        raise ValueError(f"swing_duration must be > 0 s, got {swing_duration}")
    goal, vel = np.empty(3), np.empty(3)
    cycloid_point(
        np.asarray(start, float),
        np.asarray(end, float),
        float(phase),
        float(swing_duration),
        float(step_height),
        goal,
        vel,
        float(descent),
    )
    return goal, vel


def foothold(*args) -> np.ndarray:
    """The Raibert touchdown point (world frame, m) for ``raibert_foothold``'s arguments but ``end``:
    (position, velocity, velocity_goal, heading, neutral, k_forward, k_lateral, lead, ground_z)."""
    if len(args) != 9:
        raise TypeError(f"foothold takes raibert_foothold's 9 inputs, got {len(args)}")
    arrays = (np.asarray(a, dtype=float) for a in args[:5])
    end = np.empty(3)
    raibert_foothold(*arrays, *(float(a) for a in args[5:]), end)
    return end
