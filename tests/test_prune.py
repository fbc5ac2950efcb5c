"""Pruning a search's runs (pipeline/optimise/prune.py, the watch of pipeline/sim/simulate.py): the median's
floor against every completion, a watched run identical to the unwatched one, the strides a watch sees
identical to the finished run's, a stopped run's floor below the finished run's own median, the exact
infeasibility checks against the faithful test, stopped runs in their own folders, and pruned trials in
the optimiser."""

from __future__ import annotations

import dataclasses
import itertools
import json

import numpy as np
import optuna
import pandas as pd
import pytest

from controller.protocol import ProtocolSettings
from pipeline.analysis.energetics import EnergySettings
from pipeline.analysis.faithful import FaithfulCriteria
from pipeline.optimise.prune import COSTLY, UNFAITHFUL, PruneRule, median_floor, running_medians
from pipeline.optimise.search import Dimension, Outcome, best_feasible, minimise, open_study
from pipeline.sim.simulate import RunResult, simulate
from pipeline.study.config import study_from_config
from pipeline.study.params import composed
from pipeline.study.runs import energy_of, read_meta, run_name
from pipeline.study.sweep import aggregate, run_many, stopped_name

# -- the median's floor --------------------------------------------------------------------------------


def test_the_floor_is_the_least_median_of_every_completion():
    rng = np.random.default_rng(3)
    for _ in range(200):
        values = rng.uniform(0.5, 2.0, rng.integers(1, 9))
        more = int(rng.integers(0, 6))
        floor = median_floor(values, more)
        medians = []
        # every completion by up to ``more`` values, each below, among or above the values seen
        candidates = (0.0, float(np.median(values)), 3.0)
        for k in range(more + 1):
            for added in itertools.product(candidates, repeat=k):
                medians.append(float(np.median(np.concatenate([values, added]))))
        if more >= len(values):
            assert floor == -np.inf  # the newcomers could be the median themselves
        else:
            assert floor <= min(medians) + 1e-12
            assert floor == pytest.approx(min(medians))  # reached: all of them below


def test_the_floor_of_values_alone_is_their_median():
    assert median_floor([3.0, 1.0, 2.0], 0) == 2.0
    assert median_floor([4.0, 1.0, 2.0, 3.0], 0) == 2.5
    assert median_floor([4.0, 1.0, 2.0, 3.0], 2) == 1.5
    assert median_floor([], 0) == -np.inf
    with pytest.raises(ValueError):
        median_floor([1.0], -1)


def test_running_medians():
    energy = pd.DataFrame({"cot": [1.0, 3.0, 2.0, 9.0, 5.0, 4.0], "valid": [True, True, False, True, True, True]})
    assert running_medians(energy, "cot", 2) == {2: 2.0, 4: 3.0, 6: 4.0}
    assert running_medians(pd.DataFrame(), "cot", 2) == {}


# -- the watch in the simulation -------------------------------------------------------------------------

SHORT = ProtocolSettings(hold_time=0.5, settle_strides=2, record_strides=10)


class Recorder:
    """A watch that stops nothing and keeps what it saw."""

    def __init__(self, every: float) -> None:
        self.every, self.seen = every, []

    def period(self, spec) -> float:
        return self.every

    def __call__(self, spec, so_far: RunResult):
        self.seen.append(so_far)
        return None


@pytest.fixture(scope="module")
def short_run():
    spec = study_from_config(composed()).run_spec(speed=0.5, protocol=SHORT)
    return spec, simulate(spec)


def test_a_watched_run_is_the_unwatched_run_and_its_watch_sees_the_finished_strides(short_run):
    spec, plain = short_run
    watch = Recorder(2 * spec.gait.stride_duration)
    watched = simulate(spec, watch=watch)
    pd.testing.assert_frame_equal(watched.log, plain.log)
    pd.testing.assert_frame_equal(watched.strides, plain.strides)
    clocks = ("wall_time_s", "timing_s")
    assert {k: v for k, v in watched.meta.items() if k not in clocks} == {
        k: v for k, v in plain.meta.items() if k not in clocks
    }
    assert len(watch.seen) >= 4
    energy = energy_of(plain, EnergySettings())
    settings = EnergySettings()
    from pipeline.analysis.energetics import stride_energetics

    for so_far in watch.seen:
        last = float(so_far.log["t"].iloc[-1])
        settled = so_far.strides[so_far.strides["t_end"] <= last - 0.25 * spec.gait.stride_duration]
        n = len(settled)
        assert n >= 1
        # each settled stride is the finished run's, row for row and bit for bit
        pd.testing.assert_frame_equal(settled.reset_index(drop=True), plain.strides.iloc[:n].reset_index(drop=True))
        mine = stride_energetics(
            so_far.log,
            settled.reset_index(drop=True),
            so_far.meta["total_mass_kg"],
            so_far.meta["actuator"]["copper_coefficient"],
            settings,
        )
        pd.testing.assert_frame_equal(mine, energy.iloc[:n].reset_index(drop=True))


def rule(bar, **criteria) -> PruneRule:
    return PruneRule(
        measure="cot_electrical",
        bar=bar,
        record_strides=SHORT.record_strides,
        every=2,
        criteria=FaithfulCriteria(**criteria),
        energy=EnergySettings(),
    )


def test_a_run_that_cannot_come_among_the_best_is_stopped_below_its_own_median(short_run):
    spec, plain = short_run
    energy = energy_of(plain, EnergySettings())
    final = float(energy.loc[energy["valid"].astype(bool), "cot_electrical"].median())
    stopped = simulate(spec, watch=rule(bar=0.5 * final))
    said = stopped.meta["stopped"]
    assert stopped.meta["status"] == "stopped" and said["kind"] == COSTLY
    assert said["reason"] in stopped.meta["reason"]
    # the guarantee: the floor it was stopped on lies above the bar and at or below the finished median
    assert 0.5 * final < said["floor"] <= final + 1e-12
    assert stopped.meta["sim_time_s"] < plain.meta["sim_time_s"] - spec.gait.stride_duration
    # a bar above the finished run's median never stops it
    kept = simulate(spec, watch=rule(bar=final + 1e-9))
    assert kept.meta["status"] == "ok" and "stopped" not in kept.meta


def test_the_infeasibility_checks_agree_with_the_faithful_test(short_run):
    from pipeline.study.sweep import _verdict

    spec, plain = short_run
    demand = float(plain.strides["torque_demand_max"].max())
    tight = {"torque_limit": 0.5 * demand}
    stopped = simulate(spec, watch=rule(bar=None, **tight))
    assert stopped.meta["status"] == "stopped" and stopped.meta["stopped"]["kind"] == UNFAITHFUL
    assert "limit-bound" in stopped.meta["reason"]
    # the finished run is unfaithful for the same reason under the same criteria
    verdict = _verdict(plain.meta, plain.strides, FaithfulCriteria(**tight))
    assert verdict["status"] == "unfaithful" and "limit-bound" in verdict["checks"]
    # under the study's criteria and without a bar, the watch lets the run finish
    assert simulate(spec, watch=rule(bar=None)).meta["status"] == "ok"


def test_flights_missed_in_more_strides_than_allowed_stop_the_run(short_run):
    spec, plain = short_run
    strides = plain.strides.copy()
    so_far = RunResult(plain.log, plain.meta, strides)
    r = rule(bar=None)  # 11 strides at most, 95 %: at most 0.55 of them may miss
    assert r(spec, so_far) is None
    strides.loc[0, "flight_phases"] = 0
    said = r(spec, RunResult(plain.log, plain.meta, strides))
    assert said is not None and said["kind"] == UNFAITHFUL and "flight" in said["reason"]
    loose = dataclasses.replace(r, criteria=FaithfulCriteria(flight_share=0.8))  # 2.2 may miss
    assert loose(spec, RunResult(plain.log, plain.meta, strides)) is None


# -- stopped runs on disk, and pruned trials ---------------------------------------------------------------


def test_a_stopped_run_has_its_own_folder_read_back_by_its_watch_only(tmp_path, short_run):
    spec, plain = short_run
    energy = energy_of(plain, EnergySettings())
    final = float(energy.loc[energy["valid"].astype(bool), "cot_electrical"].median())
    watch = rule(bar=0.5 * final)
    name = run_name(spec)
    (folder,) = run_many([spec], tmp_path, workers=1, quiet=True, watch=watch)
    assert folder == stopped_name(name, watch) and not (tmp_path / name).exists()
    runs, _ = aggregate(tmp_path, [folder])
    assert runs.loc[0, "status"] == "stopped" and runs.loc[0, "stop_kind"] == COSTLY
    written = (tmp_path / folder / "meta.json").stat().st_mtime_ns
    # the same watch reads it back; another (no bar) or none runs the whole run in the run's own folder
    assert run_many([spec], tmp_path, workers=1, quiet=True, watch=watch) == [folder]
    assert (tmp_path / folder / "meta.json").stat().st_mtime_ns == written
    (whole,) = run_many([spec], tmp_path, workers=1, quiet=True)
    assert whole == name and read_meta(tmp_path / name)["status"] == "ok"
    # a run simulated to its end serves the watched sweep too
    assert run_many([spec], tmp_path, workers=1, quiet=True, watch=rule(bar=0.25 * final)) == [name]
    meta = json.loads((tmp_path / name / "meta.json").read_text())
    assert "stopped" not in meta


def test_pruned_trials_count_as_trials_and_never_as_the_best(tmp_path):
    space = (Dimension("x", 0.0, 1.0, 0.01),)

    def evaluate(points):
        out = []
        for p in points:
            if p["x"] > 0.5:  # pruned: what it saw after 3 and 6 steps
                out.append(Outcome(10.0, 0.0, True, ((3, 2.0 + p["x"]), (6, 1.5 + p["x"])), "cannot beat"))
            else:
                out.append(Outcome((p["x"] - 0.3) ** 2, 0.0))
        return out

    study = open_study(tmp_path / "s.journal", "toy", seed=4)
    minimise(study, space, evaluate, trials=12, batch=2, starts=[{"x": 0.9}])
    states = [t.state for t in study.trials]
    assert len(states) == 12 and optuna.trial.TrialState.PRUNED in states
    first = study.trials[0]
    assert first.state == optuna.trial.TrialState.PRUNED
    assert first.intermediate_values == {3: 2.9, 6: 2.4} and first.user_attrs["pruned"] == "cannot beat"
    assert all(p["x"] <= 0.5 for p, _ in best_feasible(study, k=12))
