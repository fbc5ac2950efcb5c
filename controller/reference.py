"""Reference motion of the trunk: the SLIP hip-height law (paper eq. 2), the pitch reference, and the
desired COM position and velocity derived from the hip reference.

Heights are measured to the plane of the foot-sphere centres (as the authors' estimator measures them,
controller.md section 6): a3 = 0.30 m is the hip height above the foot centres, about 0.02 m less than
the height above the ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controller.compiled import plan_pitch, planned_force, slip_height


@dataclass(frozen=True)
class SlipCoefficients:
    """Coefficients of paper eq. 2 (the authors' values, controller.md section 2.2): dip amplitude
    a1 + a2 v (m), offset a3 - a4 v (m), v the commanded forward speed (m/s)."""

    a1: float = 0.01
    a2: float = 0.0025
    a3: float = 0.30
    a4: float = 0.01


def hip_height_reference(
    time_in_stance: float, stance_duration: float, speed: float, c: SlipCoefficients
) -> tuple[float, float]:
    """Desired height (m, above the foot-centre plane) and vertical velocity (m/s) of the stance pair's
    hip centre, paper eq. 2: z = -(a1 + a2 v) sin(pi t_s / (T gamma)) + (a3 - a4 v)."""
    return slip_height(time_in_stance, stance_duration, speed, c.a1, c.a2, c.a3, c.a4)


@dataclass(frozen=True)
class PitchReference:
    """Pitch reference (rad, positive nose down) as a function of the commanded speed and the stride
    phase since front touchdown: mean + amplitude * cos(2 pi phase - lag).

    ``law="impulse"`` (the default) is the free pitch oscillation that the planned stance impulses drive
    (``ImpulsePlan``), with its rate; ``law="authors"`` is the authors' hand-fitted simulation law
    (controller.md section 2.4: piecewise in v, continuous at v = 2 m/s, fitted to their T = 0.26 s,
    gamma = 0.4 gait), without a rate reference; ``law="level"`` asks for zero pitch.
    """

    law: str = "impulse"
    scale: float = 1.0
    mean_pitch: float = 0.0  # rad, mean of the impulse law

    def __post_init__(self) -> None:
        if self.law not in ("impulse", "authors", "level"):
            raise ValueError(f"pitch law must be 'impulse', 'authors' or 'level', got {self.law!r}")

    def __call__(self, speed: float, stride_phase: float) -> float:
        """The authors' or level law (the impulse law is evaluated by ``ImpulsePlan.pitch``)."""
        if self.law in ("level", "impulse"):
            return 0.0
        v = speed
        if v < 2.0:
            mean, amp, lag = -0.05 * v, 0.05 + 0.015 * v, math.pi / (15.0 - 6.5 * v)
        else:
            mean = -0.10 - 0.01 * (v - 2.0)
            amp = 0.08 + 0.03 * (v - 2.0)
            lag = math.pi / (2.0 - 0.1 * (v - 2.0))
        return self.scale * (mean + amp * math.cos(2.0 * math.pi * stride_phase - lag))


def com_reference_from_hip(
    hip_position: np.ndarray,
    hip_velocity: np.ndarray,
    hip_from_com_body: np.ndarray,
    rotation: np.ndarray,
    angular_velocity: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Desired COM position and velocity (world, m and m/s) from the desired hip-centre position and
    velocity: r_com = r_hip + r_{com/hip}, v_com = v_hip + omega x r_{com/hip} (paper section II.C),
    with r_{com/hip} = -R hip_from_com_body and ``angular_velocity`` the trunk's (world, rad/s)."""
    com_from_hip = -(rotation @ hip_from_com_body)
    return hip_position + com_from_hip, hip_velocity + np.cross(angular_velocity, com_from_hip)


class ImpulsePlan:
    """Vertical impulse and pitch plan of a two-pair gait (front legs 0, 1; rear legs 2, 3).

    Each pair's stance carries a vertical force F(t) = s m g (T / t_s) sin(pi t / t_s)^p / c_p (c_p the
    mean of sin^p over the stance; p = 1 is a half sine, smaller p is flatter with a lower peak), so
    that the two pairs deliver the stride's weight impulse m g T between them; the shares s cancel
    the pairs' pitching impulses about the COM (s_front = d_rear / (d_front + d_rear), d the distance
    along the trunk from the COM to the pair's hips).  The pitching moment -d F (front, nose up) and
    +d F (rear, nose down) drives the free pitch oscillation the paper lets the torso make ("allowing the
    torso to rotate freely"); integrated over the stride with zero mean rate and ``mean_pitch`` mean
    angle, it gives the pitch and pitch-rate reference.  Stride phase 0 is the front-pair touchdown.
    """

    def __init__(
        self,
        duty_front: float,
        duty_rear: float,
        rear_offset: float,
        stride_duration: float,
        mass: float,
        pitch_inertia: float,
        com_x: float,
        hip_x: float,
        mean_pitch: float = 0.0,
        profile_exponent: float = 1.0,
        pitch_freedom: float = 1.0,
        max_pitch_amplitude: float | None = None,
        samples: int = 800,
    ) -> None:
        self.T = stride_duration
        self.exponent = profile_exponent
        # mean of sin(pi s)^p over s in [0, 1]: the profile is normalised by it
        self.profile_mean = math.gamma((profile_exponent + 1.0) / 2.0) / (
            math.sqrt(math.pi) * math.gamma(profile_exponent / 2.0 + 1.0)
        )
        self.d_front, self.d_rear = hip_x - com_x, hip_x + com_x
        self.share_front = self.d_rear / (self.d_front + self.d_rear)
        self.share_rear = 1.0 - self.share_front
        self.mass = mass
        self.duty = (duty_front, duty_rear)
        self.offset_rear = rear_offset
        phase = (np.arange(samples) + 0.5) / samples
        moment = np.zeros(samples)
        for start, duty, share, arm in (
            (0.0, duty_front, self.share_front, -self.d_front),
            (rear_offset, duty_rear, self.share_rear, self.d_rear),
        ):
            u = (phase - start) % 1.0
            inside = u < duty
            shape = np.sin(math.pi * np.clip(u / duty, 0.0, 1.0)) ** profile_exponent
            force = share * mass * 9.81 / duty / self.profile_mean * shape
            moment += np.where(inside, arm * force, 0.0)
        dt = stride_duration / samples
        rate = np.cumsum(moment / pitch_inertia) * dt
        rate -= rate.mean()
        angle = np.cumsum(rate) * dt
        #: peak to peak of the free oscillation (c = 1), rad; it grows as T^2
        self.free_pitch_amplitude = float(angle.max() - angle.min())
        if max_pitch_amplitude is not None and self.free_pitch_amplitude > 0.0:
            pitch_freedom = min(pitch_freedom, max_pitch_amplitude / self.free_pitch_amplitude)
        self.pitch_freedom = pitch_freedom
        rate *= pitch_freedom
        angle *= pitch_freedom
        angle += mean_pitch - angle.mean()
        self._phase, self._rate, self._angle = phase, rate, angle

    def vertical_force(self, pair: str, time_in_stance: float, share: float | None = None) -> float:
        """Planned vertical force of ``pair`` ("front"/"rear") at ``time_in_stance`` s, N, carrying
        ``share`` of the stride's weight impulse (default: the plan's share)."""
        duty = self.duty[0] if pair == "front" else self.duty[1]
        if share is None:
            share = self.share_front if pair == "front" else self.share_rear
        return planned_force(share, self.mass, duty, self.T, self.profile_mean, self.exponent, time_in_stance)

    def pitch(self, stride_phase: float) -> tuple[float, float]:
        """(pitch, pitch rate) reference at ``stride_phase`` in [0, 1): rad (positive nose down), rad/s."""
        return plan_pitch(self._angle, self._rate, stride_phase)

    @property
    def samples(self) -> tuple[np.ndarray, np.ndarray]:
        """(pitch, pitch rate) at the plan's samples, (i + 0.5) / n of the stride."""
        return self._angle, self._rate

    @property
    def pitch_amplitude(self) -> float:
        """Peak-to-peak of the planned pitch, rad."""
        return float(self._angle.max() - self._angle.min())
