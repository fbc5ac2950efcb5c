"""Configuration: params.yaml in step with conf/, defaults equal to the code's, bad input rejected with a
message that names the parameter, before anything is simulated."""

from __future__ import annotations

import subprocess
import sys

import pytest
from omegaconf import OmegaConf

from controller.bounding import ControllerParams
from controller.protocol import FailureCriteria, ProtocolSettings
from pipeline.config import ConfigError, spec_from_config
from pipeline.params import ROOT, composed
from pipeline.simulate import DEFAULT_GAIT, RunSpec
from robot.model import ContactSettings


def test_params_yaml_in_step_with_conf():
    assert OmegaConf.to_container(OmegaConf.load(ROOT / "params.yaml")) == composed()


def test_defaults_equal_the_code():
    spec = spec_from_config(composed())
    assert spec.controller == ControllerParams()
    assert spec.protocol == ProtocolSettings()
    assert spec.failure == FailureCriteria()
    assert spec.contact == ContactSettings()
    assert spec.gait == DEFAULT_GAIT and spec.default_gait == DEFAULT_GAIT
    assert spec == RunSpec(speed=0.5)


@pytest.mark.parametrize(
    "overrides, message",
    [
        (["gait.duty_factor=1.2"], "gait.duty_factor must be in \\(0, 1\\), got 1.2"),
        (["speed=-0.5"], "speed must be in \\(0, 4\\) m/s, got -0.5"),
        (["+controller.foo=1"], "unknown parameter controller.foo"),
        (["+bogus=1"], "unknown parameter bogus"),
        (["gait.stride_duration=0.221"], "not a whole number of control ticks"),
        (["controller.qp.alpha=abc"], "controller.qp.alpha must be a number"),
        (["controller.stance_law=magic"], "stance_law must be one of"),
        (["sim.timestep=0.002"], "sim.timestep must be in \\(0, 0.0005\\]"),
        (["gait.phase_shift=0"], "gait.phase_shift must be in \\(0, 1\\)"),
    ],
)
def test_bad_input_is_named(overrides, message):
    with pytest.raises(ConfigError, match=message):
        spec_from_config(composed(overrides))


def test_run_command_rejects_before_simulating(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline.run", "gait.duty_factor=1.2", f"run.out_dir={tmp_path}"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "gait.duty_factor must be in (0, 1)" in proc.stderr
    assert not any(tmp_path.iterdir())
