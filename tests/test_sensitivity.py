"""The sensitivity study's plan and tables (pipeline/study/sensitivity.py, pipeline/report/sensitivity.py)
on constructed tables: the actuator's levels change one constant each, the ranking check picks the map's
least-apart speeds, and a flip of the cheaper gait under a level is said in words."""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.report.sensitivity import ranking, report
from pipeline.study.config import StudyConfig, study_from_config
from pipeline.study.params import composed
from pipeline.study.sensitivity import FACTORS, level_study, ranking_picks, ranking_specs
from robot.actuator import ActuatorSettings


def test_each_actuator_level_changes_one_constant():
    study = StudyConfig()
    base = ActuatorSettings()
    for level in ("armature x2", "Coulomb friction 0", "K_t +20 %", "R -30 %", "viscous damping x10"):
        changed = level_study(study, level).actuator
        differ = [
            k
            for k in ("rotor_inertia", "coulomb_friction", "viscous_damping", "torque_constant", "winding_resistance")
            if getattr(changed, k) != getattr(base, k)
        ]
        assert len(differ) == 1, (level, differ)
    assert level_study(study, "armature x2").actuator.armature == 2 * base.armature
    assert level_study(study, "ideal torque sources").actuator == study.ideal_plant.actuator
    assert set(FACTORS) >= {"ideal torque sources", "K_t -20 %", "R +30 %", "armature x0.5"}


def optima_table():
    """Three speeds: the trot ahead by 10 %, 2 % and 5 %; a pace at the third not robust."""
    rows = []
    for speed, (trot, gallop) in {1.0: (0.50, 0.55), 1.5: (0.50, 0.51), 2.0: (0.50, 0.525)}.items():
        rows.append(
            {
                "gait": "trot",
                "speed": speed,
                "duty_factor": 0.3,
                "phase_shift": np.nan,
                "lead": np.nan,
                "stride_duration": 0.3,
                "cot": trot,
                "robust": True,
            }
        )
        rows.append(
            {
                "gait": "gallop",
                "speed": speed,
                "duty_factor": 0.24,
                "phase_shift": 0.2,
                "lead": 0.18,
                "stride_duration": 0.16,
                "cot": gallop,
                "robust": True,
            }
        )
    rows.append(
        {
            "gait": "pace",
            "speed": 2.0,
            "duty_factor": 0.3,
            "phase_shift": np.nan,
            "lead": np.nan,
            "stride_duration": 0.3,
            "cot": 0.40,
            "robust": False,
        }
    )
    return pd.DataFrame(rows)


def test_the_ranking_check_picks_the_least_apart_speeds():
    picks = ranking_picks(optima_table(), count=2)
    assert sorted(picks["speed"].unique()) == [1.5, 2.0]  # 2 % and 5 % apart; the unrobust pace ignored
    assert list(picks[picks["speed"] == 2.0]["gait"]) == ["trot", "gallop"]
    specs = ranking_specs(study_from_config(composed()), picks)  # the study's controller: any gait
    assert [s.gait.pattern for s in specs] == ["trot", "gallop", "trot", "gallop"]
    assert specs[1].gait.lead == 0.18 and specs[0].gait.phase_shift == 0.5


def test_a_flip_of_the_cheaper_gait_is_said():
    picks = ranking_picks(optima_table(), count=1)  # 1.5 m/s
    results = {}
    for level, (trot, gallop) in {"baseline": (0.50, 0.51), "R +30 %": (0.56, 0.52), "K_t -20 %": (0.5, None)}.items():
        runs = pd.DataFrame(
            [
                {
                    "run": "t",
                    "speed": 1.5,
                    "pattern": "trot",
                    "duty_factor": 0.3,
                    "stride_duration": 0.3,
                    "status": "faithful",
                },
                {
                    "run": "g",
                    "speed": 1.5,
                    "pattern": "gallop",
                    "duty_factor": 0.24,
                    "stride_duration": 0.16,
                    "status": "faithful" if gallop is not None else "failed",
                },
            ]
        )
        runs_cot = [(r, c) for r, c in (("t", trot), ("g", gallop)) if c is not None]
        strides = pd.DataFrame(
            [{"run": r, "valid": True, "cot": c, "cot_electrical": 2 * c} for r, c in runs_cot for _ in range(5)]
        )
        results[level] = (runs, strides)
    table = ranking(picks, results)
    assert list(table["cheaper_cot"][:2]) == ["trot", "gallop"] and pd.isna(table["cheaper_cot"].iloc[2])
    levels = pd.DataFrame(
        [
            {
                "level": "baseline",
                "runs": 1,
                "faithful": 1,
                "cot_v0.5": 1.0,
                "cot_v1.5": 1.0,
                "cot_v2.5": 1.0,
                "best_duty_factor": 0.22,
                "best_phase_shift": 0.5,
                "best_stride_duration": 0.22,
            }
        ]
    )
    text = report({"cot": levels, "cot_electrical": levels}, table)
    assert "under eq. 3 the gallop is cheaper at 1 of 2 levels with both runs faithful (R +30 %)" in text
    assert "| K_t -20 % | 0.500 | — | — |" in text  # a level whose gallop run failed
