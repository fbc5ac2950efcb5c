"""The replicate design (``pipeline.study.replicates``): replicate 0 is the configuration itself, the others
perturb the start phase, the MPC's replanning phase, the mass and a push in a design in which no
perturbation is confounded with another; the intervals against independent formulas (scipy)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy import stats

from pipeline.study.config import study_from_config
from pipeline.study.params import composed
from pipeline.study.replicates import ReplicateDesign, interval, prediction, replicate_runs


@pytest.fixture(scope="module")
def spec():
    return study_from_config(composed([])).run_spec(speed=1.5)


def test_replicate_zero_is_the_configuration_itself(spec):
    runs = replicate_runs(spec, ReplicateDesign())
    assert runs[0] is spec and len(runs) == 5
    perturbations = {
        (r.protocol.start_phase, r.sim.mass_scale, r.protocol.push, r.controller.mpc.solve_offset) for r in runs
    }
    assert len(perturbations) == 5


def test_the_perturbations_are_balanced_and_not_confounded(spec):
    design = ReplicateDesign(count=5, phase_step=0.02, mass_step=0.02, push=2.0)
    runs = replicate_runs(spec, design)[1:]
    phase = np.sign([r.protocol.start_phase - spec.protocol.start_phase for r in runs])
    mass = np.sign([r.sim.mass_scale - 1.0 for r in runs])
    push = np.sign([r.protocol.push[1] for r in runs])
    for x in (phase, mass, push):
        assert x.sum() == 0 and set(x) == {-1.0, 1.0}  # each perturbation as often up as down
    # the three sign columns are orthogonal: no perturbation's effect can pass for another's
    assert phase @ mass == 0 and phase @ push == 0 and mass @ push == 0
    assert [r.sim.mass_scale for r in runs] == pytest.approx([1.02, 0.98, 0.98, 1.02])
    assert [abs(r.protocol.push[1]) for r in runs] == [2.0] * 4 and all(r.protocol.push[0] == 0 for r in runs)
    # the replanning phase spread over the MPC's period (6 ticks), every replicate its own
    assert [r.controller.mpc.solve_offset for r in runs] == [1, 2, 3, 4]
    # the start phases as before: base +- one step, +- two steps
    assert [r.protocol.start_phase for r in runs] == pytest.approx([0.63, 0.59, 0.65, 0.57])


def test_perturbations_off_leave_only_the_start_phase(spec):
    design = ReplicateDesign(count=3, solve_offsets=False, mass_step=0.0, push=0.0)
    runs = replicate_runs(spec, design)
    for r in runs[1:]:
        assert r.sim == spec.sim and r.controller == spec.controller
        assert r.protocol == dataclasses.replace(spec.protocol, start_phase=r.protocol.start_phase)


def test_the_intervals_are_students():
    x = np.array([1.02, 0.98, 1.05, 1.01, 0.99])
    n, m, s = len(x), x.mean(), x.std(ddof=1)
    q = stats.t.ppf(0.975, n - 1)
    mean, low, high = interval(x)
    assert (mean, low, high) == pytest.approx((m, m - q * s / np.sqrt(n), m + q * s / np.sqrt(n)), rel=1e-4)
    assert prediction(x) == pytest.approx((m - q * s * np.sqrt(1 + 1 / n), m + q * s * np.sqrt(1 + 1 / n)), rel=1e-4)
    assert all(np.isnan(prediction(np.array([1.0]))))
