"""Run one configuration: the run protocol in MuJoCo with the bounding controller, a per-tick log and
the run's metadata.

    result = simulate(RunSpec(...))      # in Python
    python -m pipeline.run speed=1.5 gait.stride_duration=0.26      # from the command line (Hydra)

The loop per control tick: read the state -> protocol phase and commanded speed -> controller ->
(one-tick command latency, as the authors' loop) -> physics sub-steps with the joint PD at the physics
rate -> measured contact forces -> failure checks -> log row.  A failing run is a result (status
"failed" with a reason), never an exception.
"""

from __future__ import annotations

import math
import time as wallclock
from dataclasses import asdict, dataclass, field

import numpy as np
import pandas as pd
from numba import njit

from controller.bounding import BoundingController, ControllerParams, JointCommand, RobotState
from controller.compiled import (
    D_CONTACT,
    D_HIP,
    D_HIP_HEIGHT,
    D_PAIR,
    D_PITCH,
    D_QP_FORCES,
    D_QP_OK,
    D_SIZE,
    D_STRIDE,
    D_STRIDE_PHASE,
    D_TARGETS,
    D_WRENCH,
    S_FOOT_POSITION,
    S_JOINT_POSITION,
    S_JOINT_VELOCITY,
    S_OMEGA,
    S_POSITION,
    S_QUATERNION,
    S_ROTATION,
    S_VELOCITY,
)
from controller.gait import BoundingGait
from controller.protocol import PHASES, FailureCriteria, FailureMonitor, Protocol, ProtocolSettings
from pipeline.gait_analysis import measure_bound
from pipeline.plant import A_ABS_WORK, A_APPLIED, A_GRF, A_NORMAL_FORCE, A_TAU_EST, ActuatorSettings, Plant
from robot.constants import (
    FOOT_RADIUS,
    JOINT_NAMES,
    LEGS,
    MODEL_NAME,
    STAND_KD_LEG,
    STAND_KP_LEG,
    STAND_POSE,
)
from robot.model import ContactSettings, build_mujoco_model, reset_to_stand

DEFAULT_GAIT = BoundingGait(duty_factor=0.22, phase_shift=0.50, stride_duration=0.22)
JOINTS = [n.removesuffix("_joint") for n in JOINT_NAMES]
TAIL_STRIDES = 0.5  # strides simulated after the recording ends (its last touchdown)


@dataclass(frozen=True)
class SimSettings:
    timestep: float = 0.0005  # physics step, s
    control_dt: float = 0.002  # control tick, s
    latency_ticks: int = 1  # command latency in control ticks (authors' loop: 1)
    contact_threshold: float = 1.0  # N, normal force above which a foot counts as in contact
    scene: str = "flat"
    belt_speed: float = 0.0  # m/s, treadmill belt (scene "treadmill")


@dataclass(frozen=True)
class RunSpec:
    """Everything one run needs."""

    speed: float = 0.5  # target forward speed, m/s
    gait: BoundingGait = DEFAULT_GAIT  # the gait under test
    default_gait: BoundingGait = DEFAULT_GAIT  # the gait of the ramp to speed
    controller: ControllerParams = field(default_factory=ControllerParams)
    protocol: ProtocolSettings = field(default_factory=ProtocolSettings)
    failure: FailureCriteria = field(default_factory=FailureCriteria)
    sim: SimSettings = field(default_factory=SimSettings)
    contact: ContactSettings = field(default_factory=ContactSettings)
    actuator: ActuatorSettings = field(default_factory=ActuatorSettings)


@dataclass
class RunResult:
    log: pd.DataFrame  # one row per control tick
    meta: dict
    strides: pd.DataFrame  # measured gait per recorded stride


def _columns() -> list[str]:
    cols = ["t", "phase", "speed_cmd", "stride", "stride_phase", "stance_pair", "qp_ok"]
    cols += ["x", "y", "z", "qw", "qx", "qy", "qz", "roll", "pitch", "yaw"]
    cols += ["vx", "vy", "vz", "wx", "wy", "wz"]
    for prefix in ("q", "qd", "tau", "tau_ff", "tau_est", "abs_work"):
        cols += [f"{prefix}_{j}" for j in JOINTS]
    for prefix in ("contact_sched", "contact"):
        cols += [f"{prefix}_{leg}" for leg in LEGS]
    for prefix in ("grf", "qp_force", "foot", "foot_target"):
        cols += [f"{prefix}_{leg}_{a}" for leg in LEGS for a in "xyz"]
    cols += ["hip_height_ref", "pitch_ref", "hip_ref_x", "hip_ref_y", "hip_ref_z", "belt_x"]
    cols += ["wrench_fx", "wrench_fy", "wrench_fz", "wrench_mx", "wrench_my", "wrench_mz"]
    return cols


COLUMNS = _columns()
COL = {c: i for i, c in enumerate(COLUMNS)}


#: where the per-tick kernels write (``_log_state``, ``_log_decision``): the first column of each quantity
LOG_AT = np.array(
    [
        COL[c]
        for c in (
            *("t", "phase", "speed_cmd", "x", "qw", "roll", "vx", "wx"),
            *(f"{p}_{JOINTS[0]}" for p in ("q", "qd", "tau", "tau_ff", "abs_work", "tau_est")),
            *("belt_x", "contact_FR", "grf_FR_x", "foot_FR_x"),
            *("stride", "stride_phase", "stance_pair", "qp_ok", "contact_sched_FR", "qp_force_FR_x"),
            *("foot_target_FR_x", "hip_height_ref", "pitch_ref", "hip_ref_x", "wrench_fx"),
        )
    ],
    dtype=np.int64,
)


@njit(cache=True)
def _log_tick(row, at, t, phase, v_cmd, x, before, after, command, belt_x, contact, decided, d):
    """One tick into a log row: the state (``x``: the controller's state vector), the contact the
    controller saw (``contact``) and the ground reaction forces measured with it (``before``: the
    plant's read-outs of the previous tick, ``pipeline.plant.A_*``), the command (``command``:
    ``JointCommand.vector``) and what the physics of this tick applied (``after``: its read-outs);
    when ``decided``, what the controller decided (``d``: its decision vector, the
    ``controller.compiled.D_*`` layout)."""
    row[at[0]], row[at[1]], row[at[2]] = t, phase, v_cmd
    row[at[3] : at[3] + 3] = x[S_POSITION]
    row[at[4] : at[4] + 4] = x[S_QUATERNION]
    r = x[S_ROTATION]  # row major
    row[at[5]] = math.atan2(r[7], r[8])
    row[at[5] + 1] = math.asin(max(-1.0, min(1.0, -r[6])))  # pitch_of
    row[at[5] + 2] = math.atan2(r[3], r[0])
    row[at[6] : at[6] + 3] = x[S_VELOCITY]
    row[at[7] : at[7] + 3] = x[S_OMEGA]
    row[at[8] : at[8] + 12] = x[S_JOINT_POSITION]
    row[at[9] : at[9] + 12] = x[S_JOINT_VELOCITY]
    row[at[10] : at[10] + 12] = after[A_APPLIED]
    row[at[11] : at[11] + 12] = command[0:12]  # tau_ff
    row[at[12] : at[12] + 12] = after[A_ABS_WORK]
    row[at[13] : at[13] + 12] = after[A_TAU_EST]
    row[at[14]] = belt_x
    for leg in range(4):
        row[at[15] + leg] = 1.0 if contact[leg] else 0.0
    row[at[16] : at[16] + 12] = before[A_GRF]
    row[at[17] : at[17] + 12] = x[S_FOOT_POSITION]
    if decided:
        row[at[18]], row[at[19]], row[at[20]], row[at[21]] = d[D_STRIDE], d[D_STRIDE_PHASE], d[D_PAIR], d[D_QP_OK]
        row[at[22] : at[22] + 4] = d[D_CONTACT : D_CONTACT + 4]
        row[at[23] : at[23] + 12] = d[D_QP_FORCES : D_QP_FORCES + 12]
        row[at[24] : at[24] + 12] = d[D_TARGETS : D_TARGETS + 12]
        row[at[25]], row[at[26]] = d[D_HIP_HEIGHT], d[D_PITCH]
        row[at[27] : at[27] + 3] = d[D_HIP : D_HIP + 3]
        row[at[28] : at[28] + 6] = d[D_WRENCH : D_WRENCH + 6]


_NO_DECISION = np.zeros(D_SIZE)  # a stand tick's: nothing of it is logged (``_log_tick``)
HELD = ("settle", "record")  # protocol phases in which the speed must be held
PHASE_INDEX = {p: i for i, p in enumerate(PHASES)}  # the log's phase code


def stand_command() -> JointCommand:
    return JointCommand(
        tau_ff=np.zeros(12),
        q_des=STAND_POSE.copy(),
        qd_des=np.zeros(12),
        kp=np.tile(STAND_KP_LEG, 4),
        kd=np.tile(STAND_KD_LEG, 4),
    )


def simulate(spec: RunSpec, progress=None, time_steps: bool = False) -> RunResult:
    """Run ``spec`` to the end of its recording or to its first failure.  ``time_steps`` (benchmarks):
    also time MuJoCo's steps alone (``meta["timing_s"]["MuJoCo steps"]``, part of "physics")."""
    wall0 = wallclock.perf_counter()
    dt = spec.sim.control_dt
    default = spec.default_gait.periodic(dt)
    spec.gait.periodic(dt)
    model = build_mujoco_model(spec.sim.scene, spec.sim.timestep, spec.contact)
    plant = Plant(model, actuator=spec.actuator, belt_speed=spec.sim.belt_speed)
    plant.time_steps = time_steps
    reset_to_stand(model, plant.data, plant.index)
    plant.start_belt()
    protocol = Protocol(spec.protocol, spec.speed)
    monitor = FailureMonitor(spec.failure, dt)
    controller: BoundingController | None = None
    stand = stand_command()  # the plant only reads commands: one serves every stand tick
    pending = [stand] * spec.sim.latency_ticks

    max_time = (
        spec.protocol.stand_time
        + protocol.ramp_duration
        + spec.protocol.hold_time
        + (spec.protocol.transition_strides + 1) * max(spec.gait.stride_duration, spec.default_gait.stride_duration)
        + (spec.protocol.settle_strides + spec.protocol.record_strides + 3) * spec.gait.stride_duration
        + 2 * spec.default_gait.stride_duration
    )
    n_max = int(math.ceil(max_time / dt)) + 1
    log = np.full((n_max, len(COLUMNS)), np.nan)
    status, reason = "ok", ""
    n = 0
    threshold = spec.sim.contact_threshold
    perf = wallclock.perf_counter
    t_physics = t_state = t_qp = t_controller = 0.0  # s, wall time per part of the loop
    latency = spec.sim.latency_ticks
    i_height, i_up, i_forward = S_POSITION.start + 2, S_ROTATION.start + 8, S_VELOCITY.start  # in the state
    for n in range(n_max):
        # the foot sensors: mean normal force over the physics steps of the last tick
        before, body_contact = plant.out, plant.body_contact
        foot_contact = before[A_NORMAL_FORCE] > threshold
        c0 = perf()
        # the physics tick computed the state it ended in (the first tick reads it from MuJoCo)
        x = plant.state_vector
        st = RobotState(plant.data.time, x, foot_contact) if x is not None else plant.read_state(foot_contact)
        c1 = perf()
        t_state += c1 - c0
        t = st.time
        stride_count = controller.stride_count if controller else 0
        switched = controller.gait_switched if controller else False
        phase = protocol.update(t, stride_count, switched)
        if phase == "done":
            # a short tail after the recording, so the last recorded stride's closing touchdown is seen
            if t >= protocol.phase_start + TAIL_STRIDES * spec.gait.stride_duration:
                break
        v_cmd = protocol.speed(t)
        if phase == "stand":
            cmd, info = stand, None
        else:
            if controller is None:
                start = t - spec.protocol.start_phase * default.stride_duration
                controller = BoundingController(
                    spec.controller, default, dt, start_time=start, foot_plane_height=FOOT_RADIUS
                )
            if phase == "switch" and not controller.gait_switch_pending and not controller.gait_switched:
                steps = spec.default_gait.transition_to(spec.gait, spec.protocol.transition_strides, dt)
                controller.request_gait(steps, t)
            q0 = controller.qp.solve_time
            c2 = perf()
            cmd, info = controller.step(st, v_cmd)
            dq = controller.qp.solve_time - q0
            t_qp += dq
            t_controller += perf() - c2 - dq
        if latency:
            pending.append(cmd)
            plant.apply(pending.pop(0))
        else:
            plant.apply(cmd)
        c3 = perf()
        plant.advance(dt)
        t_physics += perf() - c3

        _log_tick(
            log[n],
            LOG_AT,
            t,
            PHASE_INDEX[phase],
            v_cmd,
            st.vector,
            before,
            plant.out,
            cmd.vector,
            plant.belt_x,
            foot_contact,
            info is not None,
            info.vector if info is not None else _NO_DECISION,
        )
        x = st.vector
        why = monitor.check(
            x[i_height],  # trunk height
            x[i_up],  # R[2, 2]
            x[i_forward],
            plant.finite,
            body_contact,
            controller.qp_failures_in_a_row if controller else 0,
            v_cmd,
            phase in HELD,
        )
        if why is None and n == n_max - 1:
            why = "did not finish its strides in the time allowed"
        if why is not None:
            status, reason = "failed", f"{why} at t = {t:.3f} s ({phase})"
            n += 1
            break
        if progress is not None and n % 500 == 0:
            progress(t, phase)
    else:
        n = n_max
    log = pd.DataFrame(log[:n], columns=COLUMNS)
    strides = recorded_strides(log, spec.gait.stride_duration)
    stats = {}
    if len(strides):
        first, last = strides["t_start"].iloc[0], strides["t_end"].iloc[-1]
        window = log[(log["t"] >= first) & (log["t"] <= last)]
        stats = {
            "mean_speed": float((window["x"].iloc[-1] - window["x"].iloc[0]) / (last - first)),
            "height_mean_m": float(window["z"].mean()),
            "height_pp_m": float(window["z"].max() - window["z"].min()),
            "pitch_mean_rad": float(window["pitch"].mean()),
            "pitch_pp_rad": float(window["pitch"].max() - window["pitch"].min()),
        }
    meta = {
        "status": status,
        "reason": reason,
        "model": MODEL_NAME,
        "total_mass_kg": float(model.body_subtreemass[plant.index.trunk_body]),
        "sim_time_s": float(plant.data.time),
        "wall_time_s": wallclock.perf_counter() - wall0,
        "max_penetration_m": plant.max_penetration,
        "qp_solves": controller.qp.solves if controller else 0,
        "qp_failures": controller.qp.failures if controller else 0,
        "timing_s": {
            # the state after a tick is computed at the end of the plant's tick: timed there
            "physics": t_physics - plant.state_time,
            "state and kinematics": t_state + plant.state_time,
            "force QP": t_qp,
            "controller, rest": t_controller,
            **({"MuJoCo steps": plant.step_time} if time_steps else {}),
        },
        "recorded_strides": len(strides),
        **stats,
        "spec": _plain(asdict(spec)),
    }
    return RunResult(log, meta, strides)


def recorded_strides(log: pd.DataFrame, stride_duration: float) -> pd.DataFrame:
    """The measured gait (``measure_bound``) of the strides that open inside the recording window; a
    measured touchdown may fall up to a quarter stride either side of the scheduled boundary."""
    in_record = log["phase"] == PHASES.index("record")
    if not in_record.any():
        return measure_bound(np.zeros(0), np.zeros((0, 4), dtype=bool))
    t_start = float(log.loc[in_record, "t"].iloc[0])
    after = log["phase"] == PHASES.index("done")
    t_end = float(log.loc[after, "t"].iloc[0]) if after.any() else float(log["t"].iloc[-1]) + 1.0
    margin = 0.25 * stride_duration
    window = log[(log["t"] >= t_start - margin) & (log["phase"] >= PHASES.index("settle"))]
    strides = measure_bound(window["t"].to_numpy(), window[[f"contact_{leg}" for leg in LEGS]].to_numpy() > 0.5)
    keep = (strides["t_start"] >= t_start - margin) & (strides["t_start"] < t_end - margin) if len(strides) else []
    return strides[keep].reset_index(drop=True) if len(strides) else strides


def _plain(obj):
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    return obj
