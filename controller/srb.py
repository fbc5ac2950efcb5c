"""The single rigid body over a horizon, as the reference controller's MPC (``controller.mpc``) plans with
it: the prediction of its state as a linear function of the stance force profiles, and the condensed QP
of one plan.

Model (world frame, x forward, z up; the trunk's yaw held over the horizon): state x = (roll, pitch, yaw;
COM position; angular velocity, world; COM velocity), 12 numbers, SI units,

    d(roll, pitch, yaw)/dt = Rz(yaw)^T omega,   dp/dt = v,
    I_w d omega/dt = sum_g r_g x f_g,           m dv/dt = sum_g f_g + m g,

with I_w = Rz I_b Rz^T the lumped inertia turned to the heading, r_g the contact point of contact group g
relative to the reference COM (moving at the command), f_g the ground force on it.  A contact group is a
foot, or a pair of feet that the gait schedules together (the bound's front and rear pairs, a trot's
diagonals), acting at the pair's midpoint: the feet now for a stance under way, the predicted footholds
for stances ahead.  Each stance's force is a sine series over its phase s, f(s) = sum_b c_b sin(b pi s)
(``BASES`` terms per component): its impulse over each of the ``steps`` prediction steps is exact, and
the outputs after each step (roll, pitch, yaw, x, y, the front and rear hip heights, angular velocity,
COM velocity) are y_free + R c.

Cost (``mpc_problem``): the hip heights against paper eq. 2 over the stance of a group standing on that
end of the trunk, pitch against the gait's reference, roll and yaw held, the commanded velocity along
the heading and the distance travelled, a force regularisation and a jump from the previous plan's
force now.  Constraints at ``samples`` phases of every stance: the friction pyramid, a normal-force floor
(min_load sin(pi s) per foot) and ceiling, and each stance leg's thigh and knee torque -J^T f within the
torque limit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from controller.linalg import mat_vec
from controller.stance import plan_pitch, slip_height
from robot.constants import GRAVITY
from robot.legs import ik, jacobian

_jit = njit(cache=True)
MAX_STEPS = 64
MAX_GROUPS = 4


#: the MPC's constants (``MPCParameters.record``)
SETTINGS = np.dtype(
    [
        ("steps", "i8"),
        ("horizon_strides", "f8"),
        ("weights", "f8", 13),  # roll, pitch, yaw, x, y, hip front, hip rear, wx, wy, wz, vx, vy, vz
        ("pitch_scale", "f8"),
        ("force_weight", "f8"),
        ("friction", "f8"),
        ("max_normal_force", "f8"),
        ("min_load", "f8"),  # N per foot, times sin(pi s)
        ("touchdown_rate_weight", "f8"),
        ("mass", "f8"),
        ("inertia", "f8", 3),  # body diagonal, kg m^2
        ("slip", "f8", 4),  # eq. 2's a1..a4
        ("foot_plane", "f8"),  # m
        ("hip_x", "f8"),  # m
        ("neutral", "f8", (4, 3)),  # each foot's neutral point from the trunk origin, heading frame, m
        ("roll_kp", "f8"),
        ("roll_kd", "f8"),
        ("replan_weight", "f8"),
        ("samples", "i8"),
        ("hip_offset", "f8", (4, 3)),  # hip joints in the trunk frame, m
        ("side", "f8", 4),  # +1 left
        ("segments", "f8", 3),  # abduction offset, thigh, calf, m
        ("torque_limit", "f8"),  # N m, thigh and knee of a stance leg
    ]
)

#: the contact groups of a gait (``contact_groups``): legs (-1: none), the group's schedule
GROUPS = np.dtype(
    [("count", "i8"), ("legs", "i8", (MAX_GROUPS, 2)), ("offset", "f8", MAX_GROUPS), ("duty", "f8", MAX_GROUPS)]
)

MAX_STANCES = 12  # stances of all groups that overlap one horizon
BASES = 3  # the force profile of a stance: sum_b c_b sin(b pi s), s the stance phase

#: a solved plan: per stance (group, touchdown, duration) the force profile's coefficients
PLAN = np.dtype(
    [
        ("t0", "f8"),  # gait time of the solve, s
        ("count", "i8"),
        ("group", "i8", MAX_STANCES),
        ("touchdown", "f8", MAX_STANCES),  # gait time, s
        ("duration", "f8", MAX_STANCES),  # s
        ("coefficients", "f8", (MAX_STANCES, 3, BASES)),  # world force components x bases, N
        ("valid", "u1"),
    ]
)


def contact_groups(duty_factors, offsets, per_foot: bool = False) -> np.ndarray:
    """The ``GROUPS`` record of a gait: two feet the gait schedules together are one group (the front
    pair, the rear pair, then the diagonals, then the sides, in that order of preference), any other foot
    its own; with ``per_foot`` every foot is its own group (the plan may load a pair's feet unequally,
    and so roll the trunk)."""
    rec = np.zeros(1, GROUPS)
    r = rec[0]
    r["legs"] = -1
    groups, taken = [], set()
    for a, b in ((0, 1), (2, 3), (0, 3), (1, 2), (0, 2), (1, 3)):
        same = abs(duty_factors[a] - duty_factors[b]) < 1e-9 and abs(offsets[a] - offsets[b]) < 1e-9
        if same and not per_foot and a not in taken and b not in taken:
            groups.append((a, b))
            taken |= {a, b}
    groups += [(leg,) for leg in range(4) if leg not in taken]
    groups.sort()
    r["count"] = len(groups)
    for g, legs in enumerate(groups):
        r["legs"][g, : len(legs)] = legs
        r["offset"][g], r["duty"][g] = offsets[legs[0]], duty_factors[legs[0]]
    return rec


# --- the laws -------------------------------------------------------------------------------------------


@_jit
def stance_time_until(t: float, stride_duration: float, offset: float, duty: float) -> float:
    """Scheduled stance time (s) of a leg between gait time 0 and ``t`` (an antiderivative of its contact)."""
    u = t / stride_duration - offset
    whole = math.floor(u)
    return (whole * duty + min(u - whole, duty)) * stride_duration


@_jit
def _heading(yaw: float) -> np.ndarray:
    """The heading frame (a rotation about z by ``yaw``)."""
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])


@_jit
def euler_zyx(r: np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) of a rotation matrix, ZYX, pitch positive nose down, rad."""
    pitch = math.asin(max(-1.0, min(1.0, -r[2, 0])))
    return math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0])


@_jit
def _stances(groups: np.ndarray, stride_duration: float, t0: float, horizon: float):
    """The stances of every group that end after ``t0`` and begin before ``t0 + horizon`` (gait time):
    (count, group, touchdown, duration)."""
    gr = groups[0]
    group = np.empty(MAX_STANCES, dtype=np.int64)
    touchdown = np.empty(MAX_STANCES)
    duration = np.empty(MAX_STANCES)
    n = 0
    for g in range(gr.count):
        t_st = gr.duty[g] * stride_duration
        k = math.floor(t0 / stride_duration - gr.offset[g])
        while n < MAX_STANCES:
            td = (k + gr.offset[g]) * stride_duration
            if td >= t0 + horizon:
                break
            if td + t_st > t0 + 1e-9:
                group[n], touchdown[n], duration[n] = g, td, t_st
                n += 1
            k += 1
    return n, group, touchdown, duration


@_jit
def _basis_integral(b: int, t_st: float, s_a: float, s_b: float) -> float:
    """Integral over stance phase [s_a, s_b] of sin(b pi s), in time (s): t_st/(b pi) (cos b pi s_a - cos b pi s_b)."""
    return t_st / (b * math.pi) * (math.cos(b * math.pi * s_a) - math.cos(b * math.pi * s_b))


@_jit
def mpc_model(
    state: np.ndarray,
    groups: np.ndarray,
    settings: np.ndarray,
    stride_duration: float,
    t0: float,
    speed: float,
    speed_rate: float,
    pitch_plan: np.ndarray,
    heading_yaw: float,
    hip_bias: np.ndarray,
):
    """The prediction of one solve at gait time ``t0`` (s) with the commanded forward ``speed`` (m/s)
    changing at ``speed_rate`` (m/s^2), for the force profile coefficients of every stance in the horizon
    (3 components x ``BASES``): (outputs without forces (steps, 13), their response to the coefficients
    (steps, 13, variables), references, weights, count, group, touchdown, duration, contact points).
    Outputs after each step: roll, pitch, yaw, x, y, hip front, hip rear, wx, wy, wz, vx, vy, vz.
    ``pitch_plan``: the gait's free pitch oscillation (a ``controller.stance.PLAN`` record: its ``angle``
    and ``rate`` over the stride from the front touchdown), of which the reference is ``pitch_scale``;
    ``hip_bias`` (2,): the front and rear hip height references above eq. 2, m."""
    s, gr, c = state[0], groups[0], settings[0]
    n_steps = c.steps
    horizon = c.horizon_strides * stride_duration
    dt = horizon / n_steps
    m = c.mass
    rot = s.rotation
    roll, pitch, yaw = euler_zyx(rot)
    # the model turns with the trunk's yaw; the references run along the commanded heading
    cy, sy = math.cos(yaw), math.sin(yaw)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    rzt = rz.T.copy()
    ch, sh = math.cos(heading_yaw), math.sin(heading_yaw)
    heading = np.array([[ch, -sh, 0.0], [sh, ch, 0.0], [0.0, 0.0, 1.0]])
    inv_iw = np.zeros((3, 3))  # (Rz I Rz^T)^-1 = Rz I^-1 Rz^T
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc += rz[i, k] * rz[j, k] / c.inertia[k]
            inv_iw[i, j] = acc
    com, omega = s.com, s.omega
    lever = np.empty(3)  # COM from the trunk origin
    for i in range(3):
        lever[i] = com[i] - s.position[i]
    vcom = np.empty(3)
    vcom[0] = s.velocity[0] + omega[1] * lever[2] - omega[2] * lever[1]
    vcom[1] = s.velocity[1] + omega[2] * lever[0] - omega[0] * lever[2]
    vcom[2] = s.velocity[2] + omega[0] * lever[1] - omega[1] * lever[0]
    body_lever = np.empty(3)
    for i in range(3):
        body_lever[i] = rot[0, i] * lever[0] + rot[1, i] * lever[1] + rot[2, i] * lever[2]
    # the hip centres along the trunk from the COM (front d_f, rear d_r) and their height above it
    d_front, d_rear, dz = c.hip_x - body_lever[0], c.hip_x + body_lever[0], -body_lever[2]
    n_st, st_group, st_td, st_dur = _stances(groups, stride_duration, t0, horizon)
    v_forward = heading[0, 0] * s.velocity[0] + heading[1, 0] * s.velocity[1]
    nb = BASES
    n_var = 3 * nb * n_st
    # contact point of each stance: the feet now for a stance under way, else the predicted touchdown point
    # (the neutral point when the trunk gets there, plus half a stance of travel)
    points = np.zeros((n_st, 3))
    for j in range(n_st):
        g = st_group[j]
        size = 2 if gr.legs[g, 1] >= 0 else 1
        current = st_td[j] <= t0 + 1e-9
        ahead = st_td[j] - t0
        # the swing legs place the feet by the trunk's measured velocity (``controller.swing``)
        dist = v_forward * ahead
        half = 0.5 * st_dur[j] * v_forward
        for q in range(size):
            leg = gr.legs[g, q]
            if current:
                for i in range(3):
                    points[j, i] += s.foot_position[leg, i] / size
            else:
                nbp = c.neutral[leg]
                for i in range(2):
                    hn = heading[i, 0] * nbp[0] + heading[i, 1] * nbp[1]
                    points[j, i] += (s.position[i] + heading[i, 0] * (dist + half) + hn) / size
                points[j, 2] += c.foot_plane / size
    travel = np.empty(n_steps + 1)  # distance along the heading from now to the step boundaries, m
    for k in range(n_steps + 1):
        tau = k * dt
        travel[k] = speed * tau + 0.5 * speed_rate * tau * tau
    # free response, outputs y = (roll, pitch, yaw, x, y, hip front, hip rear, wx, wy, wz, vx, vy, vz)
    n_out = 13
    y_free = np.empty((n_steps, n_out))
    x = np.empty(12)
    x[0], x[1], x[2] = roll, pitch, yaw
    for i in range(3):
        x[3 + i] = com[i]
        x[6 + i] = omega[i]
        x[9 + i] = vcom[i]
    for k in range(n_steps):
        ang_rate = mat_vec(rzt, x[6:9])
        for i in range(3):
            x[i] += ang_rate[i] * dt
            x[3 + i] += x[9 + i] * dt
        x[5] -= 0.5 * GRAVITY * dt * dt
        x[11] -= GRAVITY * dt
        for i in range(5):
            y_free[k, i] = x[i]
        y_free[k, 5] = x[5] + dz - d_front * x[1]
        y_free[k, 6] = x[5] + dz + d_rear * x[1]
        for i in range(6):
            y_free[k, 7 + i] = x[6 + i]
    # response of the outputs to each coefficient: the impulse it gives in each step (mean force over the
    # step times dt), propagated; resp[k, o, v] after step k
    resp = np.zeros((n_steps, n_out, n_var))
    for j in range(n_st):
        t_a = st_td[j]
        t_st = st_dur[j]
        for k in range(n_steps):
            lo = max(t0 + k * dt, t_a)
            hi = min(t0 + (k + 1) * dt, t_a + t_st)
            if hi <= lo:
                continue
            s_a, s_b = (lo - t_a) / t_st, (hi - t_a) / t_st
            # the contact point relative to the reference COM in the middle of the step
            r = np.empty(3)
            mid = 0.5 * (travel[k] + travel[k + 1])
            for i in range(3):
                r[i] = points[j, i] - (com[i] + (heading[i, 0] * mid if i < 2 else 0.0))
            # the impulse's time within the step (for the position and angle it moves by the step's end)
            t_left = t0 + (k + 1) * dt - 0.5 * (lo + hi)
            for b in range(nb):
                impulse = _basis_integral(b + 1, t_st, s_a, s_b)
                if impulse == 0.0:
                    continue
                for a in range(3):
                    col = (j * 3 + a) * nb + b
                    f = np.zeros(3)
                    f[a] = impulse
                    torque = np.array([r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]])
                    dw = mat_vec(inv_iw, torque)
                    dv = f / m
                    rdw = mat_vec(rzt, dw)
                    for kk in range(k, n_steps):
                        elapsed = t_left + (kk - k) * dt
                        resp[kk, 0, col] += rdw[0] * elapsed
                        resp[kk, 1, col] += rdw[1] * elapsed
                        resp[kk, 2, col] += rdw[2] * elapsed
                        resp[kk, 3, col] += dv[0] * elapsed
                        resp[kk, 4, col] += dv[1] * elapsed
                        resp[kk, 5, col] += dv[2] * elapsed - d_front * rdw[1] * elapsed
                        resp[kk, 6, col] += dv[2] * elapsed + d_rear * rdw[1] * elapsed
                        resp[kk, 7, col] += dw[0]
                        resp[kk, 8, col] += dw[1]
                        resp[kk, 9, col] += dw[2]
                        resp[kk, 10, col] += dv[0]
                        resp[kk, 11, col] += dv[1]
                        resp[kk, 12, col] += dv[2]
    # references and weights after each step
    y_ref = np.zeros((n_steps, n_out))
    w = np.zeros((n_steps, n_out))
    # which ends of the trunk (front hips, rear hips) each group stands on
    ends = np.zeros((gr.count, 2), dtype=np.bool_)
    for g in range(gr.count):
        for qi in range(2):
            leg = gr.legs[g, qi]
            if leg >= 0:
                ends[g, 0 if leg < 2 else 1] = True
    a1, a2, a3, a4 = c.slip[0], c.slip[1], c.slip[2], c.slip[3]
    for k in range(n_steps):
        tau = (k + 1) * dt
        v_k = speed + speed_rate * tau
        phase = ((t0 + tau) / stride_duration - gr.offset[0]) % 1.0
        theta, theta_rate = plan_pitch(pitch_plan[0].angle, pitch_plan[0].rate, phase)
        y_ref[k, 1], y_ref[k, 2] = (
            c.pitch_scale * theta,
            yaw + ((heading_yaw - yaw + math.pi) % (2.0 * math.pi) - math.pi),
        )
        y_ref[k, 7] = -sh * c.pitch_scale * theta_rate  # the pitch rate about the heading's y axis
        y_ref[k, 8] = ch * c.pitch_scale * theta_rate
        y_ref[k, 3] = com[0] + heading[0, 0] * travel[k + 1]
        y_ref[k, 4] = com[1] + heading[1, 0] * travel[k + 1]
        y_ref[k, 10] = heading[0, 0] * v_k
        y_ref[k, 11] = heading[1, 0] * v_k
        for o in range(n_out):
            w[k, o] = c.weights[o]
        # a hip height follows eq. 2 over the stance of a group standing on its end of the trunk (the
        # bound: the front hips over the front pair's stance; a trot: both over each diagonal's)
        w[k, 5] = w[k, 6] = 0.0
        t_end = t0 + tau
        for g in range(gr.count):
            t_in = ((t_end / stride_duration - gr.offset[g]) % 1.0) * stride_duration
            t_st = gr.duty[g] * stride_duration
            if t_in >= t_st:
                continue
            z, _ = slip_height(t_in, t_st, v_k, a1, a2, a3, a4)
            for side in range(2):
                if ends[g, side] and w[k, 5 + side] == 0.0:
                    y_ref[k, 5 + side] = z + c.foot_plane + hip_bias[side]
                    w[k, 5 + side] = c.weights[5 + side]
        if c.touchdown_rate_weight > 0.0:
            # a group landing within this step: the trunk's pitch rate then (it turns the landing legs'
            # joints, on top of the trunk's travel over the planted feet) towards zero
            t_end = t0 + tau
            for g in range(gr.count):
                t_in = ((t_end / stride_duration - gr.offset[g]) % 1.0) * stride_duration
                if t_in < dt:
                    w_rate, w_td = w[k, 8], c.touchdown_rate_weight
                    y_ref[k, 8] = w_rate * y_ref[k, 8] / (w_rate + w_td)
                    w[k, 8] = w_rate + w_td
                    break
    return y_free, resp, y_ref, w, n_st, st_group, st_td, st_dur, points


@_jit
def weighted_gram(rows: np.ndarray, weights: np.ndarray, error: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R^T W R, R^T W e) for the rows R (n x m), their weights W = diag(``weights``) and errors e: the upper
    triangle of the first (the caller mirrors it) and the second, each entry summed over the rows in their
    order.  Written out instead of a BLAS product: OpenBLAS picks its kernel, its blocking and its threads
    by the machine, and each rounds the sums its own way (the trot's and gallop's runs differed in their
    last bits between machines and core counts, docs/reference_controller.md)."""
    n, m = rows.shape
    P = np.zeros((m, m))
    q = np.zeros(m)
    for r in range(n):
        w = weights[r]
        if w == 0.0:
            continue
        for a in range(m):
            wa = w * rows[r, a]
            if wa == 0.0:
                continue
            q[a] += wa * error[r]
            for b in range(a, m):
                P[a, b] += wa * rows[r, b]
    return P, q


@_jit
def mpc_problem(
    state: np.ndarray,
    groups: np.ndarray,
    settings: np.ndarray,
    stride_duration: float,
    t0: float,
    speed: float,
    speed_rate: float,
    pitch_plan: np.ndarray,
    heading_yaw: float,
    previous: np.ndarray,
    hip_bias: np.ndarray,
):
    """The condensed QP of one solve (``mpc_model``): (P, c, G, h_u, count, group, touchdown, duration).
    ``previous``: the last plan (a ``PLAN`` record), whose force now a new plan should not jump from;
    ``hip_bias``: ``mpc_model``'s."""
    gr, c = groups[0], settings[0]
    y_free, resp, y_ref, w, n_st, st_group, st_td, st_dur, _ = mpc_model(
        state, groups, settings, stride_duration, t0, speed, speed_rate, pitch_plan, heading_yaw, hip_bias
    )
    n_steps, n_out, n_var = resp.shape
    nb = BASES
    # sum over steps and outputs of w (y_free + R x - y_ref)^2: P = R^T W R, q = R^T W e
    flat = np.ascontiguousarray(resp).reshape(n_steps * n_out, n_var)
    weights = np.ascontiguousarray(w).reshape(n_steps * n_out)
    error = np.ascontiguousarray(y_free - y_ref).reshape(n_steps * n_out)
    P, q = weighted_gram(flat, weights, error)
    # the force now of the stances under way against the previous plan's
    p_prev = previous[0]
    for j in range(n_st):
        if st_td[j] > t0 + 1e-9:
            continue
        sp = (t0 - st_td[j]) / st_dur[j]
        old = np.zeros(3)
        if p_prev.valid:
            for jo in range(p_prev.count):
                if p_prev.group[jo] == st_group[j] and abs(p_prev.touchdown[jo] - st_td[j]) < 1e-6:
                    for a in range(3):
                        for b in range(nb):
                            old[a] += p_prev.coefficients[jo, a, b] * math.sin((b + 1) * math.pi * sp)
        else:
            continue
        for a in range(3):
            for b in range(nb):
                i = (j * 3 + a) * nb + b
                bi = math.sin((b + 1) * math.pi * sp)
                q[i] -= c.replan_weight * old[a] * bi
                for b2 in range(b, nb):
                    jj = (j * 3 + a) * nb + b2
                    P[i, jj] += c.replan_weight * bi * math.sin((b2 + 1) * math.pi * sp)
    for i in range(n_var):
        P[i, i] += c.force_weight
        for jj in range(i + 1, n_var):
            P[jj, i] = P[i, jj]
    # at sample phases of each stance's remaining part: the friction pyramid, 0 <= f_z <= the maximum, and
    # the thigh and knee torques of its legs within the limit (the legs' Jacobians now for a stance under
    # way, else at the nominal mid-stance pose: the foot under its neutral point, eq. 2's lowest hip)
    s, heading = state[0], _heading(heading_yaw)
    mu = c.friction
    ns = c.samples
    # rows per sample: the friction pyramid (4), the normal force's floor and ceiling (2), and the thigh and
    # knee torque of each of the group's legs, both signs (4 per leg).  A single-foot group (the gallop's)
    # has no second leg's rows: an all-zero row bounded by 0 leaves an interior-point solver no strictly
    # feasible point, and PIQP called 5.7 % of the gallop's feasible plans infeasible.
    first_row = np.zeros(n_st + 1, np.int64)
    for j in range(n_st):
        legs = 2 if gr.legs[st_group[j], 1] >= 0 else 1
        first_row[j + 1] = first_row[j] + ns * (6 + 4 * legs)
    G = np.zeros((first_row[n_st], n_var))
    h_u = np.zeros(first_row[n_st])
    jac = np.empty((2, 3, 3))
    jb = np.empty((3, 3))
    a1, a2, a3, a4 = c.slip[0], c.slip[1], c.slip[2], c.slip[3]
    for j in range(n_st):
        g = st_group[j]
        size_i = 2 if gr.legs[g, 1] >= 0 else 1
        size = float(size_i)
        current = st_td[j] <= t0 + 1e-9
        for qi in range(size_i):
            leg = gr.legs[g, qi]
            if current:
                for a in range(3):
                    for i in range(3):
                        jac[qi, a, i] = s.leg_jacobian[leg, a, i]
            else:
                h = a3 - a4 * speed - (a1 + a2 * speed)
                rx = c.neutral[leg, 0] - c.hip_offset[leg, 0]
                ry = c.neutral[leg, 1] - c.hip_offset[leg, 1]
                q1, q2, q3, _ = ik(rx, ry, -h, c.segments[0] * c.side[leg], c.segments[1], c.segments[2])
                jacobian(q1, q2, q3, c.segments[0] * c.side[leg], c.segments[1], c.segments[2], jb)
                for a in range(3):
                    for i in range(3):
                        acc = 0.0
                        for k in range(3):
                            acc += heading[a, k] * jb[k, i]
                        jac[qi, a, i] = acc
        s_start = max(0.0, (t0 - st_td[j]) / st_dur[j])
        for i in range(ns):
            sp = s_start + (1.0 - s_start) * (i + 0.5) / ns
            row0 = first_row[j] + (6 + 4 * size_i) * i
            for qi in range(size_i):
                for joint in range(1, 3):
                    r_t = row0 + 6 + 4 * qi + 2 * (joint - 1)
                    h_u[r_t] = c.torque_limit
                    h_u[r_t + 1] = c.torque_limit
                    for b in range(nb):
                        bv = math.sin((b + 1) * math.pi * sp) / size
                        for a in range(3):
                            col = (j * 3 + a) * nb + b
                            tau = -jac[qi, a, joint] * bv  # tau = -J^T f
                            G[r_t, col] += tau
                            G[r_t + 1, col] -= tau
            for b in range(nb):
                bv = math.sin((b + 1) * math.pi * sp)
                cx, cyy, cz = (j * 3) * nb + b, (j * 3 + 1) * nb + b, (j * 3 + 2) * nb + b
                G[row0, cx], G[row0, cz] = bv, -mu * bv
                G[row0 + 1, cx], G[row0 + 1, cz] = -bv, -mu * bv
                G[row0 + 2, cyy], G[row0 + 2, cz] = bv, -mu * bv
                G[row0 + 3, cyy], G[row0 + 3, cz] = -bv, -mu * bv
                G[row0 + 4, cz] = -bv  # f_z >= the floor
                G[row0 + 5, cz] = bv  # f_z <= max
            h_u[row0 + 4] = -c.min_load * size * math.sin(math.pi * sp)
            h_u[row0 + 5] = c.max_normal_force * size
    return P, q, G, h_u, n_st, st_group, st_td, st_dur
