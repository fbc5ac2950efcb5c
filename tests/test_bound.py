"""Closed loop: the robot really bounds, and the gait measured from MuJoCo's contact forces is the
commanded one.  The default run is short; the full-length checks at the three speeds are the integration tier."""

from __future__ import annotations

import numpy as np
import pytest

from controller.bounding import ControllerParams
from controller.gait import Gait
from controller.protocol import PHASES, ProtocolSettings
from pipeline.sim.simulate import RunSpec, simulate
from pipeline.study.config import study_from_config
from pipeline.study.params import composed
from robot.actuator import ActuatorSettings

#: the impulse law (``ControllerParams``' defaults): the cheapest closed loop, for tests of the machinery
IMPULSE = ControllerParams()


def check_bound(result, spec, min_strides):
    m, s = result.meta, result.strides
    assert m["status"] == "ok", m["reason"]
    assert len(s) >= min_strides
    assert abs(m["mean_speed"] - spec.speed) <= 0.1 * spec.speed
    g = spec.gait
    assert abs(s["duty_factor"].mean() - g.duty_factor) <= 0.03
    assert abs(s["phase_shift"].mean() - g.phase_shift) <= 0.03
    assert abs(s["stride_duration"].mean() - g.stride_duration) <= 0.02 * g.stride_duration
    assert (s["flight_phases"] >= 2).all(), "a recorded stride lacks one of the two flight phases"
    assert m["qp_failures"] == 0


IDEAL = ActuatorSettings(rotor_inertia=0.0, coulomb_friction=0.0, viscous_damping=0.0, voltage_limit=False)


def study_spec(**changes) -> RunSpec:
    """The study's run (the reference controller on the A1's actuator, conf/) with ``changes``."""
    return study_from_config(composed()).run_spec(**changes)


@pytest.mark.parametrize(
    "make",
    [
        # the code's default law (impulse) on the plant it was written for, ideal torque sources
        lambda protocol: RunSpec(speed=0.5, actuator=IDEAL, protocol=protocol, controller=IMPULSE),
        # the study's controller on the A1's actuator
        lambda protocol: study_spec(speed=0.5, protocol=protocol),
    ],
    ids=["impulse law, ideal torques", "reference controller, A1 actuator"],
)
def test_short_bound_at_half_a_metre_per_second(make):
    spec = make(ProtocolSettings(hold_time=0.5, settle_strides=4, record_strides=8))
    result = simulate(spec)
    check_bound(result, spec, 8)
    log = result.log[result.log["phase"] >= PHASES.index("settle")]
    assert np.degrees(np.abs(log["pitch"])).max() < 30  # upright
    assert log["z"].min() > 0.2


def test_deterministic():
    spec = RunSpec(
        speed=0.5, protocol=ProtocolSettings(hold_time=0.2, settle_strides=1, record_strides=2), controller=IMPULSE
    )
    a, b = simulate(spec), simulate(spec)
    np.testing.assert_array_equal(a.log.to_numpy(), b.log.to_numpy())


def test_failing_simulation_is_a_result():
    # gamma = 0.14 at 0.5 m/s is outside the feasible range (the thighs hit the ground while settling)
    spec = RunSpec(
        speed=0.5,
        gait=Gait(duty_factor=0.14),
        protocol=ProtocolSettings(hold_time=0.5, settle_strides=10, record_strides=2),
        controller=IMPULSE,
    )
    result = simulate(spec)
    assert result.meta["status"] == "failed"
    assert result.meta["reason"]


@pytest.mark.integration
@pytest.mark.parametrize("speed", [0.5, 1.5, 2.5])
def test_thirty_strides_at_the_paper_speeds(speed):
    """The study's run at each of the paper's speeds: the reference controller on the A1's actuator."""
    spec = study_spec(speed=speed)
    check_bound(simulate(spec), spec, 30)
