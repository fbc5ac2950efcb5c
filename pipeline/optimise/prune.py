"""Pruning a search's trial while it runs: a run stopped as soon as its recorded strides prove that it
cannot be faithful, or that its cost cannot come in among the search's best.

The rule is exact, not a statistical guess: it stops a run only for what the strides already recorded
settle, whatever the strides still to come do.

* **Limit-bound.** A recorded stride that asked more than the faithful test's torque limit, or moved a
  joint faster than its speed limit, makes the run unfaithful (``pipeline.analysis.faithful``).
* **Flights.** A run is faithful only when at least ``flight_share`` of its strides show the commanded
  number of flight phases; once more strides missed it than ``(n + 1)(1 - flight_share)`` (``n`` the
  recorded strides commanded, one more for a stride the measurement may add at the window's edge), no
  run of ``n`` strides can be faithful.
* **Cost.** The trial's value is the median of its valid strides' COT (``pipeline.optimise.gaits``).  With
  ``m`` values seen and at most ``u`` strides to come, the final median is at least the median of the
  ``m`` values with ``u`` more below all of them (``median_floor``).  When that floor lies above ``bar``,
  the ``confirm``-th best value of the search's finished trials, the trial cannot be among the best points
  that the search re-runs with replicates, whatever its remaining strides cost; it is stopped and told to
  Optuna as pruned, with the running median as its intermediate values.

A stride is used once its end lies a quarter stride before the last tick simulated, so that the
measurement of later ticks cannot move it; its row is then what the finished run's would be (a test
checks it).  The first look comes ``every`` strides into the recording, the next ``every`` later.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from pipeline.analysis.energetics import EnergySettings, stride_energetics
from pipeline.analysis.faithful import FaithfulCriteria, flight_counts
from robot.schema import plain

#: ``meta["stopped"]["kind"]`` of a run that cannot be faithful, and of one that cannot be among the best
UNFAITHFUL, COSTLY = "unfaithful", "costly"


def median_floor(values, more: int) -> float:
    """The least the median of ``values`` can become when up to ``more`` values (any, or none) join them:
    the median with ``more`` values below all of them, the lowest of the medians of every completion
    (a median falls as values are added below it).  -inf where it is not bounded (``more`` at least as
    many as the values: the low newcomers could be the median themselves)."""
    x = np.sort(np.asarray(values, dtype=float))
    if more < 0:
        raise ValueError(f"more must be at least 0, got {more}")
    n = len(x) + more
    low, high = (n - 1) // 2 - more, n // 2 - more  # the median's order statistics, among the values
    if low < 0 or not len(x):
        return -math.inf
    return float((x[low] + x[high]) / 2.0)


@dataclass(frozen=True)
class PruneRule:
    """A ``pipeline.sim.simulate.Watch`` for a search's runs (module docstring).  ``bar``: the value a trial
    must be able to beat (None: no cost pruning, only the exact infeasibility checks); ``measure``: the
    searched COT column; ``every``: recorded strides between looks."""

    measure: str
    bar: float | None
    record_strides: int
    every: int
    criteria: FaithfulCriteria
    energy: EnergySettings

    def period(self, spec) -> float:
        """Seconds of simulated time between looks at a run of ``spec``."""
        return self.every * spec.gait.stride_duration

    @property
    def key(self) -> str:
        """What names a run this rule stopped (``pipeline.study.sweep.stopped_name``): a hash of the rule."""
        text = json.dumps(plain(dataclasses.asdict(self)), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:10]

    def __call__(self, spec, so_far) -> dict | None:
        strides = so_far.strides
        if not len(strides) or so_far.log.empty:
            return None
        T = spec.gait.stride_duration
        settled = strides[strides["t_end"] <= float(so_far.log["t"].iloc[-1]) - 0.25 * T]
        seen = len(settled)
        if not seen:
            return None
        c = self.criteria
        torque, speed = float(settled["torque_demand_max"].max()), float(settled["joint_speed_max"].max())
        if torque > c.torque_limit + 1e-6 or speed > c.speed_limit:
            return {
                "kind": UNFAITHFUL,
                "reason": f"cannot be faithful: limit-bound in its first {seen} strides (torque asked {torque:.1f} "
                f"N m, limit {c.torque_limit}; joint speed {speed:.1f} rad/s, limit {c.speed_limit})",
                "strides": seen,
            }
        gait = spec.gait.periodic(spec.sim.control_dt)
        flights = len(gait.flight_phases())
        fewest, most = flight_counts(gait, c.flight_margin)
        fewest, most = min(fewest, flights), max(most, flights)
        missed = int(((settled["flight_phases"] < fewest) | (settled["flight_phases"] > most)).sum())
        allowed = (self.record_strides + 1) * (1.0 - c.flight_share)
        if missed > allowed + 1e-9:
            return {
                "kind": UNFAITHFUL,
                "reason": f"cannot be faithful: {missed} of its first {seen} strides without the commanded "
                f"flight phases (at most {allowed:.2f} of {self.record_strides + 1})",
                "strides": seen,
            }
        if self.bar is None:
            return None
        energy = stride_energetics(
            so_far.log,
            settled.reset_index(drop=True),
            so_far.meta["total_mass_kg"],
            so_far.meta["actuator"]["copper_coefficient"],
            self.energy,
        )
        values = energy.loc[energy["valid"].astype(bool), self.measure].to_numpy(dtype=float)
        floor = median_floor(values, max(0, self.record_strides + 1 - seen))
        if floor > self.bar:
            return {
                "kind": COSTLY,
                "reason": f"cannot beat {self.bar:.4f}: its median COT will be at least {floor:.4f} "
                f"after {seen} strides",
                "strides": seen,
                "floor": floor,
                "bar": self.bar,
            }
        return None


def running_medians(energy: pd.DataFrame, measure: str, every: int) -> dict[int, float]:
    """A run's intermediate values for Optuna: after every ``every`` recorded strides, the median of
    ``measure`` over its valid strides so far (steps: the stride counts)."""
    out = {}
    if energy is None or energy.empty or measure not in energy:
        return out
    valid = energy["valid"].astype(bool).to_numpy()
    x = energy[measure].to_numpy(dtype=float)
    for k in range(every, len(energy) + 1, every):
        kept = x[:k][valid[:k]]
        if len(kept):
            out[k] = float(np.median(kept))
    return out
