"""The optimiser, independent of the simulator: minimise an objective over a box with a feasibility
constraint, in batches, with Optuna.

Why Optuna's TPE sampler, driven from a stage (``pipeline.stages.optimise``) rather than the Hydra Optuna
sweeper: the sweeper 1.3 pins optuna < 3 and runs one Hydra job per trial (a process start and a
configuration composition per run), while a batch of trials here is one call of the sweep's worker pool;
TPE takes a constraint (CMA-ES does not), so a failed or unfaithful run is a violation, not a made-up
cost.  The study lives in a journal file (``JournalFileBackend``): a killed optimisation resumes where it
stopped, and several processes may append to one study.

The objective is a batch function ``evaluate([params, ...]) -> [(value, violation), ...]``: ``value`` the
cost (any finite number for an infeasible point), ``violation`` <= 0 when the point is feasible.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import optuna
from optuna.storages import JournalStorage
from optuna.storages.journal import JournalFileBackend

Evaluate = Callable[[list[dict]], list[tuple[float, float]]]


@dataclass(frozen=True)
class Dimension:
    name: str
    low: float
    high: float
    step: float | None = None  # a grid (e.g. whole control ticks), None: continuous
    integer: bool = False


def _suggest(trial: optuna.Trial, d: Dimension):
    if d.integer:
        return trial.suggest_int(d.name, int(d.low), int(d.high), step=int(d.step or 1))
    return trial.suggest_float(d.name, d.low, d.high, step=d.step)


def open_study(path: Path, name: str, seed: int, startup_trials: int = 10) -> optuna.Study:
    """The study ``name`` in the journal file ``path`` (created, or loaded to resume)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    storage = JournalStorage(JournalFileBackend(str(path)))
    optuna.logging.set_verbosity(logging.WARNING)
    # an existing study is loaded, not created with load_if_exists: that appends a creation record to the
    # journal on every opening, so a study read back would change its journal file
    if name in {s.study_name for s in storage.get_all_studies()}:
        study = optuna.load_study(study_name=name, storage=storage)
    else:
        study = optuna.create_study(study_name=name, storage=storage, direction="minimize")
    # the violation is the trial's constraint (Trial.set_constraint): TPE ranks feasible trials first.  A
    # resumed study's sampler is seeded past the trials it holds, or its random start-up points would repeat
    # the first ones; the same journal and seed still give the same points.
    study.sampler = optuna.samplers.TPESampler(seed=seed + len(study.trials), n_startup_trials=startup_trials)
    return study


Progress = Callable[[int, int, float | None], None]  # (trials done, trials wanted, best feasible value)


def minimise(
    study: optuna.Study,
    space: Sequence[Dimension],
    evaluate: Evaluate,
    trials: int,
    batch: int = 2,
    starts: Sequence[dict] = (),
    progress: Progress | None = None,
) -> optuna.Study:
    """Run ``study`` until it holds ``trials`` finished trials: ``batch`` points asked at a time, evaluated
    together, told back; ``starts`` (the paper's default, the best point of a sweep) are the first points of
    a new study."""
    if not study.trials:
        for start in starts:
            study.enqueue_trial(start)
    # trials a killed run left unfinished are asked again
    for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        study.enqueue_trial(t.params)
        study.tell(t.number, state=optuna.trial.TrialState.FAIL)
    while True:
        done = len(study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,)))
        if done >= trials:
            return study
        asked = [study.ask() for _ in range(min(batch, trials - done))]
        points = [{d.name: _suggest(t, d) for d in space} for t in asked]
        for t, (value, violation) in zip(asked, evaluate(points), strict=True):
            t.set_constraint("violation", float(violation))
            study.tell(t, float(value))
        if progress is not None:
            best = best_feasible(study)
            progress(done + len(asked), trials, best[0][1] if best else None)


def best_feasible(study: optuna.Study, k: int = 1) -> list[tuple[dict, float]]:
    """The ``k`` best feasible finished trials as (params, value), best first; [] if there is none."""
    ok = [
        t for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,)) if violation(t) <= 0.0
    ]
    ok.sort(key=lambda t: t.value)
    return [(t.params, t.value) for t in ok[:k]]


def violation(trial: optuna.trial.FrozenTrial) -> float:
    """The trial's constraint violation (<= 0: feasible); a trial without one counts as infeasible."""
    return trial.constraints.get("violation", 1.0)
