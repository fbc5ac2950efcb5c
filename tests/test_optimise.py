"""The optimiser (pipeline/optimise/search.py) on a cheap constructed objective with an infeasible region:
it finds the constrained minimum, starts from the given point, and a study resumed from its journal file
keeps its trials (a killed optimisation continues)."""

from __future__ import annotations

import optuna

from pipeline.optimise.search import Dimension, best_feasible, minimise, open_study, violation

SPACE = (Dimension("x", 0.0, 1.0, 0.005), Dimension("y", 0.0, 1.0, 0.005))


def evaluate(points):
    # the unconstrained minimum (0.2, 0.6) lies in the infeasible region x < 0.3: the constrained one is
    # (0.3, 0.6), f = 0.01
    out = []
    for p in points:
        f = (p["x"] - 0.2) ** 2 + (p["y"] - 0.6) ** 2
        out.append((f, 0.3 - p["x"]))
    return out


def test_the_constrained_minimum_is_found(tmp_path):
    study = open_study(tmp_path / "s.journal", "toy", seed=1)
    minimise(study, SPACE, evaluate, trials=80, batch=2, starts=[{"x": 0.9, "y": 0.1}])
    assert study.trials[0].params == {"x": 0.9, "y": 0.1}  # started at the given point
    ((params, value),) = best_feasible(study)
    assert params["x"] >= 0.3 - 1e-9 and value < 0.01 + 0.004
    infeasible = [t for t in study.trials if violation(t) > 0]
    # cheaper points were seen in the infeasible region, and not taken
    assert any(t.value < value for t in infeasible)
    assert best_feasible(study, k=3)[0][1] == value


def test_a_resumed_study_keeps_its_trials(tmp_path):
    path = tmp_path / "s.journal"
    first = open_study(path, "toy", seed=2)
    minimise(first, SPACE, evaluate, trials=10, batch=2)
    before = [(t.number, t.params, t.value) for t in first.trials]
    # a new process opens the same journal and goes on to 16 trials
    again = open_study(path, "toy", seed=2)
    assert [(t.number, t.params, t.value) for t in again.trials] == before
    minimise(again, SPACE, evaluate, trials=16, batch=2)
    done = again.get_trials(states=(optuna.trial.TrialState.COMPLETE,))
    assert len(done) == 16 and [(t.number, t.params, t.value) for t in done[:10]] == before


def test_a_finished_study_read_back_leaves_its_journal_as_it_was(tmp_path):
    # a map or check read back opens every study again: the journal (a DVC output) must not change
    path = tmp_path / "s.journal"
    minimise(open_study(path, "toy", seed=2), SPACE, evaluate, trials=6, batch=2)
    written = path.read_bytes()
    again = minimise(open_study(path, "toy", seed=2), SPACE, evaluate, trials=6, batch=2)
    assert path.read_bytes() == written and len(again.trials) == 6


def test_a_resumed_study_does_not_repeat_its_random_start(tmp_path):
    # within the sampler's random start-up trials a resumed study must draw new points, not the first ones again
    path = tmp_path / "s.journal"
    minimise(open_study(path, "toy", seed=3), SPACE, evaluate, trials=4, batch=2)
    again = minimise(open_study(path, "toy", seed=3), SPACE, evaluate, trials=8, batch=2)
    first, then = [t.params for t in again.trials[:4]], [t.params for t in again.trials[4:]]
    assert len(then) == 4 and not any(p in first for p in then)


def test_a_point_asked_twice_in_a_batch_gets_a_result_each(monkeypatch, tmp_path):
    # run_many runs a spec once however often it is given; the objective must still answer every point
    import pandas as pd

    import pipeline.study.sweep as sweep
    from pipeline.optimise.gaits import run_points
    from pipeline.study.config import StudyConfig
    from pipeline.study.runs import run_name

    def run_many(specs, *args, **kwargs):
        return list(dict.fromkeys(run_name(s) for s in specs))

    def aggregate(out, names, criteria):
        return pd.DataFrame({"run": names, "status": "faithful", "median_cot": range(len(names))}), pd.DataFrame()

    monkeypatch.setattr(sweep, "run_many", run_many)
    monkeypatch.setattr(sweep, "aggregate", aggregate)
    a, b = {"duty_factor": 0.3, "stride_ticks": 110}, {"duty_factor": 0.4, "stride_ticks": 110}
    runs, _ = run_points(StudyConfig(), 1.0, "bound", [a, b, a], tmp_path, workers=1)
    assert list(runs["median_cot"]) == [0, 1, 0]


def test_points_that_all_failed_have_a_cot_of_nan(monkeypatch, tmp_path):
    # a failed run has no strides, so the sweep's table of failed runs alone has no COT column; every caller
    # of run_points (the objective, the slices, the runs past the box's edges) reads one
    import pandas as pd

    import pipeline.study.sweep as sweep
    from pipeline.optimise.gaits import run_points
    from pipeline.study.config import StudyConfig
    from pipeline.study.runs import run_name

    monkeypatch.setattr(sweep, "run_many", lambda specs, *a, **k: [run_name(s) for s in specs])
    monkeypatch.setattr(
        sweep, "aggregate", lambda out, names, c: (pd.DataFrame({"run": names, "status": "failed"}), pd.DataFrame())
    )
    runs, _ = run_points(StudyConfig(), 1.0, "bound", [{"duty_factor": 0.3, "stride_ticks": 110}], tmp_path, 1)
    assert list(runs["status"]) == ["failed"] and runs["median_cot"].isna().all()


def test_a_study_of_another_configuration_is_not_resumed_from_the_journal(monkeypatch):
    """The journal's study name carries a hash of what decides the trials' values: another controller
    setting, faithful-run criterion or version of the run code gives another study, the same gives the same."""
    import dataclasses

    import pipeline
    from pipeline.optimise.gaits import study_name
    from pipeline.study.config import study_from_config
    from pipeline.study.params import composed

    study = study_from_config(composed())
    name = study_name("bound", study, 1.5, 0)
    assert name.startswith("bound_v1.5_seed0_") and study_name("bound", study, 1.5, 0) == name
    other = dataclasses.replace(study, controller=dataclasses.replace(study.controller, mass=13.4))
    assert study_name("bound", other, 1.5, 0) != name
    stricter = dataclasses.replace(study, faithful=dataclasses.replace(study.faithful, speed_tolerance=0.01))
    assert study_name("bound", stricter, 1.5, 0) != name
    assert study_name("bound", study, 2.5, 0) != name
    # another search space: a study of the old one is not resumed
    from pipeline.optimise.gaits import search_space
    from pipeline.optimise.search import Dimension

    space = search_space(study.gait_map, "bound")
    assert study_name("bound", study, 1.5, 0, space) == study_name("bound", study, 1.5, 0, space) != name
    wider = (*space[:2], Dimension("stride_ticks", 70, 240, 1, integer=True))
    assert study_name("bound", study, 1.5, 0, wider) != study_name("bound", study, 1.5, 0, space)
    # other starts steer the sampler to other points: another study
    start = {"duty_factor": 0.22, "phase_shift": 0.5, "stride_ticks": 110}
    started = study_name("bound", study, 1.5, 0, space, [start])
    assert started == study_name("bound", study, 1.5, 0, space, [dict(start)])
    assert started != study_name("bound", study, 1.5, 0, space)
    assert study_name("bound", study, 1.5, 0, space, [start, start | {"phase_shift": 0.36}]) != started
    monkeypatch.setattr(pipeline, "_CODE_DIGEST", "another version of the run code")
    assert study_name("bound", study, 1.5, 0) != name


def test_the_trials_go_where_the_sweeps_runs_go(monkeypatch, tmp_path):
    # sweep.launcher decides where an optimiser's runs go (SLURM job arrays, or this machine's processes)
    import dataclasses

    import pandas as pd

    import pipeline.study.sweep as sweep
    from pipeline.optimise.gaits import run_points
    from pipeline.study.config import StudyConfig
    from pipeline.study.runs import run_name

    seen = []

    def run_many(specs, *args, **kwargs):
        seen.append((kwargs["launcher"], kwargs["workers"]))
        return list(dict.fromkeys(run_name(s) for s in specs))

    monkeypatch.setattr(sweep, "run_many", run_many)
    monkeypatch.setattr(sweep, "aggregate", lambda out, names, c: (pd.DataFrame({"run": names}), pd.DataFrame()))
    study = StudyConfig()
    on_slurm = dataclasses.replace(study, sweep=dataclasses.replace(study.sweep, launcher="slurm"))
    point = [{"duty_factor": 0.3, "stride_ticks": 110}]
    run_points(study, 1.0, "bound", point, tmp_path, workers=2)
    run_points(on_slurm, 1.0, "bound", point, tmp_path, workers=16)
    assert seen == [("local", 2), ("slurm", 16)]


def test_the_optimiser_command_refuses_slurm_where_there_is_none(capsys, monkeypatch):
    import pytest

    import pipeline.study.sweep
    from pipeline.optimise.gaits import main

    monkeypatch.setattr(pipeline.study.sweep, "slurm_available", lambda: False)  # as on a machine without it
    with pytest.raises(SystemExit) as stop:
        main(["--speed", "1.8", "sweep.launcher=slurm"])
    assert stop.value.code == 2 and "sweep.launcher=slurm needs a SLURM cluster" in capsys.readouterr().err
