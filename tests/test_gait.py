"""Gait scheduler: timing identities of the periodic form and of the paper's bound."""

from __future__ import annotations

import numpy as np
import pytest

from controller.gait import Gait, PeriodicGait
from robot.schema import ConfigError, validate


def sampled(gait: PeriodicGait, n: int = 20000) -> tuple[np.ndarray, np.ndarray]:
    t = (np.arange(n) + 0.5) / n * gait.stride_duration * 3
    contact = np.array([[gait.leg_state(leg, ti)[0] for leg in range(4)] for ti in t])
    return t, contact


@pytest.mark.parametrize("gamma, phi, T", [(0.22, 0.5, 0.22), (0.3, 0.64, 0.36), (0.14, 0.4, 0.14)])
def test_bound_timing(gamma, phi, T):
    bound = Gait(gamma, phi, T)
    gait = bound.periodic(0.002)
    t, contact = sampled(gait)
    np.testing.assert_allclose(contact.mean(axis=0), gamma, atol=1e-3)
    assert gait.stance_durations == pytest.approx((gamma * T,) * 4)
    assert gait.swing_durations == pytest.approx(((1 - gamma) * T,) * 4)
    # flights: (1 - phi - gamma) T after front lift-off, (phi - gamma) T after rear lift-off
    flights = gait.flight_phases()
    assert [b - a for a, b in flights] == pytest.approx([1 - phi - gamma, phi - gamma])
    assert bound.flight_after_front == pytest.approx((1 - phi - gamma) * T)
    assert bound.flight_after_rear == pytest.approx((phi - gamma) * T)
    assert bound.has_two_flights
    # the rear pair touches down (1 - phi) T after the front pair: phi T before the next front touchdown
    front_td = t[1:][contact[1:, 0] & ~contact[:-1, 0]]
    rear_td = t[1:][contact[1:, 2] & ~contact[:-1, 2]]
    rear_after = rear_td[rear_td > front_td[0]][0]
    assert (rear_after - front_td[0]) / T == pytest.approx(1 - phi, abs=1e-3)
    # pairs move together
    assert (contact[:, 0] == contact[:, 1]).all() and (contact[:, 2] == contact[:, 3]).all()


def test_phases_and_strides():
    gait = Gait(0.22, 0.5, 0.22).periodic()
    assert gait.leg_state(0, 0.0) == (True, 0.0)
    assert gait.leg_state(0, 0.11 * 0.22)[1] == pytest.approx(0.5)  # mid-stance
    contact, ph = gait.leg_state(2, 0.0)
    assert not contact and ph == pytest.approx((0.5 - 0.22) / 0.78)
    assert gait.stride_index(0.22 * 3 + 1e-6) == 3
    assert gait.stride_phase(0.22 * 3.25) == pytest.approx(0.25)
    assert gait.time_in_stance(0, 0.22 * 2 + 0.01) == pytest.approx(0.01)


def test_general_form_trot_and_pronk():
    trot = PeriodicGait((0.6,) * 4, (0.0, 0.5, 0.5, 0.0), 0.4)
    _, contact = sampled(trot)
    assert (contact[:, 0] == contact[:, 3]).all() and (contact[:, 1] == contact[:, 2]).all()
    assert trot.flight_phases() == []  # duty 0.6 > 0.5: no flight
    pronk = PeriodicGait((0.3,) * 4, (0.0,) * 4, 0.3)
    assert [b - a for a, b in pronk.flight_phases()] == pytest.approx([0.7])
    one_flight = Gait(0.3, 0.2, 0.3)  # gamma > phi: rear and front stances overlap
    assert not one_flight.has_two_flights and len(one_flight.periodic().flight_phases()) == 1


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(duty_factor=1.2, phase_shift=0.5, stride_duration=0.22), "duty_factor must be in \\(0, 1\\)"),
        (dict(duty_factor=0.0, phase_shift=0.5, stride_duration=0.22), "duty_factor"),
        (dict(duty_factor=0.2, phase_shift=1.0, stride_duration=0.22), "phase_shift must be in \\(0, 1\\)"),
        (dict(duty_factor=0.2, phase_shift=0.5, stride_duration=0.0), "stride_duration must be in \\[0.05, 2\\] s"),
        (dict(duty_factor=0.2, phase_shift=0.5, stride_duration=float("nan")), "stride_duration"),
    ],
)
def test_bound_rejects_bad_parameters(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        validate(Gait, kwargs)
    with pytest.raises(ValueError):
        Gait(**kwargs)


def test_periodic_rejects_bad_parameters():
    with pytest.raises(ConfigError, match="offsets\\[2\\] must be in \\[0, 1\\)"):
        validate(PeriodicGait, dict(duty_factors=(0.2,) * 4, offsets=(0.0, 0.0, 1.0, 1.0), stride_duration=0.22))
    with pytest.raises(ConfigError, match="duty_factors\\[1\\] must be in \\(0, 1\\)"):
        validate(PeriodicGait, dict(duty_factors=(0.2, -0.1, 0.2, 0.2), offsets=(0.0,) * 4, stride_duration=0.22))
    with pytest.raises(ValueError, match="not a whole number of control ticks.*nearest: 0.22"):
        Gait(0.22, 0.5, 0.2209).periodic(0.002)
    with pytest.raises(ConfigError, match="duty_factors\\[3\\] is missing"):
        validate(PeriodicGait, dict(duty_factors=(0.2,) * 3, offsets=(0.0,) * 4, stride_duration=0.22))


def test_the_gallop_is_a_bound_whose_left_feet_land_later():
    gallop = Gait(0.22, 0.40, 0.22, "gallop", lead=0.08)
    gait = gallop.periodic(0.002)
    assert gait.offsets == pytest.approx((0.0, 0.08, 0.60, 0.68))
    _, contact = sampled(gait)
    np.testing.assert_allclose(contact.mean(axis=0), 0.22, atol=1e-3)
    # two flights, each shortened by the lead: (1 - phi - gamma - lead) T and (phi - gamma - lead) T
    assert [b - a for a, b in gait.flight_phases()] == pytest.approx([1 - 0.40 - 0.22 - 0.08, 0.40 - 0.22 - 0.08])
    # a lead wrapping past the stride's end is taken modulo T
    assert Gait(0.2, 0.25, 0.3, "gallop", lead=0.3).periodic().offsets[3] == pytest.approx(0.05)


def test_a_transition_from_the_bound_to_a_gallop_moves_the_left_feet_forward_by_the_lead():
    # RL's offset goes 0.75 -> 1.05 (= 0.05): forward by the lead, 0.3, not back through the stride (the
    # offsets are interpolated unwrapped; the study's transitions all start from the bound)
    steps = Gait(0.2, 0.25, 0.3).transition_to(Gait(0.2, 0.25, 0.3, "gallop", lead=0.3), 3, 0.002)
    assert [round(s.offsets[3], 6) for s in steps] == pytest.approx([0.85, 0.95, 0.05])


def test_only_the_gallop_takes_a_lead():
    with pytest.raises(ConfigError, match="gait.lead 0.1 is the gallop's and the walk's; a trot needs lead 0"):
        validate(Gait, dict(duty_factor=0.4, phase_shift=0.5, stride_duration=0.3, pattern="trot", lead=0.1))
    # a gallop without a lead would be a bound run under the gallop's name
    with pytest.raises(
        ConfigError, match="gait.lead 0 makes the gallop a bound; a gallop needs a lead in \\(0, 0.3\\]"
    ):
        validate(Gait, dict(duty_factor=0.2, phase_shift=0.5, stride_duration=0.3, pattern="gallop"))
    with pytest.raises(ConfigError, match="gait.lead 0.4 is outside the gallop's \\(0, 0.3\\]"):
        validate(Gait, dict(duty_factor=0.2, phase_shift=0.5, stride_duration=0.3, pattern="gallop", lead=0.4))
    with pytest.raises(ConfigError, match="lead must be in \\[0, 0.5\\)"):
        validate(Gait, dict(duty_factor=0.7, phase_shift=0.5, stride_duration=0.5, pattern="walk", lead=0.5))


def test_the_walk_lands_its_feet_one_at_a_time_in_the_lateral_sequence():
    walk = Gait(0.6, 0.5, 0.4, "walk", lead=0.25)
    gait = walk.periodic(0.002)
    # FR, then RL a quarter stride later, FL at half, RR at three quarters: each hind foot lands before
    # the fore foot on its own side (FL after RL, FR after RR)
    assert gait.offsets == pytest.approx((0.0, 0.5, 0.75, 0.25))
    t, contact = sampled(gait)
    np.testing.assert_allclose(contact.mean(axis=0), 0.6, atol=1e-3)
    feet_down = contact.sum(axis=1)
    # four beats: never airborne, never on one foot; three feet down 4 (gamma - 0.5) of the stride
    assert feet_down.min() == 2 and feet_down.max() == 3
    assert (feet_down == 3).mean() == pytest.approx(4 * (0.6 - 0.5), abs=2e-3)
    assert gait.flight_phases() == []


def test_a_walk_needs_three_feet_down_and_a_lead():
    with pytest.raises(ConfigError, match="duty_factor 0.5 is no walk's"):
        validate(Gait, dict(duty_factor=0.5, phase_shift=0.5, stride_duration=0.5, pattern="walk", lead=0.25))
    with pytest.raises(ConfigError, match="gait.lead 0 makes the walk a trot; a walk needs a lead in \\(0, 0.49\\]"):
        validate(Gait, dict(duty_factor=0.7, phase_shift=0.5, stride_duration=0.5, pattern="walk"))
