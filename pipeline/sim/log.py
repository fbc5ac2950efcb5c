"""The per-tick log of a run: one row per control tick, SI units, world frame (on a treadmill the belt's).

The row is a record (``LOG``) written by one compiled kernel (``log_tick``); the table's columns are the
record's fields spelled out (``COLUMNS``: ``q_FR_hip``, ``grf_RL_z``, ...), so the layout is defined once.

Columns: t (s), phase (``controller.protocol.PHASES`` index), speed_cmd; stride, stride_phase,
stance_pair (0 flight, 1 front, 2 rear), qp_ok; trunk pose x y z, quaternion qw..qz, roll pitch yaw (rad,
ZYX, pitch positive nose down), velocity vx vy vz, angular velocity wx wy wz (world); per joint q, qd,
tau (applied at the tick's first physics step), tau_ff (commanded feed-forward), tau_est (the reported
torque), abs_work and positive_work (physics-rate |tau qd| dt and max(tau qd, 0) dt of the tick, J),
copper_loss (the motor's physics-rate copper loss of the tick, J), tau_demand (the largest |torque| the joint's
actuators asked for in a physics step of the tick, before the 33.5 N m clamp), qd_max (the largest |qd|
after a physics step of the tick); per leg contact_sched (scheduled), contact (the foot sensor the
controller saw), contact_steps (bit k: in contact in physics step k of the tick, which starts at t), grf
(measured ground-on-foot force, mean over the tick's physics steps), qp_force (asked of the QP), foot
(foot-sphere centre), foot_target; hip_height_ref (above the foot-centre plane), pitch_ref, hip_ref,
belt_x, the desired wrench (N, N m about the COM), and electrical_none, electrical_bus (the electrical
energy of the tick at the physics rate, J, with no regeneration and with a shared bus: robot.actuator).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from numba import njit

from robot.constants import JOINTS, LEGS

LOG = np.dtype(
    [
        *((name, "f8") for name in ("t", "phase", "speed_cmd", "stride", "stride_phase", "stance_pair", "qp_ok")),
        *((name, "f8", 3) for name in ("position",)),
        ("quaternion", "f8", 4),
        *((name, "f8", 3) for name in ("euler", "velocity", "omega")),
        *((name, "f8", 12) for name in ("q", "qd", "tau", "tau_ff", "tau_est", "abs_work")),  # per joint
        *((name, "f8", 12) for name in ("positive_work", "copper_loss", "tau_demand", "qd_max")),
        ("electrical", "f8", 2),
        *((name, "f8", 4) for name in ("contact_sched", "contact", "contact_steps")),  # per leg
        *((name, "f8", (4, 3)) for name in ("grf", "qp_force", "foot", "foot_target")),  # per leg, x y z
        ("hip_height_ref", "f8"),
        ("pitch_ref", "f8"),
        ("hip_ref", "f8", 3),
        ("belt_x", "f8"),
        ("wrench", "f8", 6),
    ]
)

_NAMED = {
    "position": ("x", "y", "z"),
    "quaternion": ("qw", "qx", "qy", "qz"),
    "euler": ("roll", "pitch", "yaw"),
    "velocity": ("vx", "vy", "vz"),
    "omega": ("wx", "wy", "wz"),
    "electrical": ("electrical_none", "electrical_bus"),
    "hip_ref": ("hip_ref_x", "hip_ref_y", "hip_ref_z"),
    "wrench": tuple(f"wrench_{c}" for c in ("fx", "fy", "fz", "mx", "my", "mz")),
}


def _columns(dtype: np.dtype) -> list[str]:
    cols = []
    for name in dtype.names:
        shape = dtype[name].shape
        if not shape:
            cols.append(name)
        elif name in _NAMED:
            cols += list(_NAMED[name])
        elif shape == (12,):
            cols += [f"{name}_{j}" for j in JOINTS]
        elif shape == (4,):
            cols += [f"{name}_{leg}" for leg in LEGS]
        elif shape == (4, 3):
            cols += [f"{name}_{leg}_{a}" for leg in LEGS for a in "xyz"]
        else:
            raise ValueError(f"log field {name} of shape {shape} has no column names")
    return cols


COLUMNS = _columns(LOG)


def new_log(ticks: int) -> np.ndarray:
    """A log of ``ticks`` rows, NaN everywhere (a stand tick decides nothing: its decision columns stay NaN)."""
    log = np.empty(ticks, LOG)
    log.view(np.float64)[:] = math.nan
    return log


def log_frame(log: np.ndarray) -> pd.DataFrame:
    """The log as a table with ``COLUMNS``."""
    flat = np.ascontiguousarray(log).view(np.float64).reshape(len(log), len(COLUMNS))
    return pd.DataFrame(flat, columns=COLUMNS)


@njit(cache=True)
def log_tick(
    log: np.ndarray,
    n: int,
    phase: int,
    state: np.ndarray,
    after: np.ndarray,
    tick: np.ndarray,
    belt_x: float,
    decided: bool,
) -> None:
    """Row ``n`` of ``log``: the state the controller saw (``state``, a ``STATE`` record, with the foot
    sensors it read), the commanded speed and feed-forward torque and, when ``decided``, what else the
    controller decided (``tick``, its ``TICK`` record), and what the physics of this tick did (``after``,
    its ``PHYSICS`` record: torques, work, contacts, ground forces)."""
    row, s, a, d = log[n], state[0], after[0], tick[0]
    row.t, row.phase, row.speed_cmd = s.time, phase, d.speed_cmd
    r = s.rotation
    for i in range(3):
        row.position[i] = s.position[i]
        row.velocity[i] = s.velocity[i]
        row.omega[i] = s.omega[i]
    for i in range(4):
        row.quaternion[i] = s.quaternion[i]
    row.euler[0] = math.atan2(r[2, 1], r[2, 2])
    row.euler[1] = math.asin(max(-1.0, min(1.0, -r[2, 0])))
    row.euler[2] = math.atan2(r[1, 0], r[0, 0])
    for j in range(12):
        row.q[j] = s.joint_position[j]
        row.qd[j] = s.joint_velocity[j]
        row.tau[j] = a.applied_torque[j]
        row.tau_ff[j] = d.tau_ff[j]
        row.abs_work[j] = a.abs_work[j]
        row.positive_work[j] = a.positive_work[j]
        row.copper_loss[j] = a.copper_loss[j]
        row.tau_est[j] = a.tau_est[j]
        row.tau_demand[j] = a.torque_demand[j]
        row.qd_max[j] = a.joint_speed[j]
    row.electrical[0], row.electrical[1] = a.electrical[0], a.electrical[1]
    row.belt_x = belt_x
    for leg in range(4):
        row.contact[leg] = 1.0 if s.foot_contact[leg] else 0.0
        row.contact_steps[leg] = a.contact_steps[leg]
        for i in range(3):
            row.grf[leg, i] = a.grf[leg, i]
            row.foot[leg, i] = s.foot_position[leg, i]
    if decided:
        row.stride, row.stride_phase, row.stance_pair, row.qp_ok = d.stride, d.stride_phase, d.stance_pair, d.qp_ok
        for leg in range(4):
            row.contact_sched[leg] = d.contact[leg]
            for i in range(3):
                row.qp_force[leg, i] = d.qp_force[leg, i]
                row.foot_target[leg, i] = d.foot_target[leg, i]
        row.hip_height_ref, row.pitch_ref = d.hip_height_ref, d.pitch_ref
        for i in range(3):
            row.hip_ref[i] = d.hip_ref[i]
        for i in range(6):
            row.wrench[i] = d.wrench[i]
