"""Closed-form kinematics of one A1 leg (docs/sources.md, "Swing leg"): forward kinematics, its Jacobian and
the inverse kinematics on the knee-backward branch.

Frames and units: the foot-sphere centre relative to the leg's hip (abduction) joint, in the trunk frame,
m; joint angles (hip, thigh, calf) in rad.  ``side`` is +1 for left legs and -1 for right legs; the
abduction offset is ``ABDUCTION_OFFSET * side``.

``ik``, ``fk`` and ``jacobian`` are the compiled laws (the swing legs' joint targets, the MPC's torque
limits); ``leg_ik``, ``leg_fk`` and ``leg_jacobian`` their checked Python entry points.  The controller's
per-tick kinematics come from ``controller.kinematics.ChainKinematics``; tests hold all of them to
Pinocchio's full model.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from robot.constants import ABDUCTION_OFFSET, CALF_LENGTH, THIGH_LENGTH

#: ``ik`` status codes
IK_OK, IK_INSIDE_ABDUCTION, IK_OUT_OF_REACH = 0, 1, 2


class UnreachableError(ValueError):
    """A foot position outside a leg's reachable workspace."""


@njit(cache=True)
def ik(px: float, py: float, pz: float, l1: float, l2: float, l3: float) -> tuple[float, float, float, int]:
    """(hip, thigh, calf, status) placing the foot at (px, py, pz) relative to the hip joint (trunk frame),
    knee-backward branch; ``l1`` the signed abduction offset, ``l2``, ``l3`` thigh and calf lengths (m).
    An unreachable point is clamped onto the workspace (``leg_ik`` documents the clamp) and the status
    says which bound applied."""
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


@njit(cache=True)
def fk(q1: float, q2: float, q3: float, l1: float, l2: float, l3: float, out: np.ndarray) -> None:
    """Foot-sphere centre relative to the hip (abduction) joint, trunk frame, m, into ``out`` (3,);
    ``l1`` the signed abduction offset, ``l2``, ``l3`` thigh and calf lengths (m)."""
    s1, c1 = math.sin(q1), math.cos(q1)
    zp = -l2 * math.cos(q2) - l3 * math.cos(q2 + q3)
    out[0] = -l2 * math.sin(q2) - l3 * math.sin(q2 + q3)
    out[1] = l1 * c1 - zp * s1
    out[2] = l1 * s1 + zp * c1


@njit(cache=True)
def jacobian(q1: float, q2: float, q3: float, l1: float, l2: float, l3: float, out: np.ndarray) -> None:
    """d fk / d q (3 x 3, trunk frame, m/rad) into ``out``."""
    s1, c1 = math.sin(q1), math.cos(q1)
    s2, c2 = math.sin(q2), math.cos(q2)
    s23, c23 = math.sin(q2 + q3), math.cos(q2 + q3)
    zp = -l2 * c2 - l3 * c23
    dzp2, dzp3 = l2 * s2 + l3 * s23, l3 * s23
    out[0, 0], out[0, 1], out[0, 2] = 0.0, -l2 * c2 - l3 * c23, -l3 * c23
    out[1, 0], out[1, 1], out[1, 2] = -l1 * s1 - zp * c1, -dzp2 * s1, -dzp3 * s1
    out[2, 0], out[2, 1], out[2, 2] = l1 * c1 - zp * s1, dzp2 * c1, dzp3 * c1


def leg_fk(q: np.ndarray, side: int) -> np.ndarray:
    """Foot-sphere centre relative to the leg's hip (abduction) joint, trunk frame, m, for joint angles
    ``q`` = (hip, thigh, calf), rad (``fk``)."""
    out = np.empty(3)
    fk(float(q[0]), float(q[1]), float(q[2]), ABDUCTION_OFFSET * side, THIGH_LENGTH, CALF_LENGTH, out)
    return out


def leg_jacobian(q: np.ndarray, side: int) -> np.ndarray:
    """d leg_fk / d q (3x3), trunk frame, m/rad (``jacobian``)."""
    out = np.empty((3, 3))
    jacobian(float(q[0]), float(q[1]), float(q[2]), ABDUCTION_OFFSET * side, THIGH_LENGTH, CALF_LENGTH, out)
    return out


def leg_ik(p: np.ndarray, side: int, *, clamp: bool = False) -> np.ndarray:
    """Joint angles (hip, thigh, calf), rad, placing the foot at ``p`` (relative to the hip joint, trunk
    frame, m), knee-backward branch (calf angle in [-pi, 0]).

    An unreachable ``p`` raises ``UnreachableError`` unless ``clamp`` is true; then the documented clamp
    applies: the point is pulled radially (about the thigh joint's sagittal circle) onto the workspace
    boundary, i.e. the leg is fully stretched (or fully folded) towards ``p``, and a point closer to
    the abduction axis than the abduction offset is treated as lying on that cylinder.  Never NaN.
    """
    px, py, pz = float(p[0]), float(p[1]), float(p[2])
    l1, l2, l3 = ABDUCTION_OFFSET * side, THIGH_LENGTH, CALF_LENGTH
    if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(pz)):
        raise UnreachableError(f"foot position must be finite, got {p!r}")
    q1, q2, q3, status = ik(px, py, pz, l1, l2, l3)
    if status != IK_OK and not clamp:
        if status == IK_INSIDE_ABDUCTION:
            raise UnreachableError(f"foot position {p!r} lies within {abs(l1)} m of the abduction axis")
        reach = math.sqrt(px * px + py * py + pz * pz - l1 * l1)
        raise UnreachableError(
            f"foot position {p!r} is {reach:.4f} m from the thigh joint; reachable is "
            f"[{abs(l2 - l3):.3f}, {l2 + l3:.3f}] m"
        )
    return np.array([q1, q2, q3])
