"""The controller's per-tick arithmetic, compiled with numba.

* the robot state a tick sees (``robot_state``: base, feet, leg Jacobians, COM, from MuJoCo's qpos/qvel;
  the ``S_*`` layout), used through ``kinematics.ChainKinematics``;
* one controller tick in three kernels that ``BoundingController.step`` calls around the force QP:
  ``tick_gait`` (gait phase, pitch reference, references), ``impulse_stance`` (paper eq. 2 hip
  reference, gain case and the impulse law's wrench) and ``legs_command`` (stance torques, swing legs,
  joint targets and gains), writing the tick's decision vector (the ``D_*`` layout);
* their parts, also used on their own: ``gait_state``, ``plan_pitch``, ``tick_references``,
  ``slip_height``, ``planned_force``, ``impulse_wrench``, ``qp_cost``/``qp_unpack``, ``rotation_log``,
  ``leg_ik_core``.

Why compiled: a control tick does a few hundred operations on 3-vectors and 3x3 matrices; as numpy calls
each costs about a microsecond of interpreter overhead, so the controller cost several times the physics
of its tick.  Here the same arithmetic runs as machine code (``./run bench`` prints the split).

Pure functions on arrays and floats, with no state of their own: the callers in ``bounding``, ``qp``,
``reference`` and ``kinematics`` own the state and pass it in (arrays the kernels update in place are
named so).  The functions are compiled on first use and cached on disk next to this file
(``__pycache__``), so only the first process after a change pays the compile time (about 15 s).  No
fast-math: IEEE arithmetic, the same numbers for the same inputs.

Conventions are the callers' (world frame, legs FR, FL, RR, RL, joints hip, thigh, calf per leg).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from robot.constants import HIP_X

#: ``leg_ik_core`` status codes
IK_OK, IK_INSIDE_ABDUCTION, IK_OUT_OF_REACH = 0, 1, 2

_jit = njit(cache=True)  # one thread runs the loop: no GIL release per call (it costs 0.05 us)


# --- the robot state a control tick sees, from MuJoCo's qpos / qvel ------------------------------------

#: layout of the state vector ``robot_state`` fills (slices; shapes in ``controller.bounding.RobotState``)
S_POSITION = slice(0, 3)
S_QUATERNION = slice(3, 7)
S_ROTATION = slice(7, 16)
S_VELOCITY = slice(16, 19)
S_OMEGA = slice(19, 22)
S_JOINT_POSITION = slice(22, 34)
S_JOINT_VELOCITY = slice(34, 46)
S_FOOT_POSITION = slice(46, 58)
S_FOOT_VELOCITY = slice(58, 70)
S_LEG_JACOBIAN = slice(70, 106)
S_COM = slice(106, 109)
S_SIZE = 109


@_jit
def _mm(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """3x3 times 3x3."""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]
    return out


@_jit
def _mv(a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """3x3 times a 3-vector."""
    out = np.empty(3)
    for i in range(3):
        out[i] = a[i, 0] * x[0] + a[i, 1] * x[1] + a[i, 2] * x[2]
    return out


@_jit
def _mtv(a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """3x3 transposed times a 3-vector."""
    out = np.empty(3)
    for i in range(3):
        out[i] = a[0, i] * x[0] + a[1, i] * x[1] + a[2, i] * x[2]
    return out


@_jit
def leg_ik_core(px: float, py: float, pz: float, l1: float, l2: float, l3: float) -> tuple[float, float, float, int]:
    """(hip, thigh, calf, status) placing the foot at (px, py, pz) relative to the hip joint (trunk frame),
    knee-backward branch; ``l1`` the signed abduction offset.  An unreachable point is clamped onto the
    workspace (``kinematics.leg_ik`` documents the clamp) and the status says which bound applied."""
    status = IK_OK
    r2 = py * py + pz * pz - l1 * l1
    if r2 < 0.0:
        status = IK_INSIDE_ABDUCTION
        r2 = 0.0
    big_l = math.sqrt(r2)
    q1 = math.atan2(pz * l1 + py * big_l, py * l1 - pz * big_l)
    b2 = px * px + r2
    cos_knee = (b2 - l2 * l2 - l3 * l3) / (2.0 * l2 * l3)
    if cos_knee < -1.0 or cos_knee > 1.0:
        if status == IK_OK:
            status = IK_OUT_OF_REACH
        cos_knee = min(1.0, max(-1.0, cos_knee))
    q3 = -math.acos(cos_knee)
    a_ = l2 + l3 * math.cos(q3)
    b_ = l3 * math.sin(q3)
    q2 = math.atan2(-a_ * px - b_ * big_l, -b_ * px + a_ * big_l)
    return q1, q2, q3, status


@_jit
def _solve3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with a x = b, 3x3, Cramer's rule (``a`` is symmetric positive definite where it is used)."""
    c00 = a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]
    c01 = a[1, 0] * a[2, 2] - a[1, 2] * a[2, 0]
    c02 = a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]
    det = a[0, 0] * c00 - a[0, 1] * c01 + a[0, 2] * c02
    x = np.empty(3)
    x[0] = (
        b[0] * c00 - a[0, 1] * (b[1] * a[2, 2] - a[1, 2] * b[2]) + a[0, 2] * (b[1] * a[2, 1] - a[1, 1] * b[2])
    ) / det
    x[1] = (
        a[0, 0] * (b[1] * a[2, 2] - a[1, 2] * b[2]) - b[0] * c01 + a[0, 2] * (a[1, 0] * b[2] - b[1] * a[2, 0])
    ) / det
    x[2] = (
        a[0, 0] * (a[1, 1] * b[2] - b[1] * a[2, 1]) - a[0, 1] * (a[1, 0] * b[2] - b[1] * a[2, 0]) + b[0] * c02
    ) / det
    return x


#: layout of the ``legs_command`` parameter vector
LP_FORCE_RAMP = 0
LP_STANCE_KP = 1
LP_STANCE_KD = 2
LP_SWING_KP_CART = 3
LP_SWING_KD_CART = 4
LP_STEP_HEIGHT = 5
LP_K_LATERAL = 6
LP_TOUCHDOWN_Z = 7
LP_EARLY_CONTACT = 8
LP_L1, LP_L2, LP_L3 = 9, 10, 11  # abduction offset, thigh, calf, m
LP_SWING_JOINT_KP = 12  # 3: hip, thigh, calf
LP_SWING_JOINT_KD = 15  # 3
LP_SIZE = 18
#: columns of ``legs_command``'s per-leg constants
LC_NEUTRAL, LC_HIP, LC_SIDE, LC_K_FORWARD, LC_SIZE = 0, 3, 6, 7, 8
#: size of ``legs_command``'s output
LEGS_OUT_SIZE = 72


@_jit
def legs_command(
    contact: np.ndarray,
    phase: np.ndarray,
    forces: np.ndarray,
    heading: np.ndarray,
    v_cmd: np.ndarray,
    x: np.ndarray,
    foot_sensor: np.ndarray,
    has_sensor: bool,
    duty: np.ndarray,
    stride_duration: float,
    dt: float,
    stance_ticks: np.ndarray,
    was_stance: np.ndarray,
    swing_start: np.ndarray,
    legs_const: np.ndarray,
    prm: np.ndarray,
    out: np.ndarray,
) -> None:
    """Joint commands of the four legs (``BoundingController._legs`` says what they are) for the state
    vector ``x`` (``S_*`` layout).

    Updates in place the controller's leg state (``stance_ticks``, ``was_stance``, ``swing_start``) and
    writes ``out`` (``LEGS_OUT_SIZE``): tau, q_des, qd_des, kp, kd (12 each) and the foot targets (4 x 3).
    ``legs_const`` (4, ``LC_SIZE``) per leg: the foothold's neutral offset (heading frame), the hip
    offset (trunk frame), the side (+1 left) and the forward Raibert gain; ``prm``: the scalars, laid
    out as the ``LP_*`` indices (``LP_EARLY_CONTACT`` NaN: no early-contact hold)."""
    position, velocity, omega = x[S_POSITION], x[S_VELOCITY], x[S_OMEGA]
    rotation = x[S_ROTATION].reshape(3, 3)
    foot_position = x[S_FOOT_POSITION].reshape(4, 3)
    foot_velocity = x[S_FOOT_VELOCITY].reshape(4, 3)
    jacobian = x[S_LEG_JACOBIAN].reshape(4, 3, 3)
    joint_position = x[S_JOINT_POSITION]
    tau, q_des, qd_des, kp, kd = out[0:12], out[12:24], out[24:36], out[36:48], out[48:60]
    targets = out[60:72].reshape(4, 3)
    if out.shape[0] >= D_SIZE:
        # the decision vector: the QP's forces beside the command
        out[D_QP_FORCES : D_QP_FORCES + 12] = forces.ravel()
    two_pi = 2.0 * math.pi
    early = prm[LP_EARLY_CONTACT]
    h = prm[LP_STEP_HEIGHT]
    f = np.empty(3)
    rel = np.empty(3)
    normal = np.empty((3, 3))
    rhs = np.empty(3)
    for leg in range(4):
        c = contact[leg]
        j0 = 3 * leg
        # stance bookkeeping: ticks since touchdown (the force ramp), swing start at lift-off
        if c:
            stance_ticks[leg] = stance_ticks[leg] + 1 if was_stance[leg] else 1
        else:
            stance_ticks[leg] = 0
            if was_stance[leg]:
                swing_start[leg, :] = foot_position[leg, :]
        was_stance[leg] = c
        swing = not c
        if swing and has_sensor and not math.isnan(early):
            # landed early: hold with the stance gains, no swing force, until the stance
            swing = not (foot_sensor[leg] and phase[leg] >= early)
        stance_time = duty[leg] * stride_duration
        swing_time = (1.0 - duty[leg]) * stride_duration
        for i in range(3):
            targets[leg, i] = foot_position[leg, i]
            q_des[j0 + i] = joint_position[j0 + i]
            qd_des[j0 + i] = 0.0
            kp[j0 + i] = prm[LP_STANCE_KP]
            kd[j0 + i] = prm[LP_STANCE_KD]
            tau[j0 + i] = 0.0
        if c:
            # stance: tau = -J^T lam, times the force ramp
            ramp = 1.0
            if prm[LP_FORCE_RAMP] > 0.0:
                ramp = math.tanh(prm[LP_FORCE_RAMP] * stance_ticks[leg] * dt / stance_time)
            for j in range(3):
                acc = 0.0
                for i in range(3):
                    acc += jacobian[leg, i, j] * forces[leg, i]
                tau[j0 + j] = -acc * ramp
        if not swing:
            continue
        # Raibert foothold under the hip's neutral point (heading frame offsets)
        lead = (1.0 - phase[leg]) * swing_time + 0.5 * stance_time
        end = np.empty(3)
        for i in range(3):
            end[i] = position[i] + (
                heading[i, 0] * legs_const[leg, LC_NEUTRAL]
                + heading[i, 1] * legs_const[leg, LC_NEUTRAL + 1]
                + heading[i, 2] * legs_const[leg, LC_NEUTRAL + 2]
            )
        end[0] += velocity[0] * lead + legs_const[leg, LC_K_FORWARD] * (velocity[0] - v_cmd[0])
        end[1] += velocity[1] * lead + prm[LP_K_LATERAL] * (velocity[1] - v_cmd[1])
        end[2] = prm[LP_TOUCHDOWN_Z]
        # the cycloid from the lift-off point
        ph = min(max(phase[leg], 0.0), 1.0)
        s = two_pi * ph
        w = (s - math.sin(s)) / two_pi
        dw = (1.0 - math.cos(s)) / swing_time
        goal = np.empty(3)
        goal_vel = np.empty(3)
        for i in range(3):
            delta = end[i] - swing_start[leg, i]
            goal[i] = swing_start[leg, i] + delta * w
            goal_vel[i] = delta * dw
        goal[2] += h * (1.0 - math.cos(s)) / 2.0
        goal_vel[2] += h * math.pi * math.sin(s) / swing_time
        # Cartesian PD force through J^T
        for i in range(3):
            f[i] = prm[LP_SWING_KP_CART] * (goal[i] - foot_position[leg, i]) + prm[LP_SWING_KD_CART] * (
                goal_vel[i] - foot_velocity[leg, i]
            )
            targets[leg, i] = goal[i]
            rel[i] = foot_position[leg, i] - position[i]
        for j in range(3):
            acc = 0.0
            for i in range(3):
                acc += jacobian[leg, i, j] * f[i]
            tau[j0 + j] = acc
        # joint rates: damped least squares of the foot's velocity relative to the trunk
        relative = np.empty(3)
        relative[0] = goal_vel[0] - velocity[0] - (omega[1] * rel[2] - omega[2] * rel[1])
        relative[1] = goal_vel[1] - velocity[1] - (omega[2] * rel[0] - omega[0] * rel[2])
        relative[2] = goal_vel[2] - velocity[2] - (omega[0] * rel[1] - omega[1] * rel[0])
        for a in range(3):
            acc = 0.0
            for i in range(3):
                acc += jacobian[leg, i, a] * relative[i]
            rhs[a] = acc
            for b in range(3):
                acc = 0.0
                for i in range(3):
                    acc += jacobian[leg, i, a] * jacobian[leg, i, b]
                normal[a, b] = acc + (1e-6 if a == b else 0.0)
        rates = _solve3(normal, rhs)
        # joint targets: IK of the goal relative to the hip, trunk frame
        gb = np.empty(3)
        for i in range(3):
            gb[i] = (
                rotation[0, i] * (goal[0] - position[0])
                + rotation[1, i] * (goal[1] - position[1])
                + rotation[2, i] * (goal[2] - position[2])
                - legs_const[leg, LC_HIP + i]
            )
        q1, q2, q3, _ = leg_ik_core(gb[0], gb[1], gb[2], prm[LP_L1] * legs_const[leg, LC_SIDE], prm[LP_L2], prm[LP_L3])
        q_des[j0] = q1
        q_des[j0 + 1] = q2
        q_des[j0 + 2] = q3
        for i in range(3):
            qd_des[j0 + i] = rates[i]
            kp[j0 + i] = prm[LP_SWING_JOINT_KP + i]
            kd[j0 + i] = prm[LP_SWING_JOINT_KD + i]


@_jit
def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@_jit
def rotation_log(r: np.ndarray) -> np.ndarray:
    """Axis-angle vector of a rotation matrix (rad)."""
    cos_angle = max(-1.0, min(1.0, (r[0, 0] + r[1, 1] + r[2, 2] - 1.0) / 2.0))
    angle = math.acos(cos_angle)
    axis = np.empty(3)
    axis[0] = r[2, 1] - r[1, 2]
    axis[1] = r[0, 2] - r[2, 0]
    axis[2] = r[1, 0] - r[0, 1]
    if angle < 1e-6:
        return 0.5 * axis
    if math.pi - angle < 1e-6:
        # near pi: the axis from the symmetric part
        k = 0
        for i in range(1, 3):
            if r[i, i] > r[k, k]:
                k = i
        mkk = (r[k, k] + 1.0) / 2.0
        out = np.empty(3)
        for i in range(3):
            out[i] = angle * ((r[i, k] + (1.0 if i == k else 0.0)) / 2.0) / math.sqrt(max(mkk, 1e-12))
        return out
    return angle / (2.0 * math.sin(angle)) * axis


@_jit
def planned_force(
    share: float, mass: float, duty: float, stride_duration: float, profile_mean: float, exponent: float, t: float
) -> float:
    """``ImpulsePlan.vertical_force``: the vertical force (N) of a pair carrying ``share`` of the
    stride's weight impulse, ``t`` s into a stance of ``duty`` stride_duration, sin^exponent profile
    normalised by its mean ``profile_mean``."""
    share = min(max(share, 0.0), 1.0)
    frac = min(max(t / (duty * stride_duration), 0.0), 1.0)
    return share * mass * 9.81 / duty / profile_mean * math.sin(math.pi * frac) ** exponent


#: layout of the ``impulse_wrench`` parameter vector: the controller's constants, the impulse plan's
#: (``ImpulsePlan``), then the tick's
(
    WP_MASS,
    WP_PITCH_INERTIA,
    WP_PITCH_FORCE_KP,
    WP_PITCH_FORCE_KD,
    WP_SHARE_GAIN,
    WP_SHARE_MAX,
    WP_SHARE_FRONT,
    WP_SHARE_REAR,
    WP_DUTY_FRONT,
    WP_DUTY_REAR,
    WP_STRIDE,
    WP_PROFILE_MEAN,
    WP_EXPONENT,
    WP_BALANCE,
    WP_SPEED_RATE_ACC,
    WP_PITCH_REF,
    WP_PITCH_RATE_REF,
    WP_TIME_IN_STANCE,
    WP_A1,  # paper eq. 2's coefficients
    WP_A2,
    WP_A3,
    WP_A4,
    WP_FOOT_PLANE,  # height of the foot-centre plane above the world origin, m
    WP_LATE_PHASE,  # stance phase after which the late gains apply
    WP_FEEDFORWARD,  # 1: eq. 2's rate feeds the hip's desired velocity
    WP_SPEED,  # the tick's commanded speed, m/s
    WP_SPEED_RATE,  # its rate, m/s^2
    WP_SIZE,
) = range(28)


@_jit
def impulse_wrench(
    x: np.ndarray,
    contact: np.ndarray,
    rear: bool,
    heading: np.ndarray,
    hip_des: np.ndarray,
    hip_vel_des: np.ndarray,
    v_cmd: np.ndarray,
    gains: np.ndarray,
    limits: np.ndarray,
    rot_des: np.ndarray,
    omega_des: np.ndarray,
    prm: np.ndarray,
) -> np.ndarray:
    """Desired wrench (force; moment about the COM; world, N and N m) of the stance pair (front, or
    ``rear``) under the impulse law (``BoundingController._impulse_wrench`` says what it is), for the
    state vector ``x`` (``S_*`` layout).  ``gains`` (4, 3): kp, kd of the hip position and kp, kd of the
    orientation; ``limits`` (3, 3): linear and angular acceleration limits and the SRB inertia (body
    diagonal); ``prm``: the scalars, laid out as the ``WP_*`` indices."""
    rotation = x[S_ROTATION].reshape(3, 3)
    position, velocity, omega, com = x[S_POSITION], x[S_VELOCITY], x[S_OMEGA], x[S_COM]
    feet = x[S_FOOT_POSITION].reshape(4, 3)
    kp, kd, kpw, kdw = gains[0], gains[1], gains[2], gains[3]
    m = prm[WP_MASS]
    # the pair's mean stance foot relative to the COM
    a = 2 if rear else 0
    lever = np.empty(3)
    for i in range(3):
        if contact[a] and contact[a + 1]:
            lever[i] = (feet[a, i] + feet[a + 1, i]) / 2.0 - com[i]
        else:
            lever[i] = feet[a if contact[a] else a + 1, i] - com[i]
    height = max(-lever[2], 0.1)
    pitch_error = prm[WP_PITCH_REF] - math.asin(max(-1.0, min(1.0, -rotation[2, 0])))
    lateral = heading[:, 1].copy()
    forward = heading[:, 0].copy()
    rate_error = prm[WP_PITCH_RATE_REF] - (lateral[0] * omega[0] + lateral[1] * omega[1] + lateral[2] * omega[2])
    # vertical: the planned impulse with the pitch-corrected share, plus the stance hip's PD on eq. 2
    shift = min(max(prm[WP_SHARE_GAIN] * pitch_error, -prm[WP_SHARE_MAX]), prm[WP_SHARE_MAX])
    share = prm[WP_SHARE_REAR] + shift if rear else prm[WP_SHARE_FRONT] - shift
    fz_plan = planned_force(
        share,
        m,
        prm[WP_DUTY_REAR] if rear else prm[WP_DUTY_FRONT],
        prm[WP_STRIDE],
        prm[WP_PROFILE_MEAN],
        prm[WP_EXPONENT],
        prm[WP_TIME_IN_STANCE],
    )
    hip_body = np.empty(3)
    for i in range(3):
        hip_body[i] = (-1.0 if rear else 1.0) * HIP_X * rotation[i, 0]
    hip = position + hip_body
    hip_vel = velocity + _cross(omega, hip_body)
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
    a_xy[0] += prm[WP_SPEED_RATE_ACC]
    for i in range(2):
        acc[i] = heading[i, 0] * a_xy[0] + heading[i, 1] * a_xy[1]
    for i in range(3):
        acc[i] = min(max(acc[i], -limits[0, i]), limits[0, i])
    # pitch: horizontal force balancing (1 - c) of the planned moment (front pair braking, rear pair
    # pushing), plus the pitch PD (its moment arm is the COM height)
    arm = abs(forward[0] * lever[0] + forward[1] * lever[1] + forward[2] * lever[2])
    balance = prm[WP_BALANCE] * fz_plan * arm / height * (1.0 if rear else -1.0)
    pitch_fx = -(prm[WP_PITCH_INERTIA] / height) * (
        prm[WP_PITCH_FORCE_KP] * pitch_error + prm[WP_PITCH_FORCE_KD] * rate_error
    )
    force = m * acc + forward * (balance + pitch_fx)
    force[2] += fz_plan
    # moment: what that force at the pair's feet gives, plus roll and yaw PD
    ang = kpw * rotation_log(_mm(rot_des, rotation.T)) + kdw * (omega_des - omega)
    ang_lat = lateral[0] * ang[0] + lateral[1] * ang[1] + lateral[2] * ang[2]
    for i in range(3):
        ang[i] -= lateral[i] * ang_lat
        ang[i] = min(max(ang[i], -limits[1, i]), limits[1, i])
    body = _mtv(rotation, ang)
    for i in range(3):
        body[i] *= limits[2, i]
    moment = _cross(lever, force) + _mv(rotation, body)
    out = np.empty(6)
    out[:3] = force
    out[3:] = moment
    return out


@_jit
def qp_cost(
    feet: np.ndarray,
    com: np.ndarray,
    legs: np.ndarray,
    w1: np.ndarray,
    regularisation: np.ndarray,
    b_d: np.ndarray,
    previous: np.ndarray,
    smooth: float,
) -> tuple[np.ndarray, np.ndarray]:
    """(Hessian, gradient) of the force QP (``qp`` module docstring) over the stance feet ``legs``, with
    foot positions ``feet`` (4, 3) taken relative to ``com``:
    A^T W1 A + diag(regularisation) and -A^T W1 b_d - smooth lam_prev.  The Hessian is symmetric, so
    it is returned as a Fortran-ordered array (what PIQP takes without a copy)."""
    k = legs.shape[0]
    n = 3 * k
    a = np.zeros((6, n))
    for j in range(k):
        c = 3 * j
        rx, ry, rz = feet[legs[j], 0] - com[0], feet[legs[j], 1] - com[1], feet[legs[j], 2] - com[2]
        a[0, c] = 1.0
        a[1, c + 1] = 1.0
        a[2, c + 2] = 1.0
        a[3, c + 1] = -rz
        a[3, c + 2] = ry
        a[4, c] = rz
        a[4, c + 2] = -rx
        a[5, c] = -ry
        a[5, c + 1] = rx
    hessian = np.empty((n, n))
    gradient = np.empty(n)
    for r in range(n):
        g = 0.0
        for i in range(6):
            g += a[i, r] * w1[i] * b_d[i]
        gradient[r] = -g - smooth * previous[legs[r // 3], r % 3]
        for c in range(n):
            h = 0.0
            for i in range(6):
                h += a[i, r] * w1[i] * a[i, c]
            hessian[c, r] = h
        hessian[r, r] += regularisation[r]
    return hessian.T, gradient


@_jit
def robot_state(
    qpos: np.ndarray,
    qvel: np.ndarray,
    belt_x: float,
    belt_v: float,
    base_mass: float,
    base_lever: np.ndarray,
    placement_translation: np.ndarray,
    placement_rotation: np.ndarray,
    axis: np.ndarray,
    link_mass: np.ndarray,
    link_lever: np.ndarray,
    foot_offset: np.ndarray,
    out: np.ndarray,
) -> bool:
    """Fill ``out`` (``S_SIZE``) with the controller's view of the robot, the ``S_*`` layout: base pose
    and velocity (world frame; angular velocity rotated from MuJoCo's body frame), joints, foot-sphere
    centres, their velocities and world-aligned leg Jacobians, whole-body COM.  On a treadmill
    (``belt_x``, ``belt_v``: the belt's displacement and velocity along x) positions and velocities are
    the belt's frame.  Returns whether the state is finite.

    The legs are serial chains of three revolute joints on the trunk (``ChainKinematics`` checks this of
    the Pinocchio model it takes these arrays from): ``placement_*`` (4, 3, ...) each joint's placement
    in its parent, ``axis`` (4, 3) its axis (0 x, 1 y, 2 z), ``link_*`` its link's mass and COM (joint
    frame), ``foot_offset`` (4, 3) the foot centre in the calf joint's frame."""
    finite = True
    for i in range(19):
        if not math.isfinite(qpos[i]):
            finite = False
    for i in range(18):
        if not math.isfinite(qvel[i]):
            finite = False
    w, x, y, z = qpos[3], qpos[4], qpos[5], qpos[6]
    rot = out[7:16].reshape(3, 3)
    rot[0, 0], rot[0, 1], rot[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    rot[1, 0], rot[1, 1], rot[1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    rot[2, 0], rot[2, 1], rot[2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    omega = out[19:22]
    for i in range(3):
        out[i] = qpos[i]
        out[16 + i] = qvel[i]
        omega[i] = rot[i, 0] * qvel[3] + rot[i, 1] * qvel[4] + rot[i, 2] * qvel[5]
    total = base_mass
    com = out[106:109]
    for i in range(3):
        com[i] = base_mass * (
            qpos[i] + rot[i, 0] * base_lever[0] + rot[i, 1] * base_lever[1] + rot[i, 2] * base_lever[2]
        )
    r = np.empty((3, 3))
    tmp = np.empty((3, 3))
    o = np.empty(3)
    origins = np.empty((3, 3))
    axes = np.empty((3, 3))
    d = np.empty(3)
    for leg in range(4):
        r[:, :] = rot
        o[:] = qpos[0:3]
        for k in range(3):
            pt = placement_translation[leg, k]
            for i in range(3):
                o[i] += r[i, 0] * pt[0] + r[i, 1] * pt[1] + r[i, 2] * pt[2]
            # r <- r * placement rotation * rotation about the joint axis
            pr = placement_rotation[leg, k]
            for i in range(3):
                for j in range(3):
                    tmp[i, j] = r[i, 0] * pr[0, j] + r[i, 1] * pr[1, j] + r[i, 2] * pr[2, j]
            ax = axis[leg, k]
            c, sn = math.cos(qpos[7 + 3 * leg + k]), math.sin(qpos[7 + 3 * leg + k])
            # the two columns other than the axis rotate: (e_a, e_b) -> (c e_a + s e_b, -s e_a + c e_b)
            ia, ib = (ax + 1) % 3, (ax + 2) % 3
            for i in range(3):
                r[i, ax] = tmp[i, ax]
                r[i, ia] = c * tmp[i, ia] + sn * tmp[i, ib]
                r[i, ib] = -sn * tmp[i, ia] + c * tmp[i, ib]
            lv = link_lever[leg, k]
            m = link_mass[leg, k]
            total += m
            for i in range(3):
                origins[k, i] = o[i]
                axes[k, i] = r[i, ax]
                com[i] += m * (o[i] + r[i, 0] * lv[0] + r[i, 1] * lv[1] + r[i, 2] * lv[2])
        fo = foot_offset[leg]
        b0 = 46 + 3 * leg
        v0 = 58 + 3 * leg
        for i in range(3):
            out[b0 + i] = o[i] + r[i, 0] * fo[0] + r[i, 1] * fo[1] + r[i, 2] * fo[2]
            d[i] = out[b0 + i] - qpos[i]
        out[v0] = qvel[0] + omega[1] * d[2] - omega[2] * d[1]
        out[v0 + 1] = qvel[1] + omega[2] * d[0] - omega[0] * d[2]
        out[v0 + 2] = qvel[2] + omega[0] * d[1] - omega[1] * d[0]
        for k in range(3):
            for i in range(3):
                d[i] = out[b0 + i] - origins[k, i]
            qd = qvel[6 + 3 * leg + k]
            j0 = 70 + 9 * leg + k
            cx = axes[k, 1] * d[2] - axes[k, 2] * d[1]
            cy = axes[k, 2] * d[0] - axes[k, 0] * d[2]
            cz = axes[k, 0] * d[1] - axes[k, 1] * d[0]
            out[j0], out[j0 + 3], out[j0 + 6] = cx, cy, cz
            out[v0] += cx * qd
            out[v0 + 1] += cy * qd
            out[v0 + 2] += cz * qd
    for i in range(3):
        com[i] /= total
    out[3:7] = qpos[3:7]
    out[22:34] = qpos[7:19]
    out[34:46] = qvel[6:18]
    if belt_x != 0.0 or belt_v != 0.0:
        out[0] -= belt_x
        out[106] -= belt_x
        out[16] -= belt_v
        for leg in range(4):
            out[46 + 3 * leg] -= belt_x
            out[58 + 3 * leg] -= belt_v
    return finite


@_jit
def tick_references(
    x: np.ndarray,
    speed: float,
    dt: float,
    pitch_ref: float,
    pitch_rate_ref: float,
    window_x: float,
    window_y: float,
    hip_x: float,
    start: bool,
    hip_targets: np.ndarray,
    heading: np.ndarray,
    v_cmd: np.ndarray,
    rot_des: np.ndarray,
    omega_des: np.ndarray,
) -> None:
    """The references of one tick (``BoundingController.step``, step 2): the heading (yaw only) frame,
    the commanded velocity along it, the desired orientation (heading, then ``pitch_ref`` about its y)
    and angular velocity; and the pair hip targets (``hip_targets`` (2, 2): front, rear; x, y), which
    integrate the command within ``window_x``/``window_y`` m of the measured hips (``start``: set them
    to the measured hips first).  ``x``: the state vector (``S_*`` layout).  Writes ``heading``,
    ``v_cmd``, ``rot_des``, ``omega_des``."""
    rotation = x[S_ROTATION].reshape(3, 3)
    position = x[S_POSITION]
    yaw = math.atan2(rotation[1, 0], rotation[0, 0])
    c, s = math.cos(yaw), math.sin(yaw)
    heading[:, :] = 0.0
    heading[0, 0], heading[0, 1], heading[1, 0], heading[1, 1], heading[2, 2] = c, -s, s, c, 1.0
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
        hx = position[0] + sign * hip_x * rotation[0, 0]
        hy = position[1] + sign * hip_x * rotation[1, 0]
        if start:
            hip_targets[k, 0], hip_targets[k, 1] = hx, hy
        tx = hip_targets[k, 0] + v_cmd[0] * dt
        ty = hip_targets[k, 1] + v_cmd[1] * dt
        hip_targets[k, 0] = min(max(tx, hx - window_x), hx + window_x)
        hip_targets[k, 1] = min(max(ty, hy - window_y), hy + window_y)


@_jit
def qp_unpack(x: np.ndarray, legs: np.ndarray, forces: np.ndarray, previous: np.ndarray) -> bool:
    """Scatter the QP solution ``x`` (3 per stance foot) into ``forces`` (4, 3) and copy it into
    ``previous`` (the next solve's lam_prev); False (and neither touched) when it is not finite."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    for j in range(legs.shape[0]):
        for a in range(3):
            forces[legs[j], a] = x[3 * j + a]
    previous[:, :] = forces
    return True


@_jit
def gait_state(
    t: float, stride_duration: float, offsets: np.ndarray, duty: np.ndarray, contact: np.ndarray, phase: np.ndarray
) -> tuple[float, int]:
    """``PeriodicGait.leg_state`` of the four legs at gait time ``t`` into ``contact`` and ``phase``;
    returns (``PeriodicGait.stride_phase``, the contacts as bits: 1 << leg set in stance)."""
    mask = 0
    for leg in range(4):
        u = (t / stride_duration - offsets[leg]) % 1.0
        d = duty[leg]
        if u < d:
            contact[leg], phase[leg] = True, u / d
            mask |= 1 << leg
        else:
            contact[leg], phase[leg] = False, (u - d) / (1.0 - d)
    return (t / stride_duration - offsets[0] + 1e-9) % 1.0, mask


# --- one tick of the controller, fused: the decision vector --------------------------------------------

#: layout of a tick's decision vector (``BoundingController.step`` fills it; the joint command and
#: ``TickInfo`` are views of it): the joint command (tau, q_des, qd_des, kp, kd) and foot targets as
#: ``legs_command`` writes them, then the rest of what the controller decided
D_COMMAND = 0  # 60
D_TARGETS = 60  # 12
D_QP_FORCES = 72  # 12
D_STRIDE, D_STRIDE_PHASE, D_PAIR, D_QP_OK, D_HIP_HEIGHT, D_PITCH = 84, 85, 86, 87, 88, 89
D_CONTACT = 90  # 4 (1.0 in stance)
D_LEG_PHASE = 94  # 4
D_HIP = 98  # 3
D_WRENCH = 101  # 6
D_SIZE = 107


@_jit
def slip_height(
    time_in_stance: float, stance_duration: float, speed: float, a1: float, a2: float, a3: float, a4: float
) -> tuple[float, float]:
    """Paper eq. 2 (``reference.hip_height_reference``): desired hip height above the foot-centre plane
    (m) and its rate (m/s), z = -(a1 + a2 v) sin(pi t_s / (T gamma)) + (a3 - a4 v)."""
    s = min(max(time_in_stance / stance_duration, 0.0), 1.0)
    amplitude = a1 + a2 * speed
    z = -amplitude * math.sin(math.pi * s) + (a3 - a4 * speed)
    zd = -amplitude * math.pi / stance_duration * math.cos(math.pi * s) if s < 1.0 else 0.0
    return z, zd


@_jit
def plan_pitch(angle: np.ndarray, rate: np.ndarray, stride_phase: float) -> tuple[float, float]:
    """``ImpulsePlan.pitch``: (pitch, pitch rate) interpolated periodically between the plan's samples,
    which sit at (i + 0.5) / n of the stride."""
    n = angle.shape[0]
    u = (stride_phase % 1.0) * n - 0.5
    i = math.floor(u)
    w = u - i
    a, b = i % n, (i + 1) % n
    return (1.0 - w) * angle[a] + w * angle[b], (1.0 - w) * rate[a] + w * rate[b]


@_jit
def tick_gait(
    x: np.ndarray,
    t: float,
    stride_duration: float,
    offsets: np.ndarray,
    duty: np.ndarray,
    speed: float,
    dt: float,
    plan_angle: np.ndarray,
    plan_rate: np.ndarray,
    pitch_scale: float,
    pitch_given: float,
    window_x: float,
    window_y: float,
    start: bool,
    hip_targets: np.ndarray,
    contact: np.ndarray,
    phase: np.ndarray,
    refs: np.ndarray,
    d: np.ndarray,
) -> tuple[float, int, float, float]:
    """Steps 1-2 of ``BoundingController.step`` in one call: ``gait_state`` at gait time ``t``, the
    pitch reference (the impulse plan's samples times ``pitch_scale``; NaN ``pitch_given``: else that
    pitch with zero rate) and ``tick_references``.  Writes ``contact``, ``phase``, ``refs`` (3, 3, 3):
    heading, desired orientation, and (row 0) commanded velocity, (row 1) desired angular velocity, and
    the decision vector's gait entries.  Returns (stride phase, contact bit mask, pitch, pitch rate)."""
    stride_phase, mask = gait_state(t, stride_duration, offsets, duty, contact, phase)
    if math.isnan(pitch_given):
        pitch_ref, pitch_rate_ref = plan_pitch(plan_angle, plan_rate, stride_phase)
        pitch_ref *= pitch_scale
        pitch_rate_ref *= pitch_scale
    else:
        pitch_ref, pitch_rate_ref = pitch_given, 0.0
    tick_references(
        x, speed, dt, pitch_ref, pitch_rate_ref, window_x, window_y, HIP_X, start, hip_targets,
        refs[0], refs[2, 0], refs[1], refs[2, 1],
    )  # fmt: skip
    d[D_STRIDE_PHASE] = stride_phase
    d[D_PITCH] = pitch_ref
    # in flight: no hip reference, no wrench, no QP (the stance step overwrites these)
    d[D_HIP_HEIGHT] = math.nan
    d[D_HIP : D_HIP + 3] = math.nan
    d[D_WRENCH : D_WRENCH + 6] = 0.0
    d[D_QP_OK] = 1.0
    for leg in range(4):
        d[D_CONTACT + leg] = 1.0 if contact[leg] else 0.0
        d[D_LEG_PHASE + leg] = phase[leg]
    return stride_phase, mask, pitch_ref, pitch_rate_ref


@_jit
def impulse_stance(
    x: np.ndarray,
    contact: np.ndarray,
    phase: np.ndarray,
    rear: bool,
    t: float,
    offsets: np.ndarray,
    duty: np.ndarray,
    refs: np.ndarray,
    hip_targets: np.ndarray,
    gains: np.ndarray,
    limits: np.ndarray,
    prm: np.ndarray,
    d: np.ndarray,
) -> None:
    """Step 3 of ``BoundingController.step`` under the impulse law, up to the QP: the stance pair's time
    in stance (its leading leg's), the hip reference of paper eq. 2 over the pair's hip target, the gain
    case (``gains`` (pair, late, 4, 3)) and ``impulse_wrench``.  Writes the decision vector's hip height,
    hip reference and wrench.  ``prm``: the ``WP_*`` layout (its tick entries are written here)."""
    a = 2 if rear else 0
    lead = a if contact[a] else a + 1
    stride = prm[WP_STRIDE]
    t_stance = ((t / stride - offsets[lead]) % 1.0) * stride
    stance_duration = duty[lead] * stride
    speed = prm[WP_SPEED]
    z, zd = slip_height(t_stance, stance_duration, speed, prm[WP_A1], prm[WP_A2], prm[WP_A3], prm[WP_A4])
    k = 1 if rear else 0
    hip_des = np.empty(3)
    hip_vel_des = np.empty(3)
    hip_des[0], hip_des[1], hip_des[2] = hip_targets[k, 0], hip_targets[k, 1], z + prm[WP_FOOT_PLANE]
    v_cmd = refs[2, 0]
    hip_vel_des[0], hip_vel_des[1] = v_cmd[0], v_cmd[1]
    hip_vel_des[2] = zd if prm[WP_FEEDFORWARD] > 0.0 else 0.0
    # the late gains once the pair's trailing leg (front: FL; rear: RR) is past the late phase
    late = 1 if phase[a + 1 if not rear else a] > prm[WP_LATE_PHASE] else 0
    prm[WP_TIME_IN_STANCE] = t_stance
    prm[WP_SPEED_RATE_ACC] = prm[WP_SPEED_RATE] / max(2.0 * stance_duration / stride, 0.05)
    wrench = impulse_wrench(
        x, contact, rear, refs[0], hip_des, hip_vel_des, v_cmd, gains[k, late], limits, refs[1], refs[2, 1], prm
    )
    d[D_HIP_HEIGHT] = z
    d[D_HIP : D_HIP + 3] = hip_des
    d[D_WRENCH : D_WRENCH + 6] = wrench


@_jit
def controller_tick(
    x: np.ndarray,
    t: float,
    stride_duration: float,
    offsets: np.ndarray,
    duty: np.ndarray,
    speed: float,
    speed_rate: float,
    dt: float,
    plan_angle: np.ndarray,
    plan_rate: np.ndarray,
    pitch_scale: float,
    pitch_given: float,
    window_x: float,
    window_y: float,
    start: bool,
    hip_targets: np.ndarray,
    contact: np.ndarray,
    phase: np.ndarray,
    refs: np.ndarray,
    stride_base: int,
    impulse: bool,
    gains: np.ndarray,
    limits: np.ndarray,
    prm: np.ndarray,
    d: np.ndarray,
) -> tuple[int, float, float]:
    """Steps 1-3 of ``BoundingController.step`` up to the QP in one call: ``tick_gait``; the running
    stride count (``stride_base`` plus ``PeriodicGait.stride_index``) and the stance pair (0 none,
    1 front, 2 rear) into the decision vector; and, under the impulse law (``impulse``) with a pair on
    the ground, the tick's entries of ``prm`` (``WP_*``: speed, its rate, the pitch reference) and
    ``impulse_stance``.  Returns (contact bit mask, pitch reference, its rate)."""
    _, mask, pitch_ref, pitch_rate_ref = tick_gait(
        x, t, stride_duration, offsets, duty, speed, dt, plan_angle, plan_rate, pitch_scale, pitch_given,
        window_x, window_y, start, hip_targets, contact, phase, refs, d,
    )  # fmt: skip
    pair = 1 if mask & 3 else (2 if mask & 12 else 0)
    d[D_STRIDE] = stride_base + math.floor((t / stride_duration - offsets[0]) + 1e-9)
    d[D_PAIR] = pair
    if impulse and pair:
        prm[WP_SPEED], prm[WP_SPEED_RATE] = speed, speed_rate
        prm[WP_PITCH_REF], prm[WP_PITCH_RATE_REF] = pitch_ref, pitch_rate_ref
        impulse_stance(x, contact, phase, pair == 2, t, offsets, duty, refs, hip_targets, gains, limits, prm, d)
    return mask, pitch_ref, pitch_rate_ref
