"""The energy measures a trajectory is optimised and scored by: the study's (``pipeline.analysis.
energetics``, ``robot.actuator``), on a stride given at nodes instead of physics steps.

* ``cot``, eq. 3: Σ_j |u_j q̇_j|, the motors' absolute mechanical power;
* ``cot_positive``: Σ_j max(u_j q̇_j, 0);
* ``cot_electrical``: what the battery pays with the joints on one bus (``robot.actuator``'s ``bus``
  policy): max(Σ_j u_j q̇_j + (R / (K_t N)^2) u_j^2, 0).

Each over m g d.  For the programme's derivatives |x| becomes sqrt(x² + ε²) - ε and max(x, 0) becomes
(x + sqrt(x² + ε²)) / 2, ε in W (``StrideProblem.smoothing``): the smoothed |x| lies within ε below |x|,
the smoothed max within ε / 2 above max(x, 0), so the smoothed COT approaches the exact one as ε shrinks.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from robot.actuator import ActuatorSettings

MEASURES = ("cot", "cot_positive", "cot_electrical")


def smooth_abs(x, eps: float):
    return ca.sqrt(x**2 + eps**2) - eps


def smooth_max0(x, eps: float):
    return 0.5 * (x + ca.sqrt(x**2 + eps**2))


def smooth_power(measure: str, u, qd, actuator: ActuatorSettings, eps: float):
    """The smoothed power (W) of ``measure`` at one instant: ``u`` motor torques (N m), ``qd`` joint
    speeds (rad/s), 12 each, CasADi or numpy."""
    if measure == "cot":
        return ca.sum1(smooth_abs(u * qd, eps))
    if measure == "cot_positive":
        return ca.sum1(smooth_max0(u * qd, eps))
    if measure == "cot_electrical":
        return smooth_max0(ca.sum1(u * qd + actuator.copper_coefficient * u**2), eps)
    raise ValueError(f"measure must be one of {MEASURES}, got {measure!r}")


def exact_power(measure: str, u: np.ndarray, qd: np.ndarray, actuator: ActuatorSettings) -> np.ndarray:
    """``measure``'s power (W) at each row of ``u``, ``qd`` (nodes x 12), without smoothing."""
    mech = u * qd
    if measure == "cot":
        return np.abs(mech).sum(axis=1)
    if measure == "cot_positive":
        return np.maximum(mech, 0.0).sum(axis=1)
    if measure == "cot_electrical":
        return np.maximum((mech + actuator.copper_coefficient * u**2).sum(axis=1), 0.0)
    raise ValueError(f"measure must be one of {MEASURES}, got {measure!r}")
