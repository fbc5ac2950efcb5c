"""Figures that show the data: every box Fig. 3 draws has a visible width in pixels (from the figure's
artists)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.report.figures import figure3

DEFAULTS = {"duty_factor": 0.22, "phase_shift": 0.5, "stride_duration": 0.22}


def constructed():
    runs, strides = [], []
    rng = np.random.default_rng(0)
    grid = {
        "duty_factor": np.arange(0.14, 0.72, 0.02),
        "phase_shift": np.arange(0.30, 0.72, 0.02),
        "stride_duration": np.arange(0.14, 0.42, 0.02),
    }
    for speed in (0.5, 1.5):
        for param, values in grid.items():
            for v in values:
                gait = {**DEFAULTS, param: round(float(v), 3)}
                name = f"v{speed}_{param}_{v:.2f}"
                status = "failed" if v > values[-3] else ("unfaithful" if v > values[-6] else "faithful")
                runs.append({"run": name, "speed": speed, **gait, "status": status, "median_cot": 1.5})
                if status != "failed":
                    for _ in range(30):
                        strides.append({"run": name, "valid": True, "cot": 1.5 + 0.01 * rng.normal()})
    return pd.DataFrame(runs), pd.DataFrame(strides)


def test_every_box_is_visible(tmp_path):
    runs, strides = constructed()
    boxes = figure3(runs, strides, tmp_path / "fig3.png", DEFAULTS)
    from pipeline.analysis.sweeps import varied

    labelled = runs.assign(param=varied(runs, DEFAULTS))
    ok = labelled[labelled["status"] == "faithful"]
    expected = sum(((ok["speed"] == v) & ok["param"].isin([p, "default"])).sum() for v in (0.5, 1.5) for p in DEFAULTS)
    assert len(boxes) == expected  # a box per faithful run of each row (the default gait on every row)
    for box in boxes:
        extent = box.get_path().get_extents(box.get_transform())  # display coordinates, pixels
        assert extent.width > 3, f"a box {extent.width:.2f} px wide"
    assert (tmp_path / "fig3.png").stat().st_size > 20_000
