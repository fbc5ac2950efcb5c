"""The study under each measure and plant (pipeline/report/measures.py) on constructed tables: the default
gait's COT per measure and its copper share, a cheapest value that moves with the measure said in words,
and a claim whose verdict flips between plants named."""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.report.measures import default_gait, optima, report

DEFAULTS = {"duty_factor": 0.22, "phase_shift": 0.5, "stride_duration": 0.22}


def plant(eq3: dict[float, float], electrical: dict[float, float], status: dict[float, str] | None = None):
    """A gamma line at 0.5 m/s: each value's runs row and 20 strides with the given eq. 3 and electrical
    COT (positive work half of eq. 3; copper loss 60 % of the electrical energy)."""
    runs, strides = [], []
    for v in eq3:
        name = f"g{v:.2f}"
        runs.append(
            {
                "run": name,
                "speed": 0.5,
                "duty_factor": v,
                "phase_shift": 0.5,
                "stride_duration": 0.22,
                "status": (status or {}).get(v, "faithful"),
            }
        )
        for k in range(20):
            e = 1 + 0.001 * (k - 9.5)  # symmetric about 1: the median is the value given
            el = electrical[v] * e
            strides.append(
                {
                    "run": name,
                    "cmd_duty_factor": v,
                    "cmd_phase_shift": 0.5,
                    "cmd_stride_duration": 0.22,
                    "valid": True,
                    "cot": eq3[v] * e,
                    "cot_positive": eq3[v] * e / 2,
                    "cot_electrical": el,
                    "cot_electrical_bus": el,
                    "cot_electrical_none": 1.1 * el,
                    "energy_electrical": el,
                    "energy_copper": 0.6 * el,
                    "flight_phases": 2,
                }
            )
    return pd.DataFrame(runs), pd.DataFrame(strides), None


def test_the_default_gait_under_every_measure():
    plants = {"A1": plant({0.22: 2.0, 0.26: 1.8}, {0.22: 4.0, 0.26: 4.5})}
    t = default_gait(plants, DEFAULTS)
    assert len(t) == 1 and t.iloc[0]["status"] == "faithful"
    assert np.isclose(t.iloc[0]["cot"], 2.0) and np.isclose(t.iloc[0]["cot_positive"], 1.0)
    assert np.isclose(t.iloc[0]["cot_electrical"], 4.0) and np.isclose(t.iloc[0]["cot_electrical_none"], 4.4)
    assert np.isclose(t.iloc[0]["copper_share"], 0.6)


def test_a_cheapest_value_that_moves_with_the_measure_is_said():
    # eq. 3 cheapest at 0.26, electrical at 0.22; on the ideal plant both at 0.26
    a1 = plant({0.22: 2.0, 0.26: 1.8}, {0.22: 4.0, 0.26: 4.5})
    ideal = plant({0.22: 1.5, 0.26: 1.4}, {0.22: 3.0, 0.26: 2.9})
    best = optima({"A1": a1, "ideal": ideal}, DEFAULTS, [0.5])
    row = best[(best["plant"] == "A1") & (best["param"] == "duty_factor")].set_index("measure")
    assert row.loc["cot", "best"] == 0.26 and row.loc["cot_electrical", "best"] == 0.22
    text = report({"A1": a1, "ideal": ideal}, DEFAULTS, [0.5], "bus")
    line = next(x for x in text.splitlines() if x.startswith("| 0.5 | gamma |"))
    assert "moves: on A1 eq. 3 0.26, positive work 0.26, electrical 0.22" in line
    assert "electrical: 0.22 on A1, 0.26 on ideal" in line
    # the stride duration was not swept: its line is the default gait alone, the same everywhere
    line = next(x for x in text.splitlines() if x.startswith("| 0.5 | T (s) |"))
    assert line.endswith("| the same under every measure and plant |")


def test_a_claim_that_flips_between_plants_is_named():
    # the paper: "COT falls sharply from ~4 at 0.16 to 1.8 at 0.22": on one plant it does, on the other not
    falls = plant({0.16: 4.4, 0.22: 2.0}, {0.16: 8.0, 0.22: 4.0})
    flat = plant({0.16: 2.05, 0.22: 2.0}, {0.16: 4.1, 0.22: 4.0})
    text = report({"A1": falls, "ideal": flat}, DEFAULTS, [0.5], "bus")
    assert (
        "* 0.5 m/s, gamma ('COT falls sharply from ~4 at 0.16 to 1.8 at 0.22'), eq. 3: match on A1; differs on ideal"
        in text
    )


def test_the_anchor_is_set_beside_its_own_measure():
    """The anchor (eq. 3) beside the sweep's cheapest faithful run whose strides all have two flight phases,
    and the ratio, per plant."""
    runs, strides, _ = plant({0.22: 2.0, 0.26: 1.8}, {0.22: 4.0, 0.26: 4.5})
    strides.loc[strides["run"] == "g0.26", "flight_phases"] = 0  # the cheaper one flies not: not the anchor's gait
    text = report({"ideal torque sources": (runs, strides, None)}, DEFAULTS, [0.5], "bus")
    line = next(x for x in text.splitlines() if x.startswith("| 0.5 | 0.73 |"))
    assert line == "| 0.5 | 0.73 | 2.00 (gamma 0.22, phi 0.5, T 0.22 s) | 2.74 |"
