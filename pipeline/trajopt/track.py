"""A stride of the trajectory library tracked in MuJoCo: the robot's bound (the trajectory's COT) against
what a closed loop running that trajectory on the simulation's plant costs.

The plant is the study's (``pipeline.sim.plant``: the A1's actuator with its torque envelope, armature
and joint friction, the joint PD at the physics rate, one control tick of command latency, MuJoCo's soft
contacts); the run is judged by the study's faithful-run test from physics-step contacts and costed by the
study's energetics (``pipeline.analysis``), so its COT compares with the gait map's on the same terms.

The controller, per control tick (frames: world, z up; SI units):

* **reference**: the stride's nodes at the stride time the command will act at (mid-way through the tick
  after the latency), interpolated within their phase (q cubic Hermite from the nodes' q and v; v, u and
  the ground forces linear), repeated stride after stride and shifted forward by the distance a stride
  travels;
* **joint PD** at the physics rate to the reference's joint angles and rates, the trajectory's motor
  torques fed forward;
* **whole-body feedback** through the feet that the trajectory has down and the foot sensors feel: the
  trunk's position, velocity, attitude and rate errors as a wrench about the centre of mass
  (``TrackingSettings``' gains), shared among those feet by damped least squares on the grasp map, each
  foot's share cut so that it does not pull on the ground, applied as joint torques -J^T Δf;
* **foot placement** in swing: a swinging foot's target moved along the ground by a gain times the
  trunk's horizontal velocity error (forward ``foot_placement``, scheduled over the stride's speed; sideways
  ``foot_placement_sideways``), and, in a stride that stands on two feet not side by side
  (a diagonal or one side's pair: the trot, the pace, the gallop, the walk), sideways by
  ``lateral_placement`` times its lateral position error, growing over the swing, through the leg
  Jacobian.

A tracked run starts on the trajectory (its state at the middle of the first phase), runs
``settle_strides`` strides, records ``record_strides`` and stops half a stride later.  Its commanded gait
(for the faithful test) is the trajectory's own contact schedule; the stance-hip check of paper eq. 2 does
not apply (the trajectory's hip height is its own).
"""

from __future__ import annotations

import math
import time as wallclock
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd

from controller.bounding import joint_command
from controller.gait import PeriodicGait
from controller.protocol import FailureCriteria, FailureMonitor
from pipeline.analysis.energetics import EnergySettings, stride_energetics
from pipeline.analysis.faithful import FaithfulCriteria, judge
from pipeline.sim.log import log_frame, log_tick, new_log
from pipeline.sim.plant import Plant
from pipeline.sim.simulate import PHASE_INDEX, TAIL_STRIDES, SimSettings, recorded_strides, sense
from pipeline.study.trajectory import TrackingSettings
from pipeline.trajopt.model import SymbolicA1
from pipeline.trajopt.problem import Stride
from robot.actuator import ActuatorSettings
from robot.constants import TORQUE_LIMIT
from robot.model import SceneSettings, build_mujoco_model


def euler_rotation(yaw: float, pitch: float, roll: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll): trunk to world (the library's root joint, ``model``)."""
    cy, sy, cp, sp, cr, sr = (
        math.cos(yaw),
        math.sin(yaw),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(roll),
        math.sin(roll),
    )
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx


def euler_omega(angles: np.ndarray, rates: np.ndarray) -> np.ndarray:
    """The trunk's angular velocity (world frame, rad/s) from Z-Y-X angles and their rates."""
    yaw, pitch, _ = angles
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    ez = np.array([0.0, 0.0, 1.0])
    ey = np.array([-sy, cy, 0.0])  # Rz e_y
    ex = np.array([cy * cp, sy * cp, -sp])  # Rz Ry e_x
    return rates[0] * ez + rates[1] * ey + rates[2] * ex


def mujoco_state(q: np.ndarray, v: np.ndarray, joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(qpos (19,), qvel (18,)) of MuJoCo's free-joint A1 from the library's (q, v) (18 each, Pinocchio's
    order, ``joints`` the index of each project joint): position and quaternion (w, x, y, z), the
    origin's world velocity and the trunk-frame angular velocity, the joints in project order."""
    rotation = euler_rotation(*q[3:6])
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rotation.ravel())
    omega_body = rotation.T @ euler_omega(q[3:6], v[3:6])
    return np.r_[q[0:3], quat, q[joints]], np.r_[v[0:3], omega_body, v[joints]]


def stride_gait(stride: Stride) -> PeriodicGait:
    """The stride's contact schedule as a periodic gait: per leg the share of the stride it is down and
    its touchdown (fraction of T from the stride's start, FR's touchdown)."""
    phases, durations = stride.problem.phases, stride.durations
    T = float(durations.sum())
    starts = np.r_[0.0, np.cumsum(durations)[:-1]]
    duty, offsets = [], []
    for leg in range(4):
        down = [p.support[leg] for p in phases]
        duty.append(float(sum(d for d, s in zip(durations, down, strict=True) if s) / T))
        lands = [k for k in range(len(phases)) if down[k] and not down[k - 1]]
        offsets.append(float(starts[lands[0]] / T) % 1.0 if lands else 0.0)
    return PeriodicGait(tuple(duty), tuple(offsets), T)


@dataclass
class Sample:
    """The reference at one instant: q, v (18, Pinocchio's order), motor torques u (12, project order),
    ground forces f (4, 3, world, N), which feet are down, and each swinging foot's progress (0 at
    lift-off, 1 at touchdown; 0 for a foot down)."""

    q: np.ndarray
    v: np.ndarray
    u: np.ndarray
    f: np.ndarray
    down: np.ndarray
    swing: np.ndarray


class Reference:
    """A solved stride as a function of time, periodic, travelling ``speed`` T per stride."""

    def __init__(self, stride: Stride):
        self.stride = stride
        self.T = stride.stride_duration
        self.travel = stride.problem.speed * self.T
        self.ends = np.cumsum(stride.durations)
        self.starts = self.ends - stride.durations
        phases = stride.problem.phases
        self.support = np.array([p.support for p in phases], dtype=bool)
        self.nodes = [np.flatnonzero(stride.phase_of_node == k) for k in range(len(phases))]
        # each leg's swing: lift-off and touchdown times in the stride (the touchdown may lie a stride on)
        # a stance on two feet that are not side by side (a diagonal pair, or one side's) cannot resist a
        # roll about the line through them: only where a swinging foot lands catches it.  Leg order FR, FL,
        # RR, RL: side by side are the front pair (0, 1) and the rear pair (2, 3)
        self.line_stance = any(
            sum(down) == 2 and not (down[0] and down[1]) and not (down[2] and down[3]) for down in self.support
        )
        self.swings = []
        for leg in range(4):
            down = self.support[:, leg]
            n = len(down)
            lift = [k for k in range(n) if not down[k] and down[k - 1]]
            land = [k for k in range(n) if down[k] and not down[k - 1]]
            spans = []
            for a in lift:
                b = next((k for k in land if k > a), land[0] + n if land else a)
                t_b = self.starts[b] if b < n else self.starts[b - n] + self.T
                spans.append((self.starts[a], t_b))
            self.swings.append(spans)

    def at(self, t: float) -> Sample:
        """The reference at time ``t`` (s from the first stride's start; any t, the stride repeats)."""
        k, s = divmod(t, self.T)
        p = min(int(np.searchsorted(self.ends, s, side="right")), len(self.ends) - 1)
        idx = self.nodes[p]
        tn = self.stride.t[idx]
        i = int(np.clip(np.searchsorted(tn, s, side="right") - 1, 0, len(idx) - 2))
        a, b = idx[i], idx[i + 1]
        h = tn[i + 1] - tn[i]
        r = float(np.clip((s - tn[i]) / h, 0.0, 1.0)) if h > 0 else 0.0
        st = self.stride
        h00, h10, h01, h11 = 2 * r**3 - 3 * r**2 + 1, r**3 - 2 * r**2 + r, -2 * r**3 + 3 * r**2, r**3 - r**2
        q = h00 * st.q[a] + h10 * h * st.v[a] + h01 * st.q[b] + h11 * h * st.v[b]
        q[0] += k * self.travel
        v = (1 - r) * st.v[a] + r * st.v[b]
        u = (1 - r) * st.u[a] + r * st.u[b]
        f = (1 - r) * st.f[a] + r * st.f[b]
        down = self.support[p].copy()
        swing = np.zeros(4)
        for leg in range(4):
            if down[leg]:
                continue
            for t0, t1 in self.swings[leg]:
                x = s if s >= t0 else s + self.T  # a swing that began before the stride's start
                if t0 <= x < t1:
                    swing[leg] = (x - t0) / (t1 - t0)
                    break
        return Sample(q, v, u, f, down, swing)


def _skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def wrench_share(wrench: np.ndarray, feet: np.ndarray, com: np.ndarray, regularisation: float) -> np.ndarray:
    """Forces (n, 3) at the feet ``feet`` (n, 3; world, m) whose resultant about ``com`` is ``wrench``
    (force N, moment N m): the damped least-squares solution on the grasp map G (rows: the sum of the
    forces, the sum of their moments), f = G^T (G G^T + λ I)^-1 w with λ ``regularisation`` times the mean
    diagonal of G G^T (a wrench the feet cannot make, such as a moment about the line of two feet, is
    dropped, not blown up)."""
    grasp = np.hstack([np.vstack([np.eye(3), _skew(foot - com)]) for foot in feet])
    gg = grasp @ grasp.T
    damping = regularisation * np.trace(gg) / 6.0
    return (grasp.T @ np.linalg.solve(gg + damping * np.eye(6), wrench)).reshape(-1, 3)


class Tracker:
    """The tracking controller (module docstring).  ``step(state, t)``: the joint command (a ``TICK``
    record) that acts from the reference time ``t`` on, from the robot's state (a ``STATE`` record)."""

    def __init__(self, reference: Reference, settings: TrackingSettings, joints: np.ndarray):
        self.ref = reference
        self.s = settings
        self.joints = joints
        self.kp = np.full(12, settings.kp_joint)
        self.kd = np.full(12, settings.kd_joint)
        self.kp_pos, self.kd_pos = np.array(settings.kp_position), np.array(settings.kd_position)
        self.kp_att, self.kd_att = np.array(settings.kp_attitude), np.array(settings.kd_attitude)
        # s per m/s, forward and sideways
        speed = reference.stride.problem.speed
        self.placement = np.array([settings.forward_placement(speed), settings.foot_placement_sideways])

    def step(self, state: np.ndarray, t: float) -> np.ndarray:
        s, ref = state[0], self.ref.at(t)
        self.last = ref
        j = self.joints
        q_des, qd_des, tau = ref.q[j].copy(), ref.v[j].copy(), ref.u.copy()
        velocity_error = ref.v[0:3] - s["velocity"]
        feel = ref.down & (s["foot_contact"].astype(bool) if s["has_sensor"] else ref.down)
        legs = np.flatnonzero(feel)
        if len(legs):
            rotation = euler_rotation(*ref.q[3:6])
            err = rotation @ s["rotation"].T
            e_att = 0.5 * np.array([err[2, 1] - err[1, 2], err[0, 2] - err[2, 0], err[1, 0] - err[0, 1]])
            omega = euler_omega(ref.q[3:6], ref.v[3:6])
            force = self.kp_pos * (ref.q[0:3] - s["position"]) + self.kd_pos * velocity_error
            moment = self.kp_att * e_att + self.kd_att * (omega - s["omega"])
            wrench = np.r_[force, moment]
            share = wrench_share(wrench, s["foot_position"][legs], s["com"], self.s.regularisation)
            for df, leg in zip(share, legs, strict=True):
                fz = ref.f[leg, 2]
                if fz + df[2] < 0.0:  # the foot would pull: only as much as lifts it to zero force
                    df = df * (-fz / df[2]) if df[2] < 0.0 and fz > 0.0 else np.zeros(3)
                tau[3 * leg : 3 * leg + 3] -= s["leg_jacobian"][leg].T @ df
        # where the trunk runs ahead of the reference (velocity, and laterally position), a swinging foot
        # lands ahead of it as well (a Raibert step): the step along the ground, through the leg Jacobian,
        # growing over the swing
        ahead = self.placement * -velocity_error[:2]
        if self.ref.line_stance:
            ahead[1] += self.s.lateral_placement * (s["position"][1] - ref.q[1])
        for leg in np.flatnonzero(~ref.down):
            jac = s["leg_jacobian"][leg]
            if abs(np.linalg.det(jac)) > 1e-6:
                q_des[3 * leg : 3 * leg + 3] += np.linalg.solve(jac, ref.swing[leg] * np.r_[ahead, 0.0])
        # the torque each joint asks for (the feedforward plus its PD at this state) within the limit less
        # the margin: the feedforward gives way where the sum would exceed it
        pd = self.kp * (q_des - s["joint_position"]) + self.kd * (qd_des - s["joint_velocity"])
        room = TORQUE_LIMIT - self.s.torque_margin
        tau = np.clip(tau, -room - pd, room - pd)
        return joint_command(tau, q_des, qd_des, self.kp, self.kd)


@dataclass
class Tracked:
    """One tracked run: its log (one row per control tick), the recorded strides with their energetics,
    the verdict of the faithful test and the run's numbers."""

    log: pd.DataFrame
    strides: pd.DataFrame
    verdict: dict
    meta: dict


@dataclass
class ClosedLoop:
    """What a closed loop did: its log (one row per control tick), "ok" or "failed" with the reason, and
    the simulated robot's mass (kg)."""

    log: pd.DataFrame
    status: str
    reason: str
    mass: float


def closed_loop(
    stride: Stride,
    settings: TrackingSettings,
    sim: SimSettings,
    scene: SceneSettings,
    actuator: ActuatorSettings,
    failure: FailureCriteria,
    kick: np.ndarray | None = None,
) -> ClosedLoop:
    """Run the tracker on ``stride`` in MuJoCo from the trajectory's state at the middle of its first phase
    (plus ``kick``, a change of MuJoCo's qvel, (18,)), for the settings' strides and half a stride more,
    or to the first failure."""
    if scene.name != "flat":
        raise ValueError("a tracked stride runs on flat ground (scene.name: flat)")
    model = build_mujoco_model(scene.name, sim.timestep, scene.contact)
    plant = Plant(model, actuator=actuator, contact_threshold=sim.contact_threshold)
    joints = SymbolicA1().joints
    ref = Reference(stride)
    tracker = Tracker(ref, settings, joints)
    dt, latency, T = sim.control_dt, sim.latency_ticks, ref.T
    start = 0.5 * float(stride.durations[0])  # the middle of the first phase: every foot of it down
    first = ref.at(start)
    data = plant.data
    mujoco.mj_resetData(model, data)
    data.qpos[:19], data.qvel[:18] = mujoco_state(first.q, first.v, joints)
    if kick is not None:
        data.qvel[:18] += kick
    mujoco.mj_forward(model, data)
    state = plant.read_state()
    lead = (latency + 0.5) * dt  # the command computed now acts around this much later
    pending = [tracker.step(state, start + k * dt + 0.5 * dt) for k in range(latency)]
    monitor = FailureMonitor(failure, dt)
    n_max = int(math.ceil((settings.settle_strides + settings.record_strides + 1 + TAIL_STRIDES) * T / dt)) + 2
    log = new_log(n_max)
    status, reason, n, t_done = "ok", "", 0, None
    speed = stride.problem.speed
    for n in range(n_max):
        t, height, uprightness, forward = sense(state, plant.physics, sim.contact_threshold)
        strides_done = int((t + start) // T)
        if strides_done < settings.settle_strides:
            phase = "settle"
        elif strides_done < settings.settle_strides + settings.record_strides:
            phase = "record"
        else:
            phase = "done"
            t_done = t if t_done is None else t_done
            if t >= t_done + TAIL_STRIDES * T:
                break
        tick = tracker.step(state, start + t + lead)
        tick[0]["speed_cmd"] = speed
        tick[0]["contact"] = tracker.last.down
        tick[0]["hip_height_ref"] = math.nan
        pending.append(tick)
        plant.apply(pending.pop(0))
        try:
            plant.advance(dt)
        except mujoco.FatalError as err:
            status, reason = "failed", f"MuJoCo error: {err} at t = {t:.3f} s ({phase})"
            break
        log_tick(log, n, PHASE_INDEX[phase], state, plant.physics, tick, 0.0, True)
        why = monitor.check(height, uprightness, forward, plant.finite, plant.body_contact, 0, speed, True)
        if why is not None:
            status, reason = "failed", f"{why} at t = {t:.3f} s ({phase})"
            n += 1
            break
        state = plant.state
    else:
        n = n_max
    mass = float(model.body_subtreemass[plant.index.trunk_body])
    return ClosedLoop(log_frame(log[:n]), status, reason, mass)


def track(
    stride: Stride,
    settings: TrackingSettings,
    sim: SimSettings | None = None,
    scene: SceneSettings | None = None,
    actuator: ActuatorSettings | None = None,
    failure: FailureCriteria | None = None,
    criteria: FaithfulCriteria | None = None,
) -> Tracked:
    """Run ``stride`` closed loop in MuJoCo (``closed_loop``), measure its gait and energetics over the
    recorded strides and judge it by the faithful-run test against the stride's own contact schedule.  A
    failure of the robot is a result (the verdict "failed" with its reason)."""
    wall0 = wallclock.perf_counter()
    sim, scene = sim or SimSettings(), scene or SceneSettings()
    actuator = actuator or stride.problem.actuator
    failure, criteria = failure or FailureCriteria(), criteria or FaithfulCriteria()
    if not stride.problem.speed > 0.0:
        raise ValueError(f"a tracked stride must travel: its speed is {stride.problem.speed} m/s")
    loop = closed_loop(stride, settings, sim, scene, actuator, failure)
    frame, status, reason, mass = loop.log, loop.status, loop.reason, loop.mass
    T = stride.stride_duration
    strides = recorded_strides(frame, sim, T, stride.problem.gait.pattern)
    energy = (
        stride_energetics(frame, strides, mass, actuator.copper_coefficient, EnergySettings())
        if len(strides)
        else pd.DataFrame()
    )
    mean_speed = None
    if len(strides):
        a, b = strides["t_start"].iloc[0], strides["t_end"].iloc[-1]
        window = frame[(frame["t"] >= a) & (frame["t"] <= b)]
        mean_speed = float((window["x"].iloc[-1] - window["x"].iloc[0]) / (b - a))
        strides = pd.concat([strides, energy.drop(columns=["t_start", "t_end"])], axis=1)
    verdict = judge(
        status, strides, stride_gait(stride), stride.problem.speed, mean_speed, criteria, settings.record_strides
    )
    valid = strides["valid"].astype(bool) if "valid" in strides else pd.Series(dtype=bool)
    meta = {
        "status": status,
        "reason": reason,
        "mean_speed": mean_speed,
        "total_mass_kg": mass,
        "sim_time_s": float(frame["t"].iloc[-1] + sim.control_dt) if len(frame) else 0.0,
        "wall_time_s": wallclock.perf_counter() - wall0,
        "recorded_strides": len(strides),
    }
    for m in ("cot", "cot_positive", "cot_electrical"):
        meta[f"median_{m}"] = float(strides.loc[valid, m].median()) if valid.any() else math.nan
    return Tracked(frame, strides, verdict, meta)


#: the tracked runs' table (``track_library``): one row per tracked stride
TRACKING_COLUMNS = [
    "gait",
    "speed",
    "measure",
    "folder",
    "status",
    "reason",
    "trajectory_cot",
    "trajectory_cot_positive",
    "trajectory_cot_electrical",
    "tracked_cot",
    "tracked_cot_positive",
    "tracked_cot_electrical",
    "ratio",
    "recorded_strides",
    "mean_speed",
    "measured_duty_factor",
    "measured_phase_error",
    "measured_flight_share",
    "measured_stride_duration",
    "stride_duration",
]  # fmt: skip  (no wall times: the table is the same bytes for the same configuration)


def track_library(study, library: pd.DataFrame, out: Path, log=print) -> pd.DataFrame:
    """Each stride of ``trajopt.tracking`` (its gaits at its speeds, the library's stride of its measure on
    the study's actuator) tracked in MuJoCo on the study's plant: per stride the trajectory's COT, the
    closed loop's (median over its recorded strides, every measure) and their ratio in the tracked
    measure, with the faithful test's verdict.  A speed without an accepted stride has a row that says so."""
    from pipeline.trajopt.library import chains, load

    design, settings = study.trajopt, study.trajopt.tracking
    scene = study.scene if study.scene.name == "flat" else SceneSettings(contact=study.scene.contact)
    every = chains(design, study.actuator, study.ideal_plant.actuator, study.protocol.failure.min_height)
    by_gait = {c.gait: c for c in every if c.measure == settings.measure and c.plant == "realistic"}
    rows = []
    for gait in settings.gaits:
        for speed in settings.speeds:
            row = dict.fromkeys(TRACKING_COLUMNS, math.nan) | {
                "gait": gait,
                "speed": speed,
                "measure": settings.measure,
            }
            kept = library[
                (library["gait"] == gait)
                & (library["measure"] == settings.measure)
                & (library["plant"] == "realistic")
                & np.isclose(library["speed"], speed)
            ]
            if not len(kept) or not bool(kept["accepted"].iloc[0]):
                why = kept["reason"].iloc[0] if len(kept) else "not solved"
                row.update(folder="", status="no trajectory", reason=f"no accepted stride ({why})")
                rows.append(row)
                log(f"  tracking {gait} {speed:.2f} m/s: no accepted stride")
                continue
            stride, _ = load(out / kept["folder"].iloc[0], by_gait[gait], design)
            result = track(stride, settings, study.sim, scene, study.actuator, study.protocol.failure, study.faithful)
            v, m = result.verdict, result.meta
            row.update(
                folder=kept["folder"].iloc[0],
                status=v["status"],
                reason=m["reason"] if v["status"] == "failed" else v["checks"],
                **{f"trajectory_{k}": float(kept[k].iloc[0]) for k in ("cot", "cot_positive", "cot_electrical")},
                **{f"tracked_{k}": m[f"median_{k}"] for k in ("cot", "cot_positive", "cot_electrical")},
                recorded_strides=m["recorded_strides"],
                mean_speed=m["mean_speed"],
                stride_duration=stride.stride_duration,
                **{k: v.get(k, math.nan) for k in ("measured_duty_factor", "measured_phase_error",
                                                     "measured_flight_share", "measured_stride_duration")},
            )  # fmt: skip
            if v["status"] == "failed":  # the strides before a fall are no COT of the gait
                row.update({f"tracked_{k}": math.nan for k in ("cot", "cot_positive", "cot_electrical")})
            row["ratio"] = row[f"tracked_{settings.measure}"] / row[f"trajectory_{settings.measure}"]
            rows.append(row)
            cost = (
                ""
                if v["status"] == "failed"
                else f", {settings.measure} {row[f'tracked_{settings.measure}']:.3f} tracked for "
                f"{row[f'trajectory_{settings.measure}']:.3f} (x{row['ratio']:.2f})"
            )
            log(
                f"  tracking {gait} {speed:.2f} m/s: {v['status']}"
                + (f" ({row['reason']})" if row["reason"] else "")
                + f"{cost}, {m['wall_time_s']:.0f} s"
            )
    return pd.DataFrame(rows, columns=TRACKING_COLUMNS)
