"""The study's controller (conf/controller/reference.yaml) executes the commanded gait: a short bound at
the default gait, a long-stride bound, a bound without flights and a trot, each judged faithful by the
faithful-run test (the A1's torque and speed limits included), from physics-step contacts.  The bounds
run on the study's plant (the A1's actuator); the trot and the mechanisms at 2.5 m/s are the controller's
on the plant they were established on, ideal torque sources (``IDEAL``): on the A1's actuator the same
runs are not faithful (reports/faithful.md has the map on both plants)."""

from __future__ import annotations

import dataclasses

import pytest

from controller.bounding import ControllerParams
from controller.gait import Gait
from controller.protocol import ProtocolSettings
from pipeline.analysis.faithful import FaithfulCriteria, judge
from pipeline.sim.simulate import simulate
from pipeline.study.config import study_from_config
from pipeline.study.params import composed

#: the impulse law (``ControllerParams``' defaults): the cheapest closed loop, for tests of the machinery
IMPULSE = ControllerParams()

IDEAL = ["actuator=ideal"]


def run(gait: Gait, speed: float = 0.5, record: int = 12, overrides: list[str] | None = None):
    study = study_from_config(composed(overrides))
    assert study.controller.stance_law == "mpc"
    protocol = dataclasses.replace(study.protocol, settle_strides=6, record_strides=record)
    spec = study.run_spec(speed=speed, gait=gait, protocol=protocol)
    result = simulate(spec)
    verdict = judge(
        result.meta["status"],
        result.strides,
        gait.periodic(),
        speed,
        result.meta.get("mean_speed"),
        FaithfulCriteria(),
        record,
    )
    return result, verdict


@pytest.mark.parametrize(
    "gait, flights",
    [
        (Gait(0.22, 0.5, 0.22), 2),  # the paper's default: two flights
        (Gait(0.22, 0.5, 0.34), 2),  # a long stride: the paper's longest feasible T
        (Gait(0.60, 0.5, 0.22), 0),  # gamma > 0.5: no flight
    ],
    ids=["default", "long stride", "no flight"],
)
def test_the_reference_controller_bounds_as_commanded(gait, flights):
    result, verdict = run(gait)
    assert result.meta["status"] == "ok", result.meta["reason"]
    assert verdict["status"] == "faithful", verdict["checks"]
    assert (result.strides["flight_phases"] == flights).mean() >= 0.95
    # the limits, at every physics step of the recorded strides
    assert result.strides["torque_demand_max"].max() <= 33.5
    assert result.strides["joint_speed_max"].max() <= 21.0


def test_the_reference_controller_trots():
    result, verdict = run(Gait(0.4, 0.5, 0.3, "trot"), speed=1.0, overrides=IDEAL)
    assert verdict["status"] == "faithful", verdict["checks"]


def test_the_reference_controller_gallops():
    result, verdict = run(Gait(0.22, 0.5, 0.22, "gallop", lead=0.08), speed=1.5)
    assert verdict["status"] == "faithful", verdict["checks"]
    # each foot lands on its own: the left ones lead by 0.08 T within the faithful test's phase tolerance
    assert abs(verdict["measured_offset_FL"] - 0.08) <= 0.02 and abs(verdict["measured_offset_RL"] - 0.58) <= 0.02
    # every plan of the single-foot stances solved (tests/test_mpc.py: no all-zero constraint rows)
    assert result.meta["mpc_failures"] == 0 and result.meta["mpc_solves"] > 0


@pytest.mark.integration
@pytest.mark.parametrize("speed", [0.25, 0.5, 0.75])
def test_the_reference_controller_walks(speed):
    """The lateral-sequence walk (gamma 0.6, lead 0.25, T 0.4 s) on the study's plant: 30 recorded strides
    faithful, the feet landing one at a time in the order FR, RL, FL, RR, and, from the physics-step
    contacts, three feet down part of every stride and never fewer than two."""
    import numpy as np

    from pipeline.analysis.gait import debounce, step_contacts
    from pipeline.sim.simulate import PHASES

    result, verdict = run(Gait(0.6, 0.5, 0.4, "walk", lead=0.25), speed=speed, record=30)
    assert verdict["status"] == "faithful", verdict["checks"]
    assert len(result.strides) >= 30
    for leg, offset in (("RL", 0.25), ("FL", 0.5), ("RR", 0.75)):
        assert abs(verdict[f"measured_offset_{leg}"] - offset) <= 0.02
    log = result.log[result.log["phase"] == PHASES.index("record")]
    sim = study_from_config(composed(None)).sim
    _, contact = step_contacts(log, sim.steps_per_tick, sim.timestep)
    down = debounce(contact, round(0.010 / sim.timestep)).sum(axis=1)  # the faithful test's chatter gap
    assert down.min() >= 2 and 0.2 <= (down >= 3).mean() <= 0.6, np.bincount(down)


def test_another_gait_needs_the_reference_controller():
    from pipeline.sim.simulate import RunSpec

    with pytest.raises(ValueError, match="gait.pattern 'trot' needs controller.stance_law 'mpc'"):
        RunSpec(gait=Gait(0.4, 0.5, 0.3, "trot"), protocol=ProtocolSettings(), controller=IMPULSE)


def test_the_hip_integral_holds_a_long_strides_posture_at_speed():
    """At 2.5 m/s and T 0.30 s the MPC's model predicts the rear hip higher than it lands, so without the
    hip-height integral (``mpc.hip_integral_gain`` 0) the stance hip sags below eq. 2; with the study's
    integral the same run is faithful, its hip closer to eq. 2 than without."""
    gait = Gait(0.22, 0.5, 0.30)
    _, held = run(gait, speed=2.5, overrides=IDEAL)
    _, sagged = run(gait, speed=2.5, overrides=[*IDEAL, "controller.mpc.hip_integral_gain=0"])
    assert held["status"] == "faithful", held["checks"]
    assert held["measured_hip_height_rms"] < 0.6 * sagged["measured_hip_height_rms"]
    # the integral lifts the sagging hip: its mean error against eq. 2 (here -0.44 cm without it) moves up,
    # to a quarter of that or less
    assert sagged["measured_hip_height_mean"] < 0.0
    assert abs(held["measured_hip_height_mean"]) < 0.25 * abs(sagged["measured_hip_height_mean"])


def test_a_force_per_foot_keeps_the_long_stride_at_speed():
    """At 2.5 m/s and T 0.34 s (the paper's longest feasible stride there) the trunk's roll grew until it
    tilted over while the MPC planned one force per pair (``mpc.groups`` pairs: it cannot roll the trunk);
    with a force per foot, the study's setting, the same run is faithful within the A1's limits.  Both with
    the hip integral within 3 cm, where this was measured (with 6 cm the pairs' run fails too, a thigh on
    the ground first)."""
    gait = Gait(0.22, 0.5, 0.34)
    setting = [*IDEAL, "controller.mpc.hip_integral_limit=0.03"]
    result, feet = run(gait, speed=2.5, overrides=setting)
    assert feet["status"] == "faithful", feet["checks"]
    assert result.strides["joint_speed_max"].max() <= 21.0
    result, pairs = run(gait, speed=2.5, overrides=[*setting, "controller.mpc.groups=pairs"])
    assert pairs["status"] != "faithful"
    assert result.meta["status"] == "failed" and "tilt" in result.meta["reason"], result.meta["reason"]


def test_the_swing_compensates_the_actuator_at_speed():
    """On the A1's actuator at 2.5 m/s the default bound is faithful with the swing's actuator
    feed-forward (its reflected rotor inertia and friction); with the swing's feedback alone the legs lag
    and the robot does not reach the speed."""
    gait = Gait(0.22, 0.5, 0.22)
    result, compensated = run(gait, speed=2.5)
    assert compensated["status"] == "faithful", compensated["checks"]
    result, bare = run(gait, speed=2.5, overrides=["controller.swing.actuator_feedforward=false"])
    assert result.meta["status"] == "failed" and "speed not held" in result.meta["reason"], result.meta["reason"]
