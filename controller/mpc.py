"""The reference controller's stance law: a convex model-predictive controller on the single rigid body
(Di Carlo et al., IROS 2018), over a horizon of at least one stride, with the paper's SLIP hip-height law
(eq. 2) and the commanded speed as its references (the model and its QP: ``controller.srb``).

Every ``period_ticks`` control ticks ``PredictiveStance`` solves the condensed QP with PIQP's dense
interface, from the whole body's momentum (``controller.kinematics.CentroidalView``) and a speed
reference with an integral term; between solves the plan's force profiles hold.  Why dense: the
condensed problem is small (9 variables per stance in the horizon) and dense, and PIQP's sparse
interface took 1.2-2.3 ms per solve here against 0.1-0.4 ms (docs/reference_controller.md).

Per tick the plan's group forces give the desired wrench about the COM (``plan_wrench``); a roll PD adds
the moment a pair's two feet share unequally (the model's groups cannot roll the trunk); the force QP
(``controller.qp``) distributes it over the stance feet within each leg's torque limit.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numba import njit

from controller.linalg import cross
from controller.piqp_build import piqp
from controller.srb import BASES, GROUPS, MAX_STEPS, PLAN, SETTINGS, contact_groups, euler_zyx, mpc_problem
from controller.stance import slip_height
from robot.constants import ABDUCTION_OFFSET, CALF_LENGTH, HIP_OFFSETS, LEG_SIDE, THIGH_LENGTH
from robot.schema import Gain, integer, number, section

_jit = njit(cache=True)


@section
class MPCParameters:
    """The reference controller's MPC (module docstring); weights are per squared unit of the error."""

    horizon_strides: number(ge=1.0, le=3.0) = 1.0  # the horizon, in strides of the current gait
    steps: integer(ge=4, le=MAX_STEPS) = 20  # prediction steps over the horizon
    period_ticks: integer(ge=1, le=100) = 6  # control ticks between solves
    aligned: bool = True  # the solves at the same ticks of every stride (``PredictiveStance.due``)
    # the tick of the stride, modulo period_ticks, on which the aligned solves fall (a replicate's
    # perturbation, ``pipeline.study.replicates``: which phases of the stride the plans start at)
    solve_offset: integer(ge=0, le=99) = 0
    hip_height_weight: Gain = 2.0e5  # per m^2, stance hip height against eq. 2
    pitch_weight: Gain = 20.0  # per rad^2: the pitch behaviour (0: the trunk pitches freely)
    pitch_rate_weight: Gain = 0.5  # per (rad/s)^2
    roll_weight: Gain = 2000.0
    yaw_weight: Gain = 2000.0
    roll_rate_weight: Gain = 5.0
    yaw_rate_weight: Gain = 5.0
    speed_weight: Gain = 300.0  # per (m/s)^2, forward velocity against the command
    lateral_speed_weight: Gain = 300.0
    vertical_speed_weight: Gain = 1.0
    position_weight: Gain = 300.0  # per m^2, along the heading: the mean speed over the horizon
    lateral_position_weight: Gain = 300.0
    force_weight: Gain = 2.0e-5  # per N^2
    friction: number(gt=0.0, le=2.0) = 0.6
    max_normal_force: number(gt=0.0, le=5000.0, unit="N") = 400.0  # per foot
    # per foot, N: the normal force at least this times sin(pi s) at stance phase s (a stance's force
    # neither dips to nothing mid-stance, where the unloaded foot bounces off, nor starts or ends on a jump)
    min_load: number(ge=0.0, le=500.0, unit="N") = 0.0
    # per (rad/s)^2: the trunk's pitch rate at each predicted touchdown, against zero (the landing legs'
    # joint speeds: at 2.5 m/s the rear pair landed on a nose-up turn of about 6 rad/s)
    touchdown_rate_weight: Gain = 0.0
    roll_kp: Gain = 300.0  # rad/s^2 per rad: the per-tick roll PD
    roll_kd: Gain = 20.0  # rad/s^2 per rad/s
    # per N^2: a new plan's force now against the previous plan's (no jumps at a solve)
    replan_weight: Gain = 1.0e-3
    constraint_samples: integer(ge=2, le=20) = 4  # friction, normal force and torque bounds per stance
    # N m: the plan keeps each stance leg's thigh and knee torque (-J^T f, the group's force shared
    # equally) within this at the samples; below the A1's 33.5 N m, leaving room for the joint PD
    torque_limit: number(gt=0.0, le=100.0, unit="N m") = 33.0
    # 1/s: the speed the plan asks for is the command plus this times the integral of the speed error
    # (the model's forces are not exactly the robot's: without it the mean speed falls short)
    speed_integral_gain: Gain = 2.0
    speed_integral_limit: number(ge=0.0, le=2.0, unit="m/s") = 0.5
    # 1/s: each end of the trunk's hip height reference is eq. 2 minus this times the integral of that end's
    # measured stance-hip error against eq. 2 (m s, sampled at the solves; ``PredictiveStance.hip_bias``):
    # the model's prediction of a hip's height is not the robot's (at 2.5 m/s and T 0.30 s it predicts the
    # rear hip at its touchdown 0.8-1.6 cm higher than it lands), so without it a long stance sags
    hip_integral_gain: Gain = 0.0
    hip_integral_limit: number(ge=0.0, le=0.1, unit="m") = 0.03
    # the model's initial rates: "momentum" (the whole body's, ``controller.kinematics.CentroidalView``:
    # what the ground forces change) or "trunk" (the trunk's, which the swinging legs also turn)
    rates: Literal["momentum", "trunk"] = "momentum"
    # the plan's contact groups: "pairs" (two feet the gait schedules together share one force, at their
    # midpoint; roll is the per-tick roll PD's) or "feet" (a force per foot: the plan rolls the trunk too)
    groups: Literal["pairs", "feet"] = "pairs"

    def __post_init__(self) -> None:
        if self.solve_offset >= self.period_ticks:
            raise ValueError(f"solve_offset {self.solve_offset} must be below period_ticks {self.period_ticks}")
        if self.solve_offset and not self.aligned:
            raise ValueError("solve_offset places the aligned solves; it needs aligned true")


def settings_record(
    p: MPCParameters,
    mass: float,
    inertia,
    slip,
    foot_plane: float,
    hip_x: float,
    neutral: np.ndarray,
    pitch_scale: float,
) -> np.ndarray:
    """The ``SETTINGS`` record of the MPC's parameters and the robot's model; ``pitch_scale``: the share of
    the gait's free pitch oscillation the pitch reference asks for (``ControllerParams.pitch.scale``)."""
    rec = np.zeros(1, SETTINGS)
    r = rec[0]
    r["steps"], r["horizon_strides"] = p.steps, p.horizon_strides
    r["weights"] = (
        p.roll_weight,
        p.pitch_weight,
        p.yaw_weight,
        p.position_weight,
        p.lateral_position_weight,
        p.hip_height_weight,
        p.hip_height_weight,
        p.roll_rate_weight,
        p.pitch_rate_weight,
        p.yaw_rate_weight,
        p.speed_weight,
        p.lateral_speed_weight,
        p.vertical_speed_weight,
    )
    r["pitch_scale"], r["force_weight"] = pitch_scale, p.force_weight
    r["friction"], r["max_normal_force"], r["min_load"] = p.friction, p.max_normal_force, p.min_load
    r["touchdown_rate_weight"] = p.touchdown_rate_weight
    r["mass"], r["inertia"], r["slip"] = mass, inertia, slip
    r["foot_plane"], r["hip_x"], r["neutral"] = foot_plane, hip_x, neutral
    r["roll_kp"], r["roll_kd"] = p.roll_kp, p.roll_kd
    r["replan_weight"], r["samples"] = p.replan_weight, p.constraint_samples
    r["hip_offset"], r["side"] = HIP_OFFSETS, LEG_SIDE
    r["segments"] = (ABDUCTION_OFFSET, THIGH_LENGTH, CALF_LENGTH)
    r["torque_limit"] = p.torque_limit
    return rec


@_jit
def store_plan(
    plan: np.ndarray,
    x: np.ndarray,
    count: int,
    group: np.ndarray,
    touchdown: np.ndarray,
    duration: np.ndarray,
    t0: float,
) -> None:
    """The solution ``x`` (the profile coefficients of each stance) into ``plan``."""
    p = plan[0]
    p.t0, p.count, p.valid = t0, count, 1
    for j in range(count):
        p.group[j], p.touchdown[j], p.duration[j] = group[j], touchdown[j], duration[j]
        for a in range(3):
            for b in range(BASES):
                p.coefficients[j, a, b] = x[(j * 3 + a) * BASES + b]


@_jit
def plan_force(plan: np.ndarray, group: int, t: float, out: np.ndarray) -> bool:
    """The plan's force on ``group`` at gait time ``t`` into ``out`` (3,); False if the plan has no stance
    of the group then."""
    p = plan[0]
    for j in range(p.count):
        if p.group[j] != group:
            continue
        sp = (t - p.touchdown[j]) / p.duration[j]
        if 0.0 <= sp <= 1.0:
            for a in range(3):
                acc = 0.0
                for b in range(BASES):
                    acc += p.coefficients[j, a, b] * math.sin((b + 1) * math.pi * sp)
                out[a] = acc
            return True
    return False


@_jit
def plan_wrench(
    state: np.ndarray, tick: np.ndarray, groups: np.ndarray, plan: np.ndarray, settings: np.ndarray, t: float
) -> None:
    """The desired wrench of this tick (gait time ``t``) into ``tick.wrench``: the plan's forces of the
    groups scheduled in stance, at their feet's midpoints, about the COM; plus the roll PD's moment."""
    s, out, gr, c = state[0], tick[0], groups[0], settings[0]
    force = np.zeros(3)
    moment = np.zeros(3)
    f = np.zeros(3)
    for g in range(gr.count):
        if not out.contact[gr.legs[g, 0]] or not plan_force(plan, g, t, f):
            continue
        size = 2 if gr.legs[g, 1] >= 0 else 1
        point = np.zeros(3)
        for q in range(size):
            for i in range(3):
                point[i] += s.foot_position[gr.legs[g, q], i] / size
        r = point - s.com
        force += f
        moment[0] += r[1] * f[2] - r[2] * f[1]
        moment[1] += r[2] * f[0] - r[0] * f[2]
        moment[2] += r[0] * f[1] - r[1] * f[0]
    # roll: PD about the trunk's x axis (the model's pair groups cannot share a force unequally)
    rot = s.rotation
    roll, _, _ = euler_zyx(rot)
    wx = rot[0, 0] * s.omega[0] + rot[1, 0] * s.omega[1] + rot[2, 0] * s.omega[2]
    alpha = -c.roll_kp * roll - c.roll_kd * wx
    for i in range(3):
        moment[i] += rot[i, 0] * c.inertia[0] * alpha
    for i in range(3):
        out.wrench[i] = force[i]
        out.wrench[3 + i] = moment[i]


class PredictiveStance:
    """The MPC of one controller instance: its records and the solve (module docstring)."""

    def __init__(self, params: MPCParameters, settings: np.ndarray) -> None:
        self.params = params
        self.settings = settings
        self.plan = np.zeros(1, PLAN)
        self.solves = 0
        self.failures = 0
        self.solve_time = 0.0  # s
        self._groups_for = None
        self.groups = np.zeros(1, GROUPS)
        self._since = 0
        self._solvers: dict = {}  # (rows, variables) -> PIQP dense solver
        self._speed_integral = 0.0  # m
        self._hip_integral = np.zeros(2)  # m s, front and rear hips: the stance-hip error against eq. 2

    def speed_reference(self, speed: float, state: np.ndarray, dt: float, yaw: float) -> float:
        """The forward speed the plan asks for this tick (m/s): ``speed`` plus the integral term of the
        error of the COM's speed along the heading ``yaw`` (``speed_integral_gain``), over ``dt`` s since the
        last call."""
        s = state[0]
        omega, lever = s["omega"], s["com"] - s["position"]
        v = s["velocity"] + cross(omega, lever)
        forward = math.cos(yaw) * v[0] + math.sin(yaw) * v[1]
        p = self.params
        limit = p.speed_integral_limit / p.speed_integral_gain if p.speed_integral_gain > 0 else 0.0
        self._speed_integral = min(max(self._speed_integral + (speed - forward) * dt, -limit), limit)
        return speed + p.speed_integral_gain * self._speed_integral

    def hip_bias(self, state: np.ndarray, gait, t0: float, speed: float, dt: float) -> np.ndarray:
        """The offsets (m) of the front and rear hip height references from eq. 2 for the solve at gait time
        ``t0`` (s) with the commanded ``speed`` (m/s), ``dt`` s after the last: each end's stance-hip error
        now (its hip centre's height above the foot plane against eq. 2, while a group standing on that end
        is in its scheduled stance: what the faithful check measures) joins its integral, and the offset is
        minus ``hip_integral_gain`` times the integral, within +-``hip_integral_limit``."""
        p = self.params
        if p.hip_integral_gain <= 0.0:
            return np.zeros(2)
        c, s, gr = self.settings[0], state[0], self.groups[0]
        if gait is not self._groups_for:
            gr = contact_groups(gait.duty_factors, gait.offsets, p.groups == "feet")[0]
        pitch_height = c["hip_x"] * s["rotation"][2, 0]  # the hip centres' height from the trunk origin, +-
        limit = p.hip_integral_limit / p.hip_integral_gain
        T = gait.stride_duration
        for end, sign in ((0, 1.0), (1, -1.0)):
            for g in range(gr["count"]):
                legs = [leg for leg in gr["legs"][g] if leg >= 0]
                if not any((leg < 2) == (end == 0) for leg in legs):
                    continue
                t_st = gr["duty"][g] * T
                t_in = ((t0 / T - gr["offset"][g]) % 1.0) * T
                if t_in >= t_st:
                    continue
                z, _ = slip_height(t_in, t_st, speed, *c["slip"])
                error = s["position"][2] + sign * pitch_height - c["foot_plane"] - z
                self._hip_integral[end] = min(max(self._hip_integral[end] + error * dt, -limit), limit)
                break
        return -p.hip_integral_gain * self._hip_integral

    @property
    def ticks_since_solve(self) -> int:
        return self._since

    def due(self, stride_tick: int | None = None) -> bool:
        """Whether this tick solves: whenever there is no plan; with ``stride_tick`` (the tick's index in its
        stride) on every ``period_ticks``-th tick of the stride, so that every stride is planned at the same
        phases (a period that does not divide the stride would otherwise move the solves from stride to
        stride, and the start of bounding would choose among the resulting gaits), ``solve_offset`` ticks
        after the stride's multiples of the period; else every
        ``period_ticks`` ticks."""
        if not self.plan[0]["valid"]:
            return True
        if stride_tick is None:
            return self._since >= self.params.period_ticks
        return (stride_tick - self.params.solve_offset) % self.params.period_ticks == 0 and self._since > 0

    def solve(
        self,
        state: np.ndarray,
        gait,
        t0: float,
        speed: float,
        speed_rate: float,
        pitch_plan,
        heading_yaw: float,
        hip_bias: np.ndarray | None = None,
    ) -> bool:
        """A new plan from the robot-state record ``state`` at gait time ``t0`` (s) of ``gait``
        (``PeriodicGait``) with the gait's pitch reference ``pitch_plan`` (a ``controller.stance.PLAN``
        record) and the hip references ``hip_bias`` (m, front and rear; ``hip_bias``) above eq. 2; False
        (the old plan kept) when the QP fails."""
        import time

        start = time.perf_counter()
        if gait is not self._groups_for:
            self.groups = contact_groups(gait.duty_factors, gait.offsets, self.params.groups == "feet")
            self._groups_for = gait
            self.plan[0]["valid"] = 0
        P, q, G, h_u, count, group, touchdown, duration = mpc_problem(
            state,
            self.groups,
            self.settings,
            gait.stride_duration,
            t0,
            speed,
            speed_rate,
            pitch_plan,
            heading_yaw,
            self.plan,
            np.zeros(2) if hip_bias is None else hip_bias,
        )
        self._since = 0
        self.solves += 1
        ok = True
        x = q
        if len(q):
            # one solver per problem size, set up once, then updated (PIQP dense)
            key = G.shape
            solver = self._solvers.get(key)
            if solver is None:
                solver = self._solvers[key] = piqp.DenseSolver()
                solver.settings.verbose = False
                solver.setup(np.asfortranarray(P), q, None, None, np.asfortranarray(G), None, h_u)
            else:
                solver.update(P=np.asfortranarray(P), c=q, G=np.asfortranarray(G), h_u=h_u)
            status = solver.solve()
            x = solver.result.x
            ok = status == piqp.PIQP_SOLVED and bool(np.all(np.isfinite(x)))
        if ok:
            store_plan(self.plan, x, count, group, touchdown, duration, t0)
        else:
            self.failures += 1
        self.solve_time += time.perf_counter() - start
        return ok

    def restart_solvers(self) -> None:
        """Drop the PIQP solvers (``ForceQP.restart_solvers``)."""
        self._solvers = {}

    def __getstate__(self) -> dict:
        """Picklable (a warm start): without the solvers, which the next plan sets up afresh."""
        return {**self.__dict__, "_solvers": {}}

    def tick(self) -> None:
        self._since += 1
