"""The gait map's bookkeeping (pipeline/optimise/gaitmap.py, pipeline/report/gaitmap.py) on constructed
tables: the cheapest gait per speed counts robust optima only, crossovers are where two COT lines cross,
the runs-to-1 % count, the slices' grids, and the report and figures from a small map."""

from __future__ import annotations

import dataclasses
import datetime
import re

import numpy as np
import pandas as pd
import pytest

from pipeline.optimise.gaitmap import (
    busy_seconds,
    cheapest,
    crossovers,
    feasible_ranges,
    runners_up,
    slice_points,
    timing_bands,
    within,
)
from pipeline.optimise.gaits import search_space
from pipeline.optimise.search import Dimension
from pipeline.study.config import GaitMapDesign


def optima_table() -> pd.DataFrame:
    # pronk's COT rises 0.8 -> 1.2 over 0.5 -> 1.5 m/s, the bound's falls 1.2 -> 0.8: the lines cross at
    # 1.0 m/s; at 1.0 m/s both cost 1.0, the pronk 0.999 (cheapest); at 2.0 only a fragile pronk exists
    rows = []
    for g, cots in (("pronk", (0.8, 0.999, 1.2, 0.5)), ("bound", (1.2, 1.0, 0.8, np.nan))):
        for v, c in zip((0.5, 1.0, 1.5, 2.0), cots, strict=True):
            rows.append(
                {
                    "gait": g,
                    "speed": v,
                    "cot": c,
                    "robust": v != 2.0,
                    "duty_factor": 0.3,
                    "phase_shift": 0.5,
                    "stride_duration": 0.3,
                    "stride_frequency": 1 / 0.3,
                }
            )
    return pd.DataFrame(rows)


def test_cheapest_counts_robust_optima_only():
    best = cheapest(optima_table())
    assert list(best["gait"]) == ["pronk", "pronk", "bound"]  # the fragile pronk at 2.0 m/s is no optimum
    assert list(best["speed"]) == [0.5, 1.0, 1.5]
    assert feasible_ranges(optima_table()) == {"pronk": [0.5, 1.0, 1.5], "bound": [0.5, 1.0, 1.5]}


def test_a_crossover_is_where_the_lines_cross():
    (c,) = crossovers(optima_table())
    assert (c["from"], c["to"], c["between"]) == ("pronk", "bound", (1.0, 1.5))
    # between 1.0 and 1.5 the difference pronk - bound goes -0.001 -> +0.4: zero at 1.0 + 0.5 * 0.001/0.401
    assert c["speed"] == pytest.approx(1.0 + 0.5 * 0.001 / 0.401)


def test_the_runner_up_and_whether_the_intervals_part():
    t = optima_table()
    # intervals of +-0.05 around each COT: at 0.5 m/s 0.8 (0.75-0.85) against 1.2 (1.15-1.25) part; at 1.0
    # m/s 0.999 against 1.0 overlap; at 1.5 m/s the bound is cheapest and the pronk is the runner-up
    t["cot_low"], t["cot_high"] = t["cot"] - 0.05, t["cot"] + 0.05
    u = runners_up(t).set_index("speed")
    assert list(u["gait"]) == ["pronk", "pronk", "bound"]
    assert list(u["runner_up"]) == ["bound", "bound", "pronk"]
    assert list(u["separated"]) == [True, False, True]
    assert u.loc[1.0, "runner_up_cot"] == 1.0 and u.loc[1.5, "runner_up_low"] == pytest.approx(1.15)
    # a speed where only one gait is robust has no runner-up, and nothing is apart there
    one = t[~((t["gait"] == "bound") & (t["speed"] == 1.0))]
    u = runners_up(one).set_index("speed")
    assert pd.isna(u.loc[1.0, "runner_up"]) and not u.loc[1.0, "separated"]


def test_runs_to_within_one_percent():
    values = np.array([np.nan, 2.0, 1.5, np.nan, 1.01, 1.0])
    assert within(1.0, values) == 5  # 1.01 is within 1 % of 1.0
    assert within(1.0, values, tolerance=0.0) == 6
    assert within(0.5, values) is None


def test_search_time_leaves_out_the_pause_of_a_resumed_map():
    # two batches of two overlapping trials, then a 1,000 s stop, then a batch on resuming
    t = datetime.datetime(2026, 1, 1)
    s = datetime.timedelta(seconds=1)
    trials = [
        (t, t + 3 * s),
        (t + s, t + 4 * s),
        (t + 4 * s, t + 6 * s),
        (t + 5 * s, t + 7 * s),
        (t + 1007 * s, t + 1010 * s),
        (t + 1008 * s, t + 1009 * s),
    ]
    assert busy_seconds(trials) == 7.0 + 3.0
    assert busy_seconds(reversed(trials)) == 10.0  # the order of the trials does not matter
    assert busy_seconds([(0.0, 2.0), (1.0, 1.5)]) == 2.0  # seconds work as well as datetimes
    assert busy_seconds([]) == 0.0


def test_slices_are_centred_clipped_and_on_the_grid():
    design = GaitMapDesign()
    space = search_space(design, "bound")
    center = {"duty_factor": 0.15, "phase_shift": 0.5, "stride_ticks": 110}
    points = slice_points(center, ("duty_factor", "stride_ticks"), 5, space, design.slice_half_width)
    gammas = sorted({p["duty_factor"] for p in points})
    ticks = sorted({p["stride_ticks"] for p in points})
    assert gammas[0] == 0.14 and 0.15 in gammas and gammas[-1] == pytest.approx(0.21)  # clipped at the low bound
    assert ticks == [90, 100, 110, 120, 130]
    assert all(p["phase_shift"] == 0.5 for p in points)
    assert len(points) == len(gammas) * len(ticks)
    # clipped at the probe limits instead, the grid reaches past the box's low edge and brackets the centre
    wide = slice_points(center, ("duty_factor", "stride_ticks"), 5, space, design.slice_half_width, design.probe_limits)
    gammas = sorted({p["duty_factor"] for p in wide})
    assert gammas[0] == pytest.approx(0.09) and gammas[0] < 0.15 < gammas[-1] and len(gammas) == 5
    low, high = design.probe_limits["duty_factor"]
    edge = slice_points(
        center | {"duty_factor": 0.06},
        ("duty_factor", "stride_ticks"),
        5,
        space,
        design.slice_half_width,
        design.probe_limits,
    )
    assert min(p["duty_factor"] for p in edge) == pytest.approx(low)  # never past what the probes allow


def test_timing_bands_hold_the_trials_as_cheap_as_the_optimum_within_its_half_width():
    # one robust bound optimum at 1 m/s: its own trial 1.00, replicates 0.95 +- 0.02 (half-width 0.02), so
    # the band holds the complete, feasible trials that cost at most 1.02
    optimum = pd.DataFrame(
        [
            {
                "gait": "bound",
                "speed": 1.0,
                "robust": True,
                "cot": 0.95,
                "cot_low": 0.93,
                "cot_high": 0.97,
                "winner_trial_cot": 1.0,
                "duty_factor": 0.30,
                "phase_shift": 0.5,
                "stride_ticks": 150,
            }
        ]  # fmt: skip
    )
    trial = dict(gait="bound", speed=1.0, phase_shift=0.5, violation=0.0, pruned=False)
    trials = pd.DataFrame(
        [
            trial | dict(duty_factor=0.30, stride_ticks=150, value=1.00),  # the optimum's own trial
            trial | dict(duty_factor=0.26, stride_ticks=140, value=1.02),  # on the bar: in
            trial | dict(duty_factor=0.36, stride_ticks=175, value=1.021),  # above it: out
            trial | dict(duty_factor=0.10, stride_ticks=100, value=0.90, violation=1.0),  # unfaithful: out
            trial | dict(duty_factor=0.50, stride_ticks=200, value=0.90, pruned=True),  # stopped early: out
            trial | dict(duty_factor=0.33, stride_ticks=160, value=1.01, speed=1.5),  # another speed: out
        ]
    )
    bands = timing_bands(optimum, trials, control_dt=0.002).set_index("parameter")
    assert set(bands.index) == {"duty_factor", "phase_shift", "stride_duration", "stride_frequency"}  # no lead
    assert (bands["trials"] == 2).all()
    assert bands.loc["duty_factor", ["value", "low", "high"]].tolist() == pytest.approx([0.30, 0.26, 0.30])
    assert bands.loc["stride_duration", ["low", "high"]].tolist() == pytest.approx([0.28, 0.30])
    # the frequency's band is the stride's, inverted
    assert bands.loc["stride_frequency", ["low", "high"]].tolist() == pytest.approx([1 / 0.30, 1 / 0.28])
    assert (bands["low"] <= bands["value"]).all() and (bands["value"] <= bands["high"]).all()
    # a fragile optimum has no band
    assert timing_bands(optimum.assign(robust=False), trials, 0.002).empty


def test_the_report_and_figures_of_a_small_map(tmp_path):
    from pipeline.report import gaitmap as report

    optima = optima_table().assign(
        cot_low=lambda t: t["cot"] - 0.01, cot_high=lambda t: t["cot"] + 0.01, cot_positive=lambda t: 0.7 * t["cot"]
    )
    optima = optima.assign(
        faithful_replicates=5,
        replicates=5,
        trials=30,
        feasible_trials=20,
        runs_to_1pct=12,
        search_s=50.0,
        stride_ticks=150,
    )
    sweep = pd.DataFrame(
        [
            {
                "speed": 0.5,
                "duty_factor": 0.3,
                "phase_shift": 0.5,
                "stride_duration": 0.22,
                "median_cot": 1.4,
                "status": "faithful",
            }
        ]
    )
    # a gallop, cheapest at 2.0 m/s, with its lead in the tables
    gallop = optima.iloc[[0]].assign(
        gait="gallop",
        speed=2.0,
        cot=0.4,
        cot_low=0.39,
        cot_high=0.41,
        robust=True,
        phase_shift=0.44,
        lead=0.07,
        stride_duration=0.15,
        stride_frequency=1 / 0.15,
    )
    optima = pd.concat([optima, gallop], ignore_index=True)
    from controller.swing import SwingParameters

    text = report.report(optima, pd.DataFrame(), sweep, GaitMapDesign(), swing=SwingParameters(step_acceleration=55.0))
    assert "| 1.5 | bound |" in text and "pronk → bound between 1 and 1.5 m/s" in text
    assert "| 2 | gallop | 0.30 | 0.44 | 0.07 |" in text and "| gallop | 2 | 0.30 | 0.44 | 0.07 |" in text
    # the swing step at each cheapest optimum: 8 cm for the bound's 0.21 s swings; the gallop's 0.105 s swing
    # lowered to 55 m/s^2 peak vertical acceleration, h = a t^2 / (2 pi^2)
    assert "| 1.5 | bound | 0.30 | 0.50 | — | 0.300 | 3.33 | 8.0 |" in text
    low = f"{100 * 55.0 * 0.105**2 / (2 * np.pi**2):.1f}"
    assert f"| 0.150 | 6.67 | {low} |" in text
    assert f"The cheapest optima at 2 m/s are short swings stepping {low}-{low} cm" in text  # only the gallop's
    assert "(not robust)" in text  # the fragile pronk at 2.0 m/s
    # the timing figure with bars from the trials: each optimum's timing and one trial within its half-width
    trials = optima.assign(violation=0.0, pruned=False, value=optima["cot"], duty_factor=optima["duty_factor"] + 0.02)
    bands = timing_bands(optima, trials, control_dt=0.002)
    assert len(bands) and (bands.loc[bands["parameter"] == "duty_factor", "high"] > 0.3).all()
    for name, draw in (
        ("cot", lambda p: report.figure_cot(optima, sweep, p, GaitMapDesign())),
        ("timing", lambda p: report.figure_timing(optima, p)),
        ("timing_bands", lambda p: report.figure_timing(optima, p, bands)),
    ):
        draw(tmp_path / f"{name}.png")
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000
    m = report.metrics(optima, sweep)
    assert m["cheapest"]["1.5"]["gait"] == "bound" and m["crossovers"][0]["to"] == "bound"


def test_the_sweeps_best_faithful_point_is_a_start():
    from pipeline.optimise.gaitmap import known_points

    cols = ["speed", "duty_factor", "phase_shift", "stride_duration", "median_cot", "status"]
    sweep = pd.DataFrame(
        [
            (0.5, 0.3, 0.5, 0.22, 1.2, "faithful"),
            (0.5, 0.4, 0.5, 0.22, 1.0, "unfaithful"),
            (0.5, 0.22, 0.5, 0.26, 1.1, "faithful"),
        ],
        columns=cols,
    )
    # the cheapest faithful run, not the cheaper unfaithful one; T in whole 2 ms ticks
    assert known_points(sweep, 0.002) == {0.5: {"duty_factor": 0.22, "phase_shift": 0.5, "stride_ticks": 130}}
    assert known_points(None, 0.002) == {}


def test_the_optimiser_check_grids_selection_and_report(tmp_path):
    import optuna

    from pipeline.optimise import gridcheck

    design = GaitMapDesign()
    bound, trot = search_space(design, "bound"), search_space(design, "trot")
    points = gridcheck.grid_points(bound, 1000)
    # 10 values per axis over the bound's box, on the search's grid, every point once, the box's corners in
    assert len(points) == 1000 == len({tuple(p.values()) for p in points})
    assert points[0] == {"duty_factor": 0.14, "phase_shift": 0.2, "stride_ticks": 70}
    assert points[-1] == {"duty_factor": 0.7, "phase_shift": 0.8, "stride_ticks": 220}
    assert len(gridcheck.grid_points(trot, 1000)) == 32 * 32
    assert all(round(p["duty_factor"] / 0.01) * 0.01 == pytest.approx(p["duty_factor"]) for p in points)
    # a box too narrow for the points on its grid is one clear error
    narrow = (Dimension("duty_factor", 0.30, 0.33, 0.01), Dimension("stride_ticks", 100, 102, 1, integer=True))
    with pytest.raises(ValueError, match="gait_map.check_points: 1000 points do not fit"):
        gridcheck.grid_points(narrow, 1000)
    # the selection after k trials: the best complete feasible ones, pruned and unfaithful trials left out
    dist = {"duty_factor": optuna.distributions.FloatDistribution(0.1, 0.9)}

    def trial(number, value, feasible=True, state=optuna.trial.TrialState.COMPLETE):
        t = optuna.trial.create_trial(
            params={"duty_factor": round(0.1 + 0.01 * number, 2)},
            distributions=dist,
            value=value if state == optuna.trial.TrialState.COMPLETE else None,
            state=state,
            system_attrs={"constraints:violation": 0.0 if feasible else 1.0},
        )
        return t

    trials = [
        trial(0, 1.5),
        trial(1, 1.2, feasible=False),
        trial(2, 1.3),
        trial(3, None, state=optuna.trial.TrialState.PRUNED),
        trial(4, 1.1),
    ]
    assert gridcheck.selection(trials, 3, 2) == [{"duty_factor": 0.12}, {"duty_factor": 0.1}]
    assert gridcheck.selection(trials, 5, 2) == [{"duty_factor": 0.14}, {"duty_factor": 0.12}]
    # runs to 1 %: the first checkpoint within 1 % of the grid's best, from below too
    assert gridcheck.runs_to(pd.Series({10: 1.1, 20: 1.02, 30: 1.009}), 1.0) == 30
    assert gridcheck.runs_to(pd.Series({20: 0.98, 10: np.nan}), 1.0) == 20
    assert gridcheck.runs_to(pd.Series({10: 1.1}), 1.0) is None
    # the report and figure of a constructed check: one case reached by one of two seeds within the budget
    best = pd.DataFrame(
        [
            {
                "gait": "trot",
                "speed": 0.5,
                "points": 1024,
                "faithful": 700,
                "duty_factor": 0.6,
                "stride_ticks": 300,
                "mean": 0.9,
                "low": 0.89,
                "high": 0.91,
                "best_single": 0.91,
            }
        ]  # fmt: skip
    )
    checkpoints = pd.DataFrame(
        {
            "gait": "trot",
            "speed": 0.5,
            "seed": [0, 0, 1, 1],
            "trials": [10, 20, 10, 20],
            "mean": [0.95, 0.905, 1.0, 0.96],
        }
    )
    seeds = pd.DataFrame(
        {
            "gait": "trot",
            "speed": 0.5,
            "seed": [0, 1],
            "runs_to_1pct": [20, None],
            "final_mean": [0.905, 0.96],
            "grid_mean": 0.9,
            "map_budget": 30,
            "within_map_budget": [True, False],
        }  # fmt: skip
    )
    check = gridcheck.GridCheck(pd.DataFrame(), best, checkpoints, seeds)
    from pipeline.study.config import study_from_config
    from pipeline.study.params import composed

    study = study_from_config(composed())
    text = gridcheck.report(check, study)
    assert "| trot | 0.5 | 1024 (700) | γ 0.60, T 0.600 s | 0.9000 (0.8900-0.9100) | 30 | 20, never | 1 of 2 |" in text
    gridcheck.figure(check, study, tmp_path / "check.png")
    assert (tmp_path / "check.png").stat().st_size > 10_000


def test_the_maps_own_optima_are_set_against_the_grids_best(tmp_path):
    from pipeline.optimise import gridcheck

    best = pd.DataFrame(
        [
            {"gait": "bound", "speed": 0.5, "points": 1000, "faithful": 600, "duty_factor": 0.5, "phase_shift": 0.4,
             "stride_ticks": 150, "mean": 1.0, "low": 0.99, "high": 1.01},
            {"gait": "trot", "speed": 0.5, "points": 1024, "faithful": 700, "duty_factor": 0.6, "stride_ticks": 300,
             "mean": 0.9, "low": 0.89, "high": 0.91},
            {"gait": "trot", "speed": 2.5, "points": 1024, "faithful": 0, "mean": np.nan},
        ]
    )  # fmt: skip

    def optimum(gait, speed, cot, low, high, measure="cot_electrical", plant="realistic", robust=True):
        return {"gait": gait, "speed": speed, "measure": measure, "plant": plant, "duty_factor": 0.55,
                "phase_shift": 0.45 if gait == "bound" else np.nan, "stride_ticks": 160, "cot": cot,
                "cot_low": low, "cot_high": high, "robust": robust}  # fmt: skip

    optima = pd.DataFrame(
        [
            optimum("bound", 0.5, 1.05, 1.03, 1.07),  # 5 % dearer, its interval above the grid's best's
            optimum("bound", 0.5, 0.5, 0.4, 0.6, measure="cot"),  # another map's: not this comparison's
            optimum("trot", 0.5, 0.905, 0.88, 0.93),  # within 1 %, the intervals overlap
            optimum("trot", 2.5, 0.7, 0.69, 0.71),  # the grid has no robust best here
            optimum("pace", 0.5, 0.8, 0.79, 0.81),  # not a case of the check
        ]
    )
    path = tmp_path / "gait_map.csv"
    optima.to_csv(path, index=False)
    from pipeline.study.tables import read_map_table

    against = gridcheck.map_against_grid(best, read_map_table(path), "cot_electrical", "realistic")
    assert list(zip(against["gait"], against["speed"], strict=True)) == [("bound", 0.5), ("trot", 0.5)]
    assert against["ratio"].tolist() == pytest.approx([1.05, 0.905 / 0.9])
    assert against["within"].tolist() == [False, True]
    assert against["apart"].tolist() == [True, False]
    # an optimum with an unfaithful replicate is not set against a grid's best whose replicates all were
    optima.loc[2, "robust"] = False
    assert gridcheck.map_against_grid(best, optima, "cot_electrical", "realistic")["gait"].tolist() == ["bound"]
    # the section of the report, and the figure with the map's line
    no_checkpoints = pd.DataFrame(columns=["gait", "speed", "seed", "trials", "mean"])
    no_seeds = pd.DataFrame(columns=["gait", "speed", "runs_to_1pct", "map_budget", "within_map_budget"])
    check = gridcheck.GridCheck(pd.DataFrame(), best, no_checkpoints, no_seeds)
    from pipeline.study.config import study_from_config
    from pipeline.study.params import composed

    study = study_from_config(composed())
    text = gridcheck.report(check, study, against)
    assert "| bound | 0.5 | γ 0.55, φ 0.45, T 0.320 s | 1.0500 (1.0300-1.0700) | 1.0000 | 1.050 | no | yes |" in text
    assert "| trot | 0.5 | γ 0.55, T 0.320 s | 0.9050 (0.8800-0.9300) | 0.9000 | 1.006 | yes | no |" in text
    assert "1 case(s) without a robust optimum" in text
    gridcheck.figure(check, study, tmp_path / "check.png", against)
    assert (tmp_path / "check.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    "content, message",
    [
        (None, "no such file"),
        ("gait,speed\nbound,0.5\n", "lacks the column(s) measure, plant, duty_factor"),
        (
            "gait,speed,measure,plant,duty_factor,stride_ticks,cot,cot_low,cot_high,robust\n"
            "bound,0.5,cot,realistic,0.5,150,1.0,0.9,1.1,True\nbound,1.0,cot,realistic,0.5,150,cheap,0.9,1.1,True\n",
            ":3: cot 'cheap' is not a number",
        ),
        ("", "not a CSV table"),
    ],
)
def test_a_gait_map_table_that_is_not_one_is_refused_in_one_line(tmp_path, content, message):
    from pipeline.study.tables import read_map_table
    from robot.schema import ConfigError

    path = tmp_path / "gait_map.csv"
    if content is not None:
        path.write_text(content)
    with pytest.raises(ConfigError, match=re.escape(message)) as err:
        read_map_table(path)
    assert "\n" not in str(err.value) and str(path) in str(err.value)


def test_each_search_also_starts_at_the_gaits_optimum_at_the_previous_speed(monkeypatch, tmp_path):
    """Continuation in speed: the bound's search at a speed starts at the paper's sweep's best there (where
    the sweep ran) and at the bound's optimum at the previous speed; a gait without an optimum at the
    previous speed adds none; each gait continues from its own optima."""
    import dataclasses

    import pipeline.optimise.gaitmap as gm
    from pipeline.study.config import StudyConfig

    seen = []

    def optimum_row(study_cfg, gait, speed, out, trials, workers, known=()):
        seen.append((gait, speed, [dict(p) for p in known]))
        if gait == "pronk" and speed == 0.5:  # no faithful pronk at 0.5 m/s
            return {"gait": gait, "speed": speed, "cot": np.nan}, [], 0
        point = {"duty_factor": 0.3 + speed / 10, "phase_shift": 0.4, "lead": 0.1, "stride_ticks": int(100 * speed)}
        return {"gait": gait, "speed": speed, "cot": 1.0, **point}, [], trials

    monkeypatch.setattr(gm, "optimum_row", optimum_row)
    monkeypatch.setattr(gm, "slices", lambda *a: pd.DataFrame())
    study = StudyConfig()
    design = dataclasses.replace(study.gait_map, speeds=(0.5, 1.0, 1.5), gaits=("bound", "pronk"), noise_seeds=())
    sweep = pd.DataFrame(
        {
            "speed": [1.0],
            "duty_factor": [0.22],
            "phase_shift": [0.5],
            "stride_duration": [0.22],
            "status": ["faithful"],
            "median_cot": [0.8],
        }
    )
    gm.gait_map(dataclasses.replace(study, gait_map=design), tmp_path, sweep=sweep, say=lambda _: None)
    swept = {"duty_factor": 0.22, "phase_shift": 0.5, "stride_ticks": 110}
    assert seen == [
        ("bound", 0.5, []),
        ("bound", 1.0, [swept, {"duty_factor": 0.35, "phase_shift": 0.4, "stride_ticks": 50}]),
        ("bound", 1.5, [{"duty_factor": 0.4, "phase_shift": 0.4, "stride_ticks": 100}]),
        ("pronk", 0.5, []),
        ("pronk", 1.0, []),
        ("pronk", 1.5, [{"duty_factor": 0.4, "stride_ticks": 100}]),
    ]


def test_the_slices_say_each_plane_and_show_the_sweeps_progress(monkeypatch, tmp_path):
    import dataclasses

    import pipeline.optimise.gaitmap as gm
    from pipeline.study.config import StudyConfig

    calls = []

    def run_points(study_cfg, speed, pattern, points, out, workers, quiet=True):
        calls.append((speed, len(points), quiet))
        return pd.DataFrame(
            {"status": ["faithful"] * len(points), "median_cot": np.linspace(1.0, 2.0, len(points))}
        ), None

    monkeypatch.setattr(gm, "run_points", run_points)
    study = StudyConfig()
    study = dataclasses.replace(
        study, gait_map=dataclasses.replace(study.gait_map, slice_speeds=(0.5, 1.5), slice_points=3)
    )
    # a bound optimum at 0.5 m/s only: 1.5 m/s has none, and says so
    optima = pd.DataFrame(
        [
            {"gait": "bound", "speed": 0.5, "cot": 0.7, "duty_factor": 0.3, "phase_shift": 0.4, "stride_ticks": 110},
            {
                "gait": "bound",
                "speed": 1.5,
                "cot": np.nan,
                "duty_factor": np.nan,
                "phase_shift": np.nan,
                "stride_ticks": 0,
            },
        ]
    )
    said = []
    table = gm.slices(study, optima, tmp_path, 2, said.append)
    assert said[0] == "gait map slices: no bound optimum at 1.5 m/s, no slices there"
    assert [s.split(":")[0] for s in said[1:]] == [f"gait map slices {k}/3" for k in (1, 2, 3)]
    assert all(s.endswith("at 0.5 m/s, 9 runs") for s in said[1:])
    assert calls == [(0.5, 9, False)] * 3  # every plane with the sweep's progress bar
    assert len(table) == 27 and set(table["plane"]) == {f"{x}-{y}" for x, y in gm.PLANES}


def test_the_map_ramps_on_its_top_ramp_gait_from_its_top_speed_and_on_the_studys_below(monkeypatch, tmp_path):
    import dataclasses

    import pipeline.optimise.gaitmap as gm
    from pipeline.study.config import StudyConfig

    study = StudyConfig()
    study = dataclasses.replace(study, gait_map=dataclasses.replace(study.gait_map, clearance=None))
    top = study.gait_map.top_ramp_gait
    assert top != study.protocol.ramp_gait
    below = study.gait_map_study(2.75)
    assert below.run_spec() == study.run_spec(speed=2.75)  # below the top speed the runs keep their names
    above = study.gait_map_study(study.gait_map.top_ramp_from)
    assert above.speed == study.gait_map.top_ramp_from and above.run_spec().protocol.ramp_gait == top
    assert dataclasses.replace(above.protocol, ramp_gait=study.protocol.ramp_gait) == study.protocol  # only that

    seen = {}

    def optimum_row(study_cfg, gait, speed, out, trials, workers, known=()):
        seen[speed] = study_cfg.gait_map_study(speed).run_spec().protocol.ramp_gait
        return {"gait": gait, "speed": speed, "cot": np.nan}, [], 0

    monkeypatch.setattr(gm, "optimum_row", optimum_row)
    monkeypatch.setattr(gm, "slices", lambda *a: pd.DataFrame())
    design = dataclasses.replace(study.gait_map, speeds=(2.5, 3.0), gaits=("trot",), noise_seeds=())
    gm.gait_map(dataclasses.replace(study, gait_map=design), tmp_path, say=lambda _: None)
    assert seen == {2.5: study.protocol.ramp_gait, 3.0: top}


def test_the_maps_time_to_go_is_an_upper_bound_once_it_has_read_searches_back(monkeypatch, tmp_path):
    """A search read back from the journal takes no time, and which of the searches to come the journal
    holds is not known ahead: after one was read back the estimate says it is at most that."""
    import dataclasses

    import pipeline.optimise.gaitmap as gm
    from pipeline.study.config import StudyConfig

    def optimum_row(at, gait, speed, out, trials, workers, known=()):
        new = 0 if speed == 1.0 else trials  # 1.0 m/s is in the journal
        return {"gait": gait, "speed": speed, "cot": 0.5, "duty_factor": 0.3, "stride_ticks": 150}, [], new

    said = []
    monkeypatch.setattr(gm, "optimum_row", optimum_row)
    monkeypatch.setattr(gm, "slices", lambda *a: pd.DataFrame())
    study = StudyConfig()
    for speeds, expect in (
        ((0.5, 1.0, 1.5), ["30 trials run; about", "read back from the journal; at most about", "30 trials run)"]),
        ((1.0, 1.5, 2.0), ["read back from the journal)", "30 trials run; at most about", "30 trials run)"]),
    ):
        said.clear()
        design = dataclasses.replace(study.gait_map, speeds=speeds, gaits=("trot",))
        gm.gait_map(dataclasses.replace(study, gait_map=design), tmp_path, say=said.append)
        results = [s for s in said if s.startswith("  trot at")]
        assert len(results) == 3
        for line, text in zip(results, expect, strict=True):
            assert text in line, (line, text)
        assert "if none of the rest is in the journal" in results[1]


def test_the_probes_past_an_edge_go_beyond_the_box_within_what_the_gait_can_be():
    from pipeline.optimise.gaitmap import at_edges, edge_probes

    DESIGN = GaitMapDesign()

    # the bound's stride 71 ticks, 1 tick above the box's 70 (within its 2 % band): 12 ticks a probe,
    # 58 and 46, and no 34 (a stride under 40 ticks, 0.08 s, is not probed)
    bound = {"duty_factor": 0.30, "phase_shift": 0.40, "stride_ticks": 71}
    assert at_edges(bound, "bound", DESIGN) == [("stride_ticks", "low")]
    assert edge_probes(bound, "bound", DESIGN) == [
        ("stride_ticks", "low", [bound | {"stride_ticks": t} for t in (58, 46)])
    ]
    assert edge_probes(bound | {"stride_ticks": 74}, "bound", DESIGN) == []  # 4 ticks in: inside the box
    # the trot's duty factor at its 0.80 ceiling: 0.053 a probe (8 % of the 0.66 range), on the 0.01 grid, and
    # none past the 0.95 a pair can be on the ground at all (0.96)
    lo, hi = next((d.low, d.high) for d in search_space(DESIGN, "trot") if d.name == "duty_factor")
    trot = {"duty_factor": 0.80, "stride_ticks": 140}
    ((name, side, points),) = edge_probes(trot, "trot", DESIGN)
    assert (lo, hi, name, side) == (0.14, 0.80, "duty_factor", "high")
    assert [p["duty_factor"] for p in points] == [0.85, 0.91] and all(p["stride_ticks"] == 140 for p in points)
    # the gallop's lead at its 0.04 floor is the faithful test's limit: an edge without a probe
    gallop = {"duty_factor": 0.3, "phase_shift": 0.5, "lead": 0.04, "stride_ticks": 120}
    assert edge_probes(gallop, "gallop", DESIGN) == [("lead", "low", [])]
    # and its lead at the box's 0.30 ceiling is the most the gait's definition allows (Gait.lead)
    assert edge_probes(gallop | {"lead": 0.30}, "gallop", DESIGN) == [("lead", "high", [])]
    # a point on two edges gets both
    corner = {"duty_factor": 0.14, "phase_shift": 0.80, "stride_ticks": 120}
    assert [(n, s) for n, s, _ in edge_probes(corner, "bound", DESIGN)] == [
        ("duty_factor", "low"),
        ("phase_shift", "high"),
    ]


def test_what_the_runs_past_an_edge_say():
    from pipeline.optimise.gaitmap import edge_verdict

    def runs(*rows):
        return pd.DataFrame(rows, columns=["status", "cot"])

    assert edge_verdict(0.6, runs()) == "limit"
    assert edge_verdict(0.6, runs(("failed", np.nan), ("unfaithful", 0.5))) == "closed"  # cheaper, not the gait
    assert edge_verdict(0.6, runs(("faithful", 0.62), ("unfaithful", 0.5), ("failed", np.nan))) == "rises"
    assert edge_verdict(0.6, runs(("faithful", 0.62), ("faithful", 0.59))) == "lower"  # to be confirmed


def test_a_cheaper_run_past_an_edge_is_judged_by_its_replicates():
    from pipeline.optimise.gaitmap import confirmed_verdict

    assert confirmed_verdict(0.60, 0.58, 5, 5) == "falls"
    assert confirmed_verdict(0.60, 0.58, 4, 5) == "fragile"  # a replicate unfaithful: no optimum by the map's rule
    assert confirmed_verdict(0.60, 0.61, 5, 5) == "rises"  # the single run's saving was its start phase's
    assert confirmed_verdict(0.60, np.nan, 0, 5) == "rises"  # no replicate faithful: nothing cheaper shown


def test_the_reports_section_past_the_edges_names_a_gait_that_may_take_a_speed():
    from pipeline.report import gaitmap as report

    # at 1.0 m/s the pronk (0.999) is the map's cheapest; the bound (1.0) on its stride's floor is faithful past
    # it at 0.116 s, 3 % cheaper, and its replicates confirm 0.97 (0.96-0.98), all faithful: it may take 1.0 m/s
    optima = optima_table().assign(
        cot_low=lambda t: t["cot"] - 0.01, cot_high=lambda t: t["cot"] + 0.01, stride_ticks=150
    )
    optima.loc[(optima["gait"] == "bound") & (optima["speed"] == 1.0), "stride_ticks"] = 70
    base = {
        "gait": "bound",
        "speed": 1.0,
        "parameter": "stride_ticks",
        "side": "low",
        "bound": 70,
        "reference_cot": 1.0,
        "verdict": "falls",
    }
    past = pd.DataFrame(
        [
            base
            | {
                "value": 58,
                "status": "faithful",
                "cot": 0.97,
                "change_pct": -3.0,
                "confirmed_mean": 0.97,
                "confirmed_low": 0.96,
                "confirmed_high": 0.98,
                "faithful_replicates": 5,
                "replicates": 5,
            },
            base | {"value": 46, "status": "failed", "cot": np.nan, "change_pct": np.nan},
            {
                "gait": "pronk",
                "speed": 0.5,
                "parameter": "duty_factor",
                "side": "low",
                "bound": 0.2,
                "reference_cot": 0.8,
                "verdict": "closed",
                "value": 0.17,
                "status": "unfaithful",
                "cot": 0.7,
                "change_pct": -12.5,
            },
        ]
    )
    text = "\n".join(report.past_edges(past, optima, 0.002, GaitMapDesign()))
    assert "Of 2 edges: 1 closed, 0 rise, 1 fall, 0 cheaper but not robust, 0 at a limit." in text
    assert "| bound | 1 | T low | 0.140 s | 0.140 s | 0.116 s faithful -3.0 %; 0.092 s failed | falls: cheaper" in text
    assert "0.116 s: 0.970 (0.960-0.980), 5/5 faithful, against 1.000 (0.990-1.010)" in text
    changes = "Where the cheapest gait may change (a robust point past the box): 1 m/s: the bound past its T bound"
    assert changes + " (0.970, 5/5 faithful) under the pronk's 0.999." in text
    assert "| pronk | 0.5 | γ low | 0.30 | 0.20 | 0.17 unfaithful | closed: no faithful run past it | — |" in text
    # with a replicate unfaithful the point is not robust and takes no speed, but is named as a hint
    fragile = past.assign(
        faithful_replicates=np.where(past["value"] == 58, 4, np.nan),
        verdict=np.where(past["gait"] == "bound", "fragile", past["verdict"]),
    )
    text = "\n".join(report.past_edges(fragile, optima, 0.002, GaitMapDesign()))
    assert "may change" not in text and "No robust point past an edge undercuts the cheapest gait" in text
    assert (
        "Not robust, but cheaper than the speed's cheapest gait: 1 m/s: the bound past its T bound (0.970, 4/5" in text
    )
    assert "| falls" not in text and "cheaper past it, not robust" in text


# --- the map on the realistic robot: measures, plants, selection, local optimality ------------------------


def test_the_maps_study_is_on_its_plant_with_its_clearance_for_every_gait():
    import dataclasses

    from pipeline.study.config import StudyConfig

    study = StudyConfig()
    at = study.gait_map_study(1.0)
    assert at.actuator == study.actuator  # the realistic plant: the study's own actuator
    swing = at.controller.swing
    assert (
        swing.step_height == study.gait_map.clearance and swing.step_acceleration is None and swing.step_speed is None
    )
    ideal = study.gait_map_study(1.0, "ideal")
    assert ideal.actuator == study.ideal_plant.actuator and ideal.controller == at.controller
    own = dataclasses.replace(study, gait_map=dataclasses.replace(study.gait_map, clearance=None, plant="ideal"))
    assert own.gait_map_study(1.0).controller == study.controller and own.gait_map_study(1.0).actuator == ideal.actuator
    # every gait's swing steps the same height whatever its swing time (the policy's point)
    from controller.swing import step_height

    for swing_time in (0.06, 0.12, 0.4):
        assert step_height(swing.step_height, 0.0, 0.0, swing_time) == study.gait_map.clearance


def test_a_runs_median_under_a_measure_is_over_its_valid_strides():
    from pipeline.optimise.gaits import run_medians

    runs = pd.DataFrame({"run": ["a", "b", "c"], "median_cot": [2.0, 5.0, np.nan]})
    strides = pd.DataFrame(
        {
            "run": ["a"] * 4 + ["b"] * 3,
            "valid": [1, 1, 1, 0, 1, 1, 1],
            "cot": [1.0, 2.0, 3.0, 99.0, 4.0, 5.0, 6.0],
            "cot_electrical": [0.5, 0.7, 0.6, 99.0, 1.0, 3.0, 2.0],
        }
    )
    np.testing.assert_array_equal(run_medians(runs, strides, "cot"), [2.0, 5.0, np.nan])  # aggregate's median_cot
    np.testing.assert_array_equal(run_medians(runs, strides, "cot_electrical"), [0.6, 2.0, np.nan])
    with pytest.raises(ValueError, match="measure must be one of cot, cot_positive, cot_electrical"):
        run_medians(runs, strides, "cot_heat")


def test_an_optimums_neighbours_step_each_parameter_both_ways_within_what_the_gait_can_be():
    from pipeline.optimise.gaitmap import neighbours

    design = GaitMapDesign()
    near = neighbours({"duty_factor": 0.3, "phase_shift": 0.5, "stride_ticks": 110}, "bound", design, 0.002)
    assert [(n, side) for n, side, _ in near] == [
        (n, s) for n in ("duty_factor", "phase_shift", "stride_ticks") for s in "-+"
    ]
    got = {(n, side): p[n] for n, side, p in near}
    assert got[("duty_factor", "-")] == pytest.approx(0.27) and got[("phase_shift", "+")] == pytest.approx(0.53)
    assert (got[("stride_ticks", "-")], got[("stride_ticks", "+")]) == (106, 114)  # 4 % of 110 ticks: 4
    # a short stride still moves by a tick; a walk's duty factor stays above 0.5
    short = neighbours({"duty_factor": 0.2, "stride_ticks": 12}, "pronk", design, 0.002)
    assert {p["stride_ticks"] for n, _, p in short if n == "stride_ticks"} <= {11, 13} or not short
    walk = neighbours({"duty_factor": 0.52, "lead": 0.25, "stride_ticks": 200}, "walk", design, 0.002)
    assert [p["duty_factor"] for n, _, p in walk if n == "duty_factor"] == [pytest.approx(0.55)]


def test_an_optimum_holds_unless_a_faithful_neighbour_is_cheaper_by_more_than_its_half_width():
    from pipeline.optimise.gaitmap import local_verdict

    table = pd.DataFrame({"status": ["faithful", "unfaithful", "faithful"], "cot": [1.02, 0.50, 0.985]})
    # the unfaithful run at 0.50 does not count; 0.985 is 1.5 % below the reference
    assert local_verdict(1.0, 0.02, table) == "holds"
    assert local_verdict(1.0, 0.01, table) == "cheaper neighbour"
    assert local_verdict(1.0, 0.0, table.iloc[[0, 1]]) == "holds"
    assert local_verdict(1.0, 0.0, table.iloc[[1]]) == "holds"  # no faithful neighbour


def model_optima() -> pd.DataFrame:
    """Two gaits at two speeds under the models: at 1.0 m/s the trot wins under every model, apart on the
    realistic plant; at 2.0 m/s the bound wins on the realistic plant and the trot on the ideal one."""
    rows = []
    values = {  # (gait, speed) -> {plant: (mean, half)}
        ("trot", 1.0): {"realistic": (1.0, 0.02), "ideal": (0.6, 0.05)},
        ("bound", 1.0): {"realistic": (1.2, 0.02), "ideal": (0.62, 0.05)},
        ("trot", 2.0): {"realistic": (1.3, 0.02), "ideal": (0.5, 0.01)},
        ("bound", 2.0): {"realistic": (1.1, 0.02), "ideal": (0.7, 0.01)},
    }
    for (g, v), by in values.items():
        row = {"gait": g, "speed": v, "robust": True}
        for plant, (mean, half) in by.items():
            for m in ("cot", "cot_positive", "cot_electrical"):
                row |= {f"{m}_{plant}": mean, f"{m}_{plant}_low": mean - half, f"{m}_{plant}_high": mean + half}
            row[f"robust_{plant}"] = True
        row |= {"cot": row["cot_electrical_realistic"], "cot_low": row["cot_electrical_realistic_low"]}
        row["cot_high"] = row["cot_electrical_realistic_high"]
        rows.append(row)
    return pd.DataFrame(rows)


def test_the_verdict_per_speed_says_whether_every_model_has_the_same_winner():
    from pipeline.analysis.energetics import SHORT
    from pipeline.optimise.gaitmap import model_verdicts, verdict_line

    verdicts = model_verdicts(model_optima())
    assert len(verdicts) == 2 * 6
    at1 = verdicts[verdicts["speed"] == 1.0]
    assert set(at1["gait"]) == {"trot"}
    # apart on the realistic plant (0.98-1.02 below 1.18-1.22), not on the ideal (0.55-0.65 against 0.57-0.67)
    assert at1.groupby("plant")["apart"].all().to_dict() == {"ideal": False, "realistic": True}
    assert verdict_line(verdicts, 1.0, SHORT) == "the trot under every model (6), apart from the runner-up under 3"
    line = verdict_line(verdicts, 2.0, SHORT)
    assert line.startswith("the winner depends on the model: ")
    assert (
        "eq. 3 on the realistic plant, positive work on the realistic plant, electrical on the realistic plant: bound"
        in line
    )
    assert line.endswith(
        "eq. 3 on the ideal plant, positive work on the ideal plant, electrical on the ideal plant: trot"
    )
    assert verdict_line(verdicts, 3.0, SHORT) == "no gait robust under any model"


def test_a_gait_unfaithful_on_one_plant_does_not_win_there():
    from pipeline.optimise.gaitmap import model_verdicts

    optima = model_optima()
    optima.loc[(optima["gait"] == "trot") & (optima["speed"] == 2.0), "robust_ideal"] = False
    v = model_verdicts(optima)
    won = v[(v["speed"] == 2.0) & (v["plant"] == "ideal")]
    assert set(won["gait"]) == {"bound"} and won["runner_up"].isna().all()


def test_the_report_has_the_models_and_the_local_check(tmp_path):
    from pipeline.report import gaitmap as report

    optima = model_optima().assign(
        duty_factor=0.3, phase_shift=0.5, stride_duration=0.3, stride_frequency=1 / 0.3, stride_ticks=150,
        faithful_replicates=5, replicates=5, trials=30, feasible_trials=20, runs_to_1pct=12, search_s=50.0,
        trial_rank=[1, 2, 1, 1], winner_trial_cot=[0.99, 1.15, 1.25, 1.08],
    )  # fmt: skip
    local = pd.DataFrame(
        [
            {"gait": "trot", "speed": 1.0, "parameter": "duty_factor", "side": "-", "status": "faithful",
             "cot": 0.95, "reference": 1.0, "half_width": 0.02, "change_pct": -5.0, "reproduces": True,
             "verdict": "cheaper neighbour"},
            {"gait": "bound", "speed": 1.0, "parameter": "stride_ticks", "side": "+", "status": "faithful",
             "cot": 1.25, "reference": 1.2, "half_width": 0.02, "change_pct": 4.2, "reproduces": True,
             "verdict": "holds"},
        ]
    )  # fmt: skip
    sweep = pd.DataFrame(columns=["speed", "status", "median_cot", "duty_factor", "phase_shift", "stride_duration"])
    text = report.report(optima, pd.DataFrame(), sweep, GaitMapDesign(), local=local)
    assert "# The gait map (electrical COT, realistic plant)" in text
    assert "| 1 | **trot** 1.000 (0.980-1.020); bound 1.200 (1.180-1.220); apart |" in text
    assert "the trot under every model (6), apart from the runner-up under 3 |" in text
    assert "Of 4 optima, 1 are not the search's best single trial" in text
    assert "2 of 2 fresh runs reproduce the recorded run's value exactly; 1 of 2 optima hold" in text
    assert "- trot at 1 m/s: γ - is 5.0 % cheaper (half-width 2.0 %)" in text
    m = report.metrics(optima, sweep, local=local)
    assert m["local"] == {"optima": 2, "hold": 1, "reproduce": 2} and m["trials_per_search"] == {
        "trot": 30,
        "bound": 30,
    }
    assert m["verdicts"]["2"].startswith("the winner depends on the model")


def test_the_search_noise_is_the_spread_of_the_seeds_robust_optima():
    from pipeline.optimise.gaitmap import noise_spread

    noise = pd.DataFrame(
        {
            "gait": ["bound"] * 3 + ["trot"] * 3,
            "speed": [1.0] * 6,
            "seed": [0, 1, 2] * 2,
            "cot": [1.00, 1.05, 1.02, 0.9, np.nan, 0.95],
            "robust": [True, True, True, True, False, False],
        }
    )
    s = noise_spread(noise).set_index("gait")
    assert s.loc["bound", "spread"] == pytest.approx(0.05) and s.loc["bound", "robust"] == 3
    assert s.loc["trot", "robust"] == 1 and np.isnan(s.loc["trot", "spread"])  # one robust seed: no spread


def test_a_level_hip_is_eq2_without_its_dip():
    from controller.stance import slip_height
    from pipeline.optimise.gaitmap import level_hip
    from pipeline.study.config import StudyConfig

    study = StudyConfig()
    level = level_hip(study).controller.slip
    assert (level.a3, level.a4) == (study.controller.slip.a3, study.controller.slip.a4)
    for s in (0.0, 0.3, 0.5, 0.9):
        z, zd = slip_height(s * 0.1, 0.1, 1.5, level.a1, level.a2, level.a3, level.a4)
        assert z == pytest.approx(level.a3 - level.a4 * 1.5) and zd == 0.0


def test_the_hip_check_says_whether_the_two_cheapest_keep_their_order(monkeypatch, tmp_path):
    import dataclasses

    import pipeline.optimise.gaitmap as gm
    from pipeline.study.config import StudyConfig

    study = StudyConfig()
    study = dataclasses.replace(study, gait_map=dataclasses.replace(study.gait_map, gaits=("bound", "trot", "pace")))
    # under the level hips: at 1.0 m/s the trot (cheapest) stays cheaper; at 2.0 it becomes dearer than the bound
    level = {(1.0, "trot"): 0.95, (1.0, "bound"): 1.3, (2.0, "trot"): 1.4, (2.0, "bound"): 1.2}

    def confirm(at, speed, gait, points, out, workers):
        assert at.controller.slip.a1 == 0.0 and at.controller.slip.a2 == 0.0
        c = level[(speed, gait)]
        return pd.DataFrame([{"mean": c, "low": c - 0.01, "high": c + 0.01, "faithful_replicates": 5, "replicates": 5}])

    monkeypatch.setattr(gm, "confirm", confirm)
    optima = pd.DataFrame(
        [
            {"gait": g, "speed": v, "cot": c, "robust": True, "duty_factor": 0.3, "phase_shift": 0.5, "lead": np.nan,
             "stride_ticks": 150}
            for (v, g), c in {(1.0, "trot"): 1.0, (1.0, "bound"): 1.2, (1.0, "pace"): 1.5, (2.0, "trot"): 1.1,
                              (2.0, "bound"): 1.15}.items()
        ]
    )  # fmt: skip
    table = gm.hip_check(study, optima, tmp_path, 2, say=lambda _: None)
    assert list(zip(table["speed"], table["gait"], table["rank"], strict=True)) == [
        (1.0, "trot", 1), (1.0, "bound", 2), (2.0, "trot", 1), (2.0, "bound", 2)
    ]  # fmt: skip
    assert table.groupby("speed")["holds"].first().to_dict() == {1.0: True, 2.0: False}
    from pipeline.report import gaitmap as report

    text = "\n".join(report.hips_section(table))
    assert "the order holds at 1 of 2 speeds" in text and "| 2 | trot | 1.100 | 1.400 (1.390-1.410) | flips |" in text


def test_the_descent_walks_the_grid_to_the_faithful_minimum_and_stops():
    """``descend`` on a constructed bowl over (gamma, T ticks) with its minimum at (0.40, 120): from (0.31,
    105) on steps of 0.03 and 4 % it reaches a point no neighbour improves; an unfaithful region it never
    enters; a cap on the moves holds."""
    from pipeline.optimise.gaitmap import descend, neighbours

    design = GaitMapDesign()

    def bowl(p):
        return (p["duty_factor"] - 0.40) ** 2 + ((p["stride_ticks"] - 120) / 100) ** 2

    def evaluate(points):
        return [("unfaithful" if p["duty_factor"] > 0.395 else "faithful", bowl(p)) for p in points]

    def steps_of(p):
        return [q for *_, q in neighbours(p, "pronk", design, 0.002)]

    start = {"duty_factor": 0.31, "stride_ticks": 105}
    end, value, moves, runs = descend(start, bowl(start), evaluate, steps_of, 50)
    assert end["duty_factor"] == pytest.approx(0.37) and abs(end["stride_ticks"] - 120) <= 5  # 0.40 unfaithful
    assert value == pytest.approx(bowl(end)) and moves >= 3 and runs == 4 * (moves + 1)
    assert all(v >= value for s, v in evaluate(steps_of(end)) if s == "faithful")  # a local minimum
    capped, _, m, _ = descend(start, bowl(start), evaluate, steps_of, 1)
    assert m == 1 and capped != start
    # a start no neighbour improves stays put
    assert descend(end, value, evaluate, steps_of, 50)[2] == 0


def test_single_runs_of_the_map_are_screens_and_its_replicates_record_the_full_protocol():
    from pipeline.optimise.gaits import point_specs, prune_rule, study_name
    from pipeline.study.config import study_from_config
    from pipeline.study.params import composed

    study = study_from_config(composed(["gait_map.screen_strides=10"])).gait_map_study(1.5)
    full, screen = study.protocol.record_strides, study.gait_map.screen_strides
    assert screen == 10 < full
    points = [{"duty_factor": 0.3, "phase_shift": 0.5, "stride_ticks": 150}]
    (single,) = point_specs(study, 1.5, "bound", points)
    replicates = point_specs(study, 1.5, "bound", points, replicates=True)
    assert single.protocol.record_strides == screen
    assert len(replicates) == study.replicates.count and {r.protocol.record_strides for r in replicates} == {full}
    # the screen changes nothing else of the run: the same spec as the full run but for its recorded strides
    assert dataclasses.replace(single, protocol=replicates[0].protocol) == replicates[0]
    # the pruning counts the screen's strides, and a search of another screen is another study
    assert prune_rule(study).record_strides == screen
    unscreened = dataclasses.replace(study, gait_map=dataclasses.replace(study.gait_map, screen_strides=None))
    (whole,) = point_specs(unscreened, 1.5, "bound", points)
    assert whole.protocol.record_strides == full and prune_rule(unscreened).record_strides == full
    assert study_name("bound", study, 1.5, 0) != study_name("bound", unscreened, 1.5, 0)


def test_the_screen_check_compares_a_run_s_first_strides_with_all_of_them():
    from pipeline.optimise.gaitmap import screen_summary
    from pipeline.optimise.gaits import screen_check
    from pipeline.study.config import study_from_config
    from pipeline.study.params import composed

    study = study_from_config(composed(["gait_map.screen_strides=10"])).gait_map_study(1.5)
    n, full = study.gait_map.screen_strides, study.protocol.record_strides
    # a run whose strides cost 1.0 for the screen's first n (one of them invalid, at 9.0) and 2.0 after
    values = [1.0] * n + [2.0] * (full - n)
    values[1] = 9.0
    strides = pd.DataFrame(
        {"run": "a", "stride": np.arange(full), "valid": [i != 1 for i in range(full)], "cot_electrical": values}
    )
    run = pd.Series({"run": "a", "status": "faithful"})
    got = screen_check(study, run, strides.sample(frac=1.0, random_state=0))  # the rows' order does not matter
    assert got["screen_value"] == 1.0
    assert got["full_value"] == float(np.median([v for i, v in enumerate(values) if i != 1]))
    assert np.isnan(screen_check(study, run.replace("faithful", "unfaithful"), strides)["screen_value"])
    unscreened = dataclasses.replace(study, gait_map=dataclasses.replace(study.gait_map, screen_strides=None))
    assert np.isnan(screen_check(unscreened, run, strides)["screen_value"])  # nothing screened, nothing to check
    # over candidates: the largest deviation, and whether the screen orders them as the full runs do
    table = pd.DataFrame({"screen_value": [1.0, 1.1, 1.2], "full_value": [1.0, 1.0, 1.25]})
    summary = screen_summary(table)
    assert summary["screen_max_dev_pct"] == pytest.approx(10.0)
    assert summary["screen_order_holds"] is True  # 1.0 < 1.1 < 1.2 and 1.0 <= 1.0 < 1.25 (ties by position)
    assert screen_summary(table.assign(full_value=[1.3, 1.0, 1.25]))["screen_order_holds"] is False
    assert screen_summary(table.iloc[:1])["screen_order_holds"] is None


def test_the_anchor_s_pronk_is_set_beside_the_map_s_pronk_on_ideal_torque_sources():
    from pipeline.report.anchor import ANCHOR_COT
    from pipeline.report.gaitmap import anchor_gaits_lines

    optima = pd.DataFrame(
        [
            dict(gait="pronk", speed=0.5, cot_ideal=0.92),
            dict(gait="pronk", speed=0.75, cot_ideal=0.80),  # a speed the anchor's grid does not have
            dict(gait="pronk", speed=1.5, cot_ideal=np.nan),  # searched, no faithful optimum
            dict(gait="bound", speed=0.5, cot_ideal=0.60),  # the two-flight bound has its own table
        ]
    )
    lines = anchor_gaits_lines(optima)
    a = ANCHOR_COT["pronk"]
    assert f"| pronk | 0.5 | 0.920 | {a[0.5]:.3f} | {0.92 / a[0.5]:.2f} |" in lines
    assert f"| pronk | 1.5 | — | {a[1.5]:.3f} | — |" in lines  # searched, without an optimum
    assert not any(line.startswith("| pronk | 1 |") for line in lines)  # a speed the map did not search
    assert not any(line.startswith("| bound") or line.startswith("| bound_no_flight") for line in lines)
    assert anchor_gaits_lines(optima.drop(columns="cot_ideal")) == []  # not run on ideal torque sources
