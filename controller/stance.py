"""The stance pair's reference and force law: the SLIP hip-height law (paper eq. 2), the tick's references
(heading, desired orientation, hip targets), the impulse law's desired wrench, the authors' PD law, and the
stance legs' torques.

Frames: world (x forward, y left, z up) unless a name says body or heading (the yaw-only frame).  Heights
of the SLIP law are measured to the plane of the foot-sphere centres, as the authors' estimator measures
them (docs/sources.md, "State and heights"): a3 = 0.30 m is the hip height above the foot centres, about 0.02 m less
than above the ground.  Forces N, moments N m about the whole-body centre of mass.

Two laws give the desired wrench of the stance pair (``ControllerParams.stance_law``):

* ``"impulse"`` (default): built at force level.  Vertical: a planned impulse profile per stance that
  carries the stride's weight (``ImpulsePlan``), plus the stance hip's PD on paper eq. 2.  Forward: the
  speed PD, and the pitch PD through the horizontal force.  Moment: the one the pair's feet produce with
  that force (so the QP is asked for a wrench two feet can give), plus roll and yaw PD.
* ``"authors"``: the authors' PD laws on the trunk accelerations, b_d = [m (a - g); R I R^T alpha].

The per-tick laws are compiled (``slip_height``, ``references``, ``impulse_stance``, ``stance_torque``);
``hip_height_reference`` and ``ImpulsePlan``'s methods are their Python entry points.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numba import njit

from controller.linalg import cross, mat_mul, mat_tvec, mat_vec, pitch_of, rotation_log
from robot.constants import GRAVITY
from robot.schema import number, section

_jit = njit(cache=True)

# --- paper eq. 2 ------------------------------------------------------------------------------------------


@section
class SlipCoefficients:
    """Coefficients of paper eq. 2 (the authors' values, docs/sources.md, "Hip-height law (eq. 2)"): dip amplitude
    a1 + a2 v (m), offset a3 - a4 v (m), v the commanded forward speed (m/s)."""

    a1: number(ge=0.0, le=0.1, unit="m") = 0.01
    a2: number(ge=0.0, le=0.1, unit="s") = 0.0025
    a3: number(gt=0.1, le=0.4, unit="m") = 0.30
    a4: number(ge=0.0, le=0.1, unit="s") = 0.01


@_jit
def slip_height(
    time_in_stance: float, stance_duration: float, speed: float, a1: float, a2: float, a3: float, a4: float
) -> tuple[float, float]:
    """Paper eq. 2: desired hip height above the foot-centre plane (m) and its rate (m/s),
    z = -(a1 + a2 v) sin(pi t_s / (T gamma)) + (a3 - a4 v)."""
    s = min(max(time_in_stance / stance_duration, 0.0), 1.0)
    amplitude = a1 + a2 * speed
    z = -amplitude * math.sin(math.pi * s) + (a3 - a4 * speed)
    zd = -amplitude * math.pi / stance_duration * math.cos(math.pi * s) if s < 1.0 else 0.0
    return z, zd


def hip_height_reference(
    time_in_stance: float, stance_duration: float, speed: float, c: SlipCoefficients
) -> tuple[float, float]:
    """Desired height (m, above the foot-centre plane) and vertical velocity (m/s) of the stance pair's
    hip centre, paper eq. 2 (``slip_height``)."""
    if not stance_duration > 0.0:
        raise ValueError(f"stance_duration must be > 0 s, got {stance_duration}")
    return slip_height(float(time_in_stance), float(stance_duration), float(speed), c.a1, c.a2, c.a3, c.a4)


# --- the tick's references --------------------------------------------------------------------------------

#: the references of a tick and the pair hip targets they carry across ticks (``references``)
REFERENCE = np.dtype(
    [
        ("heading", "f8", (3, 3)),  # yaw-only frame, heading to world
        ("rot_des", "f8", (3, 3)),  # desired orientation: heading, then the pitch reference about its y
        ("v_cmd", "f8", 3),  # commanded velocity, world, m/s
        ("omega_des", "f8", 3),  # desired angular velocity, world, rad/s
        ("hip_targets", "f8", (2, 2)),  # front, rear pair hip centre targets (x, y), world, m
        ("started", "u1"),  # hip targets and the heading set
        ("yaw", "f8"),  # the commanded heading: the trunk's yaw when the controller started, rad
        ("window_x0", "f8"),  # hip targets stay within +-(window_x0 + window_x1 |v|) m of the measured hips
        ("window_x1", "f8"),
        ("window_y", "f8"),  # ... and +-window_y m sideways
        ("hip_x", "f8"),  # hip centres at +-hip_x along the trunk, m
    ]
)


@_jit
def references(
    state: np.ndarray, refs: np.ndarray, speed: float, dt: float, pitch_ref: float, pitch_rate_ref: float
) -> None:
    """Step 2 of a tick: the heading frame (the commanded yaw: the trunk's when the controller started, as
    the authors' controller holds it), the commanded velocity along it, the desired orientation (heading,
    then ``pitch_ref`` about its y) and angular velocity; and the pair hip targets, which integrate the
    command within a window of the measured hips.  ``state``: the robot-state record; ``refs``: a
    ``REFERENCE`` record (updated)."""
    s, r = state[0], refs[0]
    rotation, position = s.rotation, s.position
    heading, v_cmd, rot_des, omega_des, hip_targets = r.heading, r.v_cmd, r.rot_des, r.omega_des, r.hip_targets
    window_x = r.window_x0 + r.window_x1 * abs(speed)
    if not r.started:
        r.yaw = math.atan2(rotation[1, 0], rotation[0, 0])
    yaw = r.yaw
    c, sn = math.cos(yaw), math.sin(yaw)
    heading[:, :] = 0.0
    heading[0, 0], heading[0, 1], heading[1, 0], heading[1, 1], heading[2, 2] = c, -sn, sn, c, 1.0
    for i in range(3):
        v_cmd[i] = heading[i, 0] * speed
    cp, sp = math.cos(pitch_ref), math.sin(pitch_ref)
    # heading times the rotation by pitch_ref about y
    for i in range(3):
        rot_des[i, 0] = heading[i, 0] * cp - heading[i, 2] * sp
        rot_des[i, 1] = heading[i, 1]
        rot_des[i, 2] = heading[i, 0] * sp + heading[i, 2] * cp
        omega_des[i] = heading[i, 1] * pitch_rate_ref
    for k in range(2):
        sign = 1.0 if k == 0 else -1.0
        hx = position[0] + sign * r.hip_x * rotation[0, 0]
        hy = position[1] + sign * r.hip_x * rotation[1, 0]
        if not r.started:
            hip_targets[k, 0], hip_targets[k, 1] = hx, hy
        tx = hip_targets[k, 0] + v_cmd[0] * dt
        ty = hip_targets[k, 1] + v_cmd[1] * dt
        hip_targets[k, 0] = min(max(tx, hx - window_x), hx + window_x)
        hip_targets[k, 1] = min(max(ty, hy - r.window_y), hy + r.window_y)
    r.started = 1


# --- the impulse law --------------------------------------------------------------------------------------

#: an impulse plan as the compiled law reads it (``ImpulsePlan.record``)
PLAN_SAMPLES = 800
PLAN = np.dtype(
    [
        ("share_front", "f8"),  # of the stride's weight impulse
        ("share_rear", "f8"),
        ("duty_front", "f8"),
        ("duty_rear", "f8"),
        ("stride_duration", "f8"),  # s
        ("profile_mean", "f8"),  # mean of sin^p over a stance
        ("exponent", "f8"),  # p
        ("balance", "f8"),  # 1 - pitch freedom: the share of the planned moment cancelled by Fx
        ("mass", "f8"),  # kg
        ("angle", "f8", PLAN_SAMPLES),  # pitch at (i + 0.5) / n of the stride, rad
        ("rate", "f8", PLAN_SAMPLES),  # pitch rate, rad/s
    ]
)

#: the stance laws' constants (``ControllerParams.stance_record``)
STANCE = np.dtype(
    [
        ("law", "i8"),  # STANCE_LAWS index: 0 impulse, 1 authors, 2 mpc
        ("pitch_law", "i8"),  # PITCH_LAWS index: 0 impulse, 1 authors, 2 level
        ("pitch_scale", "f8"),
        ("dt", "f8"),  # control tick, s
        ("mass", "f8"),  # SRB, kg
        ("inertia", "f8", 3),  # SRB, body diagonal, kg m^2
        ("pitch_force_kp", "f8"),
        ("pitch_force_kd", "f8"),
        ("share_gain", "f8"),
        ("share_max", "f8"),
        ("slip", "f8", 4),  # a1..a4 of eq. 2
        ("foot_plane", "f8"),  # height of the foot-centre plane above the world origin, m
        ("late_phase", "f8"),
        ("feedforward", "u1"),  # eq. 2's rate feeds the hip's desired velocity
        ("gains", "f8", (2, 2, 4, 3)),  # (front, rear) x (early, late): kp, kd of the hip; kp, kd orientation
        ("linear_limit", "f8", 3),  # m/s^2
        ("angular_limit", "f8", 3),  # rad/s^2
        ("velocity_window", "f8", 2),  # authors' law: v_des within +-(x, y) m/s of v
        ("hip_x", "f8"),  # hip centres at +-hip_x along the trunk, m
        ("force_ramp", "f8"),  # stance forces times tanh(c * stance fraction); 0 disables
        ("stance_kp", "f8"),  # stance legs' joint PD, N m/rad
        ("stance_kd", "f8"),  # N m s/rad
        ("planted", "i8"),  # the stance joint PD's rate target, an index of RATE_TARGETS
        ("gravity_over_support", "u1"),  # the authors' law: b_d's gravity g / (support fraction)
    ]
)
STANCE_LAWS = ("impulse", "authors", "mpc")  # ``ControllerParams.stance_law``, by its record index:
LAW_IMPULSE, LAW_AUTHORS, LAW_MPC = (STANCE_LAWS.index(n) for n in STANCE_LAWS)
PITCH_LAWS = ("impulse", "authors", "level")  # ``PitchReference.law``, by its record index:
PITCH_IMPULSE, PITCH_AUTHORS, PITCH_LEVEL = (PITCH_LAWS.index(n) for n in PITCH_LAWS)
RATE_TARGETS = ("still", "planted", "commanded")  # ``ControllerParams.stance_joint_target``, by index:
RATE_STILL, RATE_PLANTED, RATE_COMMANDED = (RATE_TARGETS.index(n) for n in RATE_TARGETS)


@section
class PitchReference:
    """Pitch reference (rad, positive nose down) as a function of the commanded speed and the stride
    phase since front touchdown.

    ``law="impulse"`` (the default) is the free pitch oscillation that the planned stance impulses drive
    (``ImpulsePlan``), with its rate, times ``scale``; ``law="authors"`` is the authors' hand-fitted
    simulation law (``authors_pitch``), without a rate reference; ``law="level"`` asks for zero pitch.
    """

    law: Literal["impulse", "authors", "level"] = "impulse"
    scale: number(ge=0.0, le=2.0) = 1.0
    mean_pitch: number(ge=-0.5, le=0.5, unit="rad") = 0.0  # mean of the impulse law


@_jit
def authors_pitch(speed: float, stride_phase: float, scale: float) -> float:
    """The authors' simulation pitch reference (docs/sources.md, "Pitch reference": piecewise in v, continuous at
    v = 2 m/s, fitted to their T = 0.26 s, gamma = 0.4 gait): mean + amplitude cos(2 pi phase - lag),
    times ``scale``, rad."""
    v = speed
    if v < 2.0:
        mean, amp, lag = -0.05 * v, 0.05 + 0.015 * v, math.pi / (15.0 - 6.5 * v)
    else:
        mean = -0.10 - 0.01 * (v - 2.0)
        amp = 0.08 + 0.03 * (v - 2.0)
        lag = math.pi / (2.0 - 0.1 * (v - 2.0))
    return scale * (mean + amp * math.cos(2.0 * math.pi * stride_phase - lag))


@_jit
def planned_force(
    share: float, mass: float, duty: float, stride_duration: float, profile_mean: float, exponent: float, t: float
) -> float:
    """The vertical force (N) of a pair carrying ``share`` of the stride's weight impulse, ``t`` s into a
    stance of ``duty`` stride_duration, sin^exponent profile normalised by its mean ``profile_mean``."""
    share = min(max(share, 0.0), 1.0)
    frac = min(max(t / (duty * stride_duration), 0.0), 1.0)
    return share * mass * GRAVITY / duty / profile_mean * math.sin(math.pi * frac) ** exponent


@_jit
def plan_pitch(angle: np.ndarray, rate: np.ndarray, stride_phase: float) -> tuple[float, float]:
    """(pitch, pitch rate) interpolated periodically between a plan's samples, which sit at (i + 0.5) / n
    of the stride."""
    n = angle.shape[0]
    u = (stride_phase % 1.0) * n - 0.5
    i = math.floor(u)
    w = u - i
    a, b = i % n, (i + 1) % n
    return (1.0 - w) * angle[a] + w * angle[b], (1.0 - w) * rate[a] + w * rate[b]


class ImpulsePlan:
    """Vertical impulse and pitch plan of a two-pair gait (front legs 0, 1; rear legs 2, 3).

    Each pair's stance carries a vertical force F(t) = s m g (T / t_s) sin(pi t / t_s)^p / c_p (c_p the
    mean of sin^p over the stance; p = 1 is a half sine, smaller p is flatter with a lower peak), so
    that the two pairs deliver the stride's weight impulse m g T between them; the shares s cancel
    the pairs' pitching impulses about the COM (s_front = d_rear / (d_front + d_rear), d the distance
    along the trunk from the COM to the pair's hips).  The pitching moment -d F (front, nose up) and
    +d F (rear, nose down) drives the free pitch oscillation the paper lets the torso make ("allowing the
    torso to rotate freely"); integrated over the stride with zero mean rate and ``mean_pitch`` mean
    angle, it gives the pitch and pitch-rate reference.  Stride phase 0 is the front-pair touchdown.
    """

    def __init__(
        self,
        duty_front: float,
        duty_rear: float,
        rear_offset: float,
        stride_duration: float,
        mass: float,
        pitch_inertia: float,
        com_x: float,
        hip_x: float,
        mean_pitch: float = 0.0,
        profile_exponent: float = 1.0,
        pitch_freedom: float = 1.0,
        max_pitch_amplitude: float | None = None,
    ) -> None:
        samples = PLAN_SAMPLES
        self.T = stride_duration
        self.exponent = profile_exponent
        # mean of sin(pi s)^p over s in [0, 1]: the profile is normalised by it
        self.profile_mean = math.gamma((profile_exponent + 1.0) / 2.0) / (
            math.sqrt(math.pi) * math.gamma(profile_exponent / 2.0 + 1.0)
        )
        self.d_front, self.d_rear = hip_x - com_x, hip_x + com_x
        self.share_front = self.d_rear / (self.d_front + self.d_rear)
        self.share_rear = 1.0 - self.share_front
        self.mass = mass
        self.duty = (duty_front, duty_rear)
        self.offset_rear = rear_offset
        phase = (np.arange(samples) + 0.5) / samples
        moment = np.zeros(samples)
        for start, duty, share, arm in (
            (0.0, duty_front, self.share_front, -self.d_front),
            (rear_offset, duty_rear, self.share_rear, self.d_rear),
        ):
            u = (phase - start) % 1.0
            inside = u < duty
            shape = np.sin(math.pi * np.clip(u / duty, 0.0, 1.0)) ** profile_exponent
            force = share * mass * GRAVITY / duty / self.profile_mean * shape
            moment += np.where(inside, arm * force, 0.0)
        dt = stride_duration / samples
        rate = np.cumsum(moment / pitch_inertia) * dt
        rate -= rate.mean()
        angle = np.cumsum(rate) * dt
        #: peak to peak of the free oscillation (c = 1), rad; it grows as T^2
        self.free_pitch_amplitude = float(angle.max() - angle.min())
        if max_pitch_amplitude is not None and self.free_pitch_amplitude > 0.0:
            pitch_freedom = min(pitch_freedom, max_pitch_amplitude / self.free_pitch_amplitude)
        self.pitch_freedom = pitch_freedom
        rate *= pitch_freedom
        angle *= pitch_freedom
        angle += mean_pitch - angle.mean()
        rec = np.zeros(1, PLAN)
        r = rec[0]
        r["share_front"], r["share_rear"] = self.share_front, self.share_rear
        r["duty_front"], r["duty_rear"] = duty_front, duty_rear
        r["stride_duration"], r["profile_mean"], r["exponent"] = stride_duration, self.profile_mean, profile_exponent
        r["balance"], r["mass"] = 1.0 - pitch_freedom, mass
        r["angle"], r["rate"] = angle, rate
        #: the ``PLAN`` record the compiled law reads
        self.record = rec

    def vertical_force(self, pair: str, time_in_stance: float, share: float | None = None) -> float:
        """Planned vertical force of ``pair`` ("front"/"rear") at ``time_in_stance`` s, N, carrying
        ``share`` of the stride's weight impulse (default: the plan's share)."""
        duty = self.duty[0] if pair == "front" else self.duty[1]
        if share is None:
            share = self.share_front if pair == "front" else self.share_rear
        return planned_force(share, self.mass, duty, self.T, self.profile_mean, self.exponent, time_in_stance)

    def pitch(self, stride_phase: float) -> tuple[float, float]:
        """(pitch, pitch rate) reference at ``stride_phase`` in [0, 1): rad (positive nose down), rad/s."""
        r = self.record[0]
        return plan_pitch(r["angle"], r["rate"], stride_phase)

    @property
    def samples(self) -> tuple[np.ndarray, np.ndarray]:
        """(pitch, pitch rate) at the plan's samples, (i + 0.5) / n of the stride."""
        r = self.record[0]
        return r["angle"], r["rate"]

    @property
    def pitch_amplitude(self) -> float:
        """Peak-to-peak of the planned pitch, rad."""
        angle = self.record[0]["angle"]
        return float(angle.max() - angle.min())


@_jit
def impulse_wrench(
    state: np.ndarray,
    contact: np.ndarray,
    rear: bool,
    refs: np.ndarray,
    hip_des: np.ndarray,
    hip_vel_des: np.ndarray,
    gains: np.ndarray,
    law: np.ndarray,
    plan: np.ndarray,
    time_in_stance: float,
    speed_rate_acc: float,
    pitch_ref: float,
    pitch_rate_ref: float,
) -> np.ndarray:
    """Desired wrench (force; moment about the COM; world, N and N m) of the stance pair (front, or
    ``rear``) under the impulse law (module docstring).  ``gains`` (4, 3): kp, kd of the hip position
    and kp, kd of the orientation; ``law``: the ``STANCE`` record; ``plan``: the gait's ``PLAN``."""
    s, r, c, pl = state[0], refs[0], law[0], plan[0]
    rotation, position, velocity, omega, com = s.rotation, s.position, s.velocity, s.omega, s.com
    feet = s.foot_position
    heading, v_cmd = r.heading, r.v_cmd
    kp, kd, kpw, kdw = gains[0], gains[1], gains[2], gains[3]
    m = c.mass
    # the pair's mean stance foot relative to the COM
    a = 2 if rear else 0
    lever = np.empty(3)
    for i in range(3):
        if contact[a] and contact[a + 1]:
            lever[i] = (feet[a, i] + feet[a + 1, i]) / 2.0 - com[i]
        else:
            lever[i] = feet[a if contact[a] else a + 1, i] - com[i]
    height = max(-lever[2], 0.1)
    pitch_error = pitch_ref - pitch_of(rotation)
    lateral = heading[:, 1].copy()
    forward = heading[:, 0].copy()
    rate_error = pitch_rate_ref - (lateral[0] * omega[0] + lateral[1] * omega[1] + lateral[2] * omega[2])
    # vertical: the planned impulse with the pitch-corrected share, plus the stance hip's PD on eq. 2
    shift = min(max(c.share_gain * pitch_error, -c.share_max), c.share_max)
    share = pl.share_rear + shift if rear else pl.share_front - shift
    fz_plan = planned_force(
        share,
        m,
        pl.duty_rear if rear else pl.duty_front,
        pl.stride_duration,
        pl.profile_mean,
        pl.exponent,
        time_in_stance,
    )
    hip_body = np.empty(3)
    for i in range(3):
        hip_body[i] = (-1.0 if rear else 1.0) * c.hip_x * rotation[i, 0]
    hip = position + hip_body
    hip_vel = velocity + cross(omega, hip_body)
    acc = np.zeros(3)
    acc[2] = kp[2] * (hip_des[2] - hip[2]) + kd[2] * (hip_vel_des[2] - hip_vel[2])
    # horizontal, heading frame: hip-position and speed PD, plus the commanded speed's rate
    e_pos = np.empty(2)
    e_vel = np.empty(2)
    for k in range(2):
        e_pos[k] = heading[0, k] * (hip_des[0] - hip[0]) + heading[1, k] * (hip_des[1] - hip[1])
        e_vel[k] = heading[0, k] * (v_cmd[0] - velocity[0]) + heading[1, k] * (v_cmd[1] - velocity[1])
    a_xy = np.empty(2)
    for k in range(2):
        a_xy[k] = kp[k] * e_pos[k] + kd[k] * e_vel[k]
    a_xy[0] += speed_rate_acc
    for i in range(2):
        acc[i] = heading[i, 0] * a_xy[0] + heading[i, 1] * a_xy[1]
    for i in range(3):
        acc[i] = min(max(acc[i], -c.linear_limit[i]), c.linear_limit[i])
    # pitch: horizontal force balancing (1 - c) of the planned moment (front pair braking, rear pair
    # pushing), plus the pitch PD (its moment arm is the COM height)
    arm = abs(forward[0] * lever[0] + forward[1] * lever[1] + forward[2] * lever[2])
    balance = pl.balance * fz_plan * arm / height * (1.0 if rear else -1.0)
    pitch_fx = -(c.inertia[1] / height) * (c.pitch_force_kp * pitch_error + c.pitch_force_kd * rate_error)
    force = m * acc + forward * (balance + pitch_fx)
    force[2] += fz_plan
    # moment: what that force at the pair's feet gives, plus roll and yaw PD
    ang = kpw * rotation_log(mat_mul(r.rot_des, rotation.T)) + kdw * (r.omega_des - omega)
    ang_lat = lateral[0] * ang[0] + lateral[1] * ang[1] + lateral[2] * ang[2]
    for i in range(3):
        ang[i] -= lateral[i] * ang_lat
        ang[i] = min(max(ang[i], -c.angular_limit[i]), c.angular_limit[i])
    body = mat_tvec(rotation, ang)
    for i in range(3):
        body[i] *= c.inertia[i]
    moment = cross(lever, force) + mat_vec(rotation, body)
    out = np.empty(6)
    out[:3] = force
    out[3:] = moment
    return out


@_jit
def stance_reference(
    tick: np.ndarray, refs: np.ndarray, gait: np.ndarray, rear: bool, t: float, speed: float, law: np.ndarray
) -> tuple[float, float, float, int]:
    """The stance pair's (front, or ``rear``) hip reference of paper eq. 2 over its hip target, into
    ``tick`` (``hip_height_ref``, ``hip_ref``).  Returns (time in stance of the pair's leading leg, s;
    its stance duration, s; eq. 2's rate, m/s; whether the late gains apply)."""
    out, r, g, c = tick[0], refs[0], gait[0], law[0]
    a = 2 if rear else 0
    lead = a if out.contact[a] else a + 1
    stride = g.stride_duration
    t_stance = ((t / stride - g.offsets[lead]) % 1.0) * stride
    stance_duration = g.duty[lead] * stride
    z, zd = slip_height(t_stance, stance_duration, speed, c.slip[0], c.slip[1], c.slip[2], c.slip[3])
    k = 1 if rear else 0
    out.hip_height_ref = z
    out.hip_ref[0], out.hip_ref[1], out.hip_ref[2] = r.hip_targets[k, 0], r.hip_targets[k, 1], z + c.foot_plane
    # the late gains once the pair's trailing leg (front: FL; rear: RR) is past the late phase
    late = 1 if out.leg_phase[a + 1 if not rear else a] > c.late_phase else 0
    return t_stance, stance_duration, zd, late


@_jit
def impulse_stance(
    state: np.ndarray,
    tick: np.ndarray,
    refs: np.ndarray,
    gait: np.ndarray,
    law: np.ndarray,
    plan: np.ndarray,
    rear: bool,
    t: float,
    speed: float,
    speed_rate: float,
    pitch_ref: float,
    pitch_rate_ref: float,
) -> None:
    """Step 3 under the impulse law, up to the QP: the hip reference of paper eq. 2 (``stance_reference``),
    the gain case and the impulse law's wrench, into ``tick`` (``hip_height_ref``, ``hip_ref``,
    ``wrench``)."""
    out, r, g, c = tick[0], refs[0], gait[0], law[0]
    t_stance, stance_duration, zd, late = stance_reference(tick, refs, gait, rear, t, speed, law)
    hip_vel_des = np.empty(3)
    hip_vel_des[0], hip_vel_des[1] = r.v_cmd[0], r.v_cmd[1]
    hip_vel_des[2] = zd if c.feedforward else 0.0
    speed_rate_acc = speed_rate / max(2.0 * stance_duration / g.stride_duration, 0.05)
    k = 1 if rear else 0
    wrench = impulse_wrench(
        state,
        out.contact,
        rear,
        refs,
        out.hip_ref,
        hip_vel_des,
        c.gains[k, late],
        law,
        plan,
        t_stance,
        speed_rate_acc,
        pitch_ref,
        pitch_rate_ref,
    )
    for i in range(6):
        out.wrench[i] = wrench[i]


@_jit
def authors_stance(
    state: np.ndarray,
    tick: np.ndarray,
    refs: np.ndarray,
    gait: np.ndarray,
    law: np.ndarray,
    rear: bool,
    t: float,
    speed: float,
) -> None:
    """Step 3 under the authors' law, up to the QP: the hip reference of paper eq. 2, then PD accelerations
    of the trunk origin towards the COM reference that the hip reference implies (paper section II.C:
    r_com = r_hip + r_com/hip, v_com = v_hip + omega x r_com/hip), b_d = [m (a - g); R I R^T alpha],
    into ``tick`` (``hip_height_ref``, ``hip_ref``, ``wrench``)."""
    s, out, r, c, g = state[0], tick[0], refs[0], law[0], gait[0]
    rot, omega, position, velocity = s.rotation, s.omega, s.position, s.velocity
    _, _, zd, late = stance_reference(tick, refs, gait, rear, t, speed, law)
    kp, kd, kpw, kdw = c.gains[1 if rear else 0, late]
    # r_com/hip = -R hip_from_com_body, hip_from_com_body = (+-hip_x, 0, 0)
    sign = -1.0 if rear else 1.0
    com_from_hip = np.empty(3)
    for i in range(3):
        com_from_hip[i] = -(rot[i, 0] * sign * c.hip_x)
    vel_hip = np.empty(3)
    vel_hip[0], vel_hip[1], vel_hip[2] = r.v_cmd[0], r.v_cmd[1], zd if c.feedforward else 0.0
    com_ref = out.hip_ref + com_from_hip
    vel_des = vel_hip + cross(omega, com_from_hip)
    if not c.feedforward:
        vel_des[2] = 0.0
    for i in range(2):
        w = c.velocity_window[i]
        vel_des[i] = min(max(vel_des[i], velocity[i] - w), velocity[i] + w)
    acc = kp * (com_ref - position) + kd * (vel_des - velocity)
    ang = kpw * rotation_log(mat_mul(r.rot_des, rot.T)) + kdw * (r.omega_des - omega)
    for i in range(3):
        acc[i] = min(max(acc[i], -c.linear_limit[i]), c.linear_limit[i])
        ang[i] = min(max(ang[i], -c.angular_limit[i]), c.angular_limit[i])
    # b_d = [m (a - g); (R I_b R^T) alpha]
    body = mat_tvec(rot, ang)
    for i in range(3):
        body[i] *= c.inertia[i]
    moment = mat_vec(rot, body)
    # gravity: the authors' g, or (a documented change) the weight of the whole stride carried while a
    # foot is down, g / support
    gravity = GRAVITY / max(g.support, 0.05) if c.gravity_over_support else GRAVITY
    for i in range(3):
        out.wrench[i] = c.mass * (acc[i] + (gravity if i == 2 else 0.0))
        out.wrench[3 + i] = moment[i]


# --- stance torques ---------------------------------------------------------------------------------------


@_jit
def stance_torque(
    jacobian: np.ndarray,
    force: np.ndarray,
    ramp_rate: float,
    ticks: int,
    dt: float,
    stance_duration: float,
    tau: np.ndarray,
) -> None:
    """A stance leg's joint torques tau = -J^T lam (``force`` lam: ground on foot, world, N; ``jacobian``
    world-aligned d foot / d leg joints) times the authors' force ramp tanh(c t / t_stance), t = ``ticks``
    control ticks of ``dt`` s since touchdown (``ramp_rate`` c; 0 disables), into ``tau`` (3,), N m."""
    ramp = 1.0
    if ramp_rate > 0.0:
        ramp = math.tanh(ramp_rate * ticks * dt / stance_duration)
    for j in range(3):
        acc = 0.0
        for i in range(3):
            acc += jacobian[i, j] * force[i]
        tau[j] = -acc * ramp
