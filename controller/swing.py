"""Swing legs: cycloid foot trajectory from lift-off to a Raibert foot placement.

Positions in the world frame (m), velocities m/s, times s.  The authors' law (controller.md section 4):
x and y follow a cycloid start + (end - start)(s - sin s)/(2 pi), z rises by the step height h with
(1 - cos s)/2, with s = 2 pi * swing phase; the end point is recomputed every tick.

The controller evaluates these laws inside its compiled legs kernel (``controller.compiled.legs_command``);
the numpy functions here are their readable statement, which the tests hold the kernel to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SwingParameters:
    step_height: float = 0.08  # h, m
    # Raibert feedback gains on the speed error (authors': 0.005 front, 0.001 rear, 0.005 lateral), s
    k_forward_front: float = 0.005
    k_forward_rear: float = 0.001
    k_lateral: float = 0.005
    # The swing ends this high above the ground (m) and the stance force brings the foot down: a swing
    # aimed at the ground landed about 4 ticks early (the swing PD lags its target).
    touchdown_height: float = 0.003
    # Foothold offsets along the heading from the hip's neutral point, front and rear pairs, m.  The A1's
    # knees point backward, so a foot carried behind its hip needs less knee torque for the same force:
    # with the rear feet 4 cm back the rear knees stay under 33.5 N m at 2.5 m/s (under the hip they
    # needed about 40 N m at the 95th percentile and the bound failed above about 1.6 m/s).
    foothold_offset_front: float = 0.0
    foothold_offset_rear: float = -0.04


def cycloid(
    start: np.ndarray,
    end: np.ndarray,
    phase: np.ndarray | float,
    swing_duration: np.ndarray | float,
    step_height: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Foot position and velocity on the cycloid at ``phase`` in [0, 1] of a swing lasting
    ``swing_duration``: x, y and the base height go from ``start`` to ``end`` with the cycloid's
    weight, z adds a bump of ``step_height``.  ``start``, ``end``: (3,) or (n, 3) with ``phase`` and
    ``swing_duration`` scalars or (n,)."""
    phase = np.clip(np.asarray(phase, dtype=float), 0.0, 1.0)
    duration = np.asarray(swing_duration, dtype=float)
    s = 2.0 * math.pi * phase
    w = (s - np.sin(s)) / (2.0 * math.pi)
    dw = (1.0 - np.cos(s)) / duration
    delta = end - start
    pos = start + delta * w[..., None]
    vel = delta * dw[..., None]
    pos[..., 2] += step_height * (1.0 - np.cos(s)) / 2.0
    vel[..., 2] += step_height * math.pi * np.sin(s) / duration
    return pos, vel


def raibert_foothold(
    hip_world: np.ndarray,
    velocity: np.ndarray,
    velocity_goal: np.ndarray,
    remaining_swing: np.ndarray | float,
    stance_duration: np.ndarray | float,
    k_forward: np.ndarray | float,
    k_lateral: float,
    ground_height: float,
) -> np.ndarray:
    """Touchdown point (world, m) under the hip's neutral point: the hip travels ``remaining_swing`` s
    more before touchdown, then half a stance; plus feedback on the speed error.  ``hip_world`` (3,) or
    (n, 3) with ``remaining_swing``, ``stance_duration`` and ``k_forward`` scalars or (n,);
    ``velocity`` and ``velocity_goal`` (3,), world frame."""
    lead = np.asarray(remaining_swing, dtype=float) + 0.5 * np.asarray(stance_duration, dtype=float)
    p = np.array(hip_world, dtype=float)
    p[..., 0] += velocity[0] * lead + np.asarray(k_forward) * (velocity[0] - velocity_goal[0])
    p[..., 1] += velocity[1] * lead + k_lateral * (velocity[1] - velocity_goal[1])
    p[..., 2] = ground_height
    return p
