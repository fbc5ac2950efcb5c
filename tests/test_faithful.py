"""The faithful-run test against constructed physics-step contact sequences: a clean bound, chatter at
lift-off (not a lift-off), a foot landing twice, a foot dragging through a flight, the gamma = 0.5
boundary, the limits; the measured gait against the schedule it was built from."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from controller.gait import Gait
from pipeline.analysis.faithful import FaithfulCriteria, circular_mean, flight_counts, judge
from pipeline.analysis.gait import measure_gait

DT = 0.0005  # physics step, s
STRIDES = 34


def scheduled(gait: Gait, strides: int = STRIDES, shift: float = 0.0):
    """Physics-step times and contacts (n, 4) of ``gait`` exactly as scheduled, from ``shift`` s."""
    periodic = gait.periodic()
    t = shift + np.arange(int(round(strides * gait.stride_duration / DT))) * DT
    contact = np.array([[periodic.leg_state(leg, x)[0] for leg in range(4)] for x in t])
    return t, contact


def verdict(gait: Gait, t, contact, speed: float = 0.5, measured_speed: float = 0.5, **checks):
    strides = measure_gait(t, contact)
    strides = strides.iloc[1:-1].reset_index(drop=True)  # whole strides only
    n = len(strides)
    extra = {
        "hip_height_rms": 0.005,
        "hip_height_mean": 0.0,
        "hip_height_samples": 10,
        "torque_demand_max": 30.0,
        "joint_speed_max": 15.0,
    } | checks
    strides = pd.concat([strides, pd.DataFrame({k: [v] * n for k, v in extra.items()})], axis=1)
    return judge("ok", strides, gait.periodic(), speed, measured_speed, FaithfulCriteria(), 30), strides


def test_the_bound_as_scheduled_is_faithful_and_measures_its_own_parameters():
    gait = Gait(0.22, 0.5, 0.22)
    v, strides = verdict(gait, *scheduled(gait))
    assert v["status"] == "faithful", v["checks"]
    assert v["measured_duty_factor"] == pytest.approx(0.22, abs=DT / 0.22 * 2)
    assert v["measured_stride_duration"] == pytest.approx(0.22, abs=1e-9)
    assert v["measured_offset_RR"] == pytest.approx(0.5, abs=0.005)
    assert (strides["flight_phases"] == 2).all()


def test_chatter_at_lift_off_is_not_a_lift_off():
    """The stiff contact flips 0 <-> 1 between physics steps for the last 2 ms of a stance: one stance,
    not several, and the flights stay two per stride."""
    gait = Gait(0.22, 0.5, 0.22)
    t, contact = scheduled(gait)
    contact = contact.copy()
    ends = np.where(contact[:-1, 0] & ~contact[1:, 0])[0]
    for end in ends:
        for k in range(end - 4, end + 4, 2):  # off every other step before lift-off, on after it
            contact[k, 0] = not contact[k, 0]
    v, strides = verdict(gait, t, contact)
    assert v["status"] == "faithful", v["checks"]
    assert (strides["front_touchdowns"] == 1).all() and (strides["flight_phases"] == 2).all()


def test_a_front_foot_landing_twice_is_caught():
    """Both front feet bounce off 20 ms after touchdown for 15 ms (longer than the 10 ms chatter gap)
    and land again: the pair lands twice per stride, the measured gait is not the commanded one."""
    gait = Gait(0.22, 0.5, 0.22)
    t, contact = scheduled(gait)
    contact = contact.copy()
    starts = np.where(~contact[:-1, 0] & contact[1:, 0])[0] + 1
    for s in starts:
        contact[s + 40 : s + 70, 0:2] = False
    v, _ = verdict(gait, t, contact)
    assert v["status"] == "unfaithful"
    assert "stride" in v["checks"] or "flight" in v["checks"]


def test_a_foot_dragging_through_a_flight_is_missing_flights():
    gait = Gait(0.22, 0.5, 0.22)
    t, contact = scheduled(gait)
    contact = contact.copy()
    ends = np.where(contact[:-1, 2] & ~contact[1:, 2])[0]
    for e in ends:  # RR stays down 65 ms longer: through the flight after the rear stance
        contact[e : e + 130, 2] = True
    v, strides = verdict(gait, t, contact)
    assert v["status"] == "unfaithful" and "flight phase(s)" in v["checks"]
    assert (strides["flight_phases"] < 2).mean() > 0.9


def test_the_gamma_half_boundary_accepts_flights_of_no_length():
    """At gamma = phi = 0.5 the bound's flights have zero length: a measured stride with two flights of
    a millisecond each is as commanded; at gamma 0.22 a stride without flights is not."""
    assert flight_counts(Gait(0.5, 0.5, 0.22).periodic(), 0.01) == (0, 2)
    assert flight_counts(Gait(0.22, 0.5, 0.22).periodic(), 0.01) == (2, 2)
    assert flight_counts(Gait(0.6, 0.5, 0.22).periodic(), 0.01) == (0, 0)
    gait = Gait(0.5, 0.5, 0.22)
    t, contact = scheduled(Gait(0.49, 0.5, 0.22))  # 2.2 ms flights
    v, strides = verdict(gait, t, contact)
    assert (strides["flight_phases"] == 2).all()
    assert "flight" not in v["checks"], v["checks"]


def test_the_limits_and_the_speed_are_checked():
    gait = Gait(0.22, 0.5, 0.22)
    t, contact = scheduled(gait)
    v, _ = verdict(gait, t, contact, torque_demand_max=34.0)
    assert v["status"] == "unfaithful" and "limit-bound: torque asked 34.0" in v["checks"]
    v, _ = verdict(gait, t, contact, joint_speed_max=21.5)
    assert "joint speed 21.5" in v["checks"]
    v, _ = verdict(gait, t, contact, measured_speed=0.47)
    assert "speed 0.470 m/s for 0.5" in v["checks"]
    v, _ = verdict(gait, t, contact, hip_height_rms=0.02)
    assert "stance hip 2.0 cm RMS" in v["checks"]


def test_a_phase_off_by_more_than_the_tolerance_is_caught():
    gait = Gait(0.22, 0.5, 0.22)
    t, contact = scheduled(Gait(0.22, 0.46, 0.22))  # the rear pair lands 0.04 T late
    v, _ = verdict(gait, t, contact)
    assert v["status"] == "unfaithful" and "phase of R" in v["checks"] and "off by +0.04" in v["checks"]


def test_a_trot_is_measured_from_fr():
    gait = Gait(0.5, 0.5, 0.3, "trot")
    t, contact = scheduled(gait)
    strides = measure_gait(t, contact, reference="FR").iloc[1:-1]
    assert strides["stride_duration"].to_numpy() == pytest.approx(0.3, abs=1e-9)
    assert circular_mean(strides["offset_FL"].to_numpy()) == pytest.approx(0.5, abs=0.005)
    assert circular_mean(strides["offset_RL"].to_numpy()) == pytest.approx(0.0, abs=0.005)


def test_circular_mean_of_offsets_either_side_of_the_reference():
    assert circular_mean(np.array([0.99, 0.01])) == pytest.approx(0.0, abs=1e-12) or circular_mean(
        np.array([0.99, 0.01])
    ) == pytest.approx(1.0, abs=1e-12)
    assert circular_mean(np.array([0.4, 0.6, np.nan])) == pytest.approx(0.5)
    assert np.isnan(circular_mean(np.array([np.nan])))


def test_the_misses_inside_the_paper_ranges_say_why():
    """reports/faithful.md's list of the points inside the paper's ranges that are not faithful: the
    point, its status and reason; points outside the ranges and faithful points left out."""
    import pandas as pd

    from pipeline.report.faithful_map import missed_inside

    defaults = {"duty_factor": 0.22, "phase_shift": 0.5, "stride_duration": 0.22}
    rows = [  # (speed, T, status, reason); T 0.44 s lies outside the paper's 0.14-0.34 s
        (2.5, 0.22, "faithful", ""),
        (2.5, 0.30, "failed", "tilt beyond 60 deg at t = 9.800 s (settle)"),
        (2.5, 0.44, "failed", "speed not held at t = 8 s"),
        (0.5, 0.22, "faithful", ""),
    ]
    runs = pd.DataFrame(
        [
            {"speed": v, "duty_factor": 0.22, "phase_shift": 0.5, "stride_duration": t, "status": st, "reason": why}
            for v, t, st, why in rows
        ]
    )
    lines = missed_inside(runs, defaults)
    assert lines[0] == "- 0.5 m/s: none"
    assert lines[1] == "- 2.5 m/s: 1: T (s) 0.3 failed (tilt beyond 60 deg)"
