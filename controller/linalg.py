"""Small compiled helpers on 3-vectors and 3x3 matrices, shared by the per-tick kernels (numba).

Rotations are body-to-world matrices; quaternions are (w, x, y, z), MuJoCo's order.  ``quat_to_matrix``
and ``rotation_log`` are the laws (one implementation each); ``quaternion_matrix`` is the checked
Python entry point.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_jit = njit(cache=True)


@_jit
def mat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """3x3 times 3x3."""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]
    return out


@_jit
def mat_vec(a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """3x3 times a 3-vector."""
    out = np.empty(3)
    for i in range(3):
        out[i] = a[i, 0] * x[0] + a[i, 1] * x[1] + a[i, 2] * x[2]
    return out


@_jit
def mat_tvec(a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """3x3 transposed times a 3-vector."""
    out = np.empty(3)
    for i in range(3):
        out[i] = a[0, i] * x[0] + a[1, i] * x[1] + a[2, i] * x[2]
    return out


@_jit
def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@_jit
def solve3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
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


@_jit
def quat_to_matrix(w: float, x: float, y: float, z: float, rot: np.ndarray) -> None:
    """Rotation matrix of the unit quaternion (w, x, y, z) into ``rot`` (3, 3)."""
    rot[0, 0], rot[0, 1], rot[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    rot[1, 0], rot[1, 1], rot[1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    rot[2, 0], rot[2, 1], rot[2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)


def quaternion_matrix(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix (body to world) of a unit quaternion in (w, x, y, z) order."""
    q = np.asarray(quat, dtype=float)
    if q.shape != (4,) or not np.all(np.isfinite(q)):
        raise ValueError(f"a quaternion is 4 finite numbers (w, x, y, z), got {quat!r}")
    rot = np.empty((3, 3))
    quat_to_matrix(q[0], q[1], q[2], q[3], rot)
    return rot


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
def pitch_of(r: np.ndarray) -> float:
    """Pitch of a rotation matrix, ZYX convention, positive nose down, rad."""
    return math.asin(max(-1.0, min(1.0, -r[2, 0])))
