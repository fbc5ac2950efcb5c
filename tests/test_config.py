"""Configuration: the generated files in step with the code and conf/, the composed defaults equal to the
code's, bad input rejected with a message that names the parameter and its range, before anything is
simulated."""

from __future__ import annotations

import copy
import dataclasses
import subprocess
import sys

import pytest

from controller.bounding import ControllerParams
from pipeline.sim.simulate import RunSpec
from pipeline.study.config import ConfigError, StudyConfig, spec_from_config, study_from_config
from pipeline.study.params import ROOT, composed, stale


def test_generated_files_in_step_with_the_code_and_conf():
    assert stale() == [], "run ./run params"


def test_defaults_equal_the_code():
    """conf/ chooses only what differs from the code, and the code's default run is the study's: the
    composed configuration's run is ``RunSpec()`` (its controller ``ControllerParams``' defaults with
    conf/controller/reference.yaml, the study's preset; the impulse preset is ``ControllerParams``'
    defaults); the ground plant is the A1's actuator (conf/actuator/a1.yaml, the code's defaults), the
    treadmill's the same with the reported torque's noise, the ideal plant's ideal."""
    study = study_from_config(composed())
    assert study.controller.stance_law == "mpc"
    assert study.run_spec() == RunSpec()
    assert study_from_config(composed(["controller=impulse"])).controller == ControllerParams()
    assert study.sweep == StudyConfig().sweep
    assert study.actuator == StudyConfig().actuator == RunSpec().actuator
    assert study.treadmill.actuator == StudyConfig().treadmill.actuator
    assert study.ideal_plant == StudyConfig().ideal_plant and study.ideal_plant.actuator.plant == "ideal torque sources"
    assert study.plant_study("ideal").actuator == study.ideal_plant.actuator
    assert study.paper_law_study().actuator == study.ideal_plant.actuator


@pytest.mark.parametrize(
    "overrides, message",
    [
        (["gait.duty_factor=1.2"], "gait.duty_factor must be in \\(0, 1\\), got 1.2"),
        (["speed=-0.5"], "speed must be in \\(0, 4\\) m/s, got -0.5"),
        (["+controller.foo=1"], "unknown parameter controller.foo; controller has: mass, inertia"),
        (["+bogus=1"], "unknown parameter bogus"),
        (["gait.stride_duration=0.221"], "not a whole number of control ticks"),
        (["controller.qp.alpha=abc"], "controller.qp.alpha must be a number"),
        (["controller.stance_law=magic"], "controller.stance_law must be one of 'impulse', 'authors' or 'mpc'"),
        (["sim.timestep=0.002"], "sim.timestep must be in \\(0, 0.0005\\] s"),
        (["gait.phase_shift=0"], "gait.phase_shift must be in \\(0, 1\\)"),
        (["protocol.transition_strides=0"], "protocol.transition_strides must be in \\[1, 1000\\]"),
        (["protocol.ramp_acceleration=0"], "protocol.ramp_acceleration must be in \\(0, 20\\] m/s\\^2"),
        (["scene.contact.cone=foo"], "scene.contact.cone must be one of 'elliptic' or 'pyramidal'"),
        (["scene.contact.foot_friction=0"], "scene.contact.foot_friction must be in \\(0, 5\\]"),
        (["controller.qp.friction=-0.1"], "controller.qp.friction must be in \\(0, 2\\]"),
        (["sim.contact_threshold=-1"], "sim.contact_threshold must be in \\(0, 1000\\] N"),
        (["protocol.stand_time=-1"], "protocol.stand_time must be in \\[0, 60\\] s"),
        (["scene.contact.impratio=0"], "scene.contact.impratio must be in \\[1, 1000\\]"),
        (["protocol.record_strides=2.5"], "protocol.record_strides must be an integer"),
        (["speed=true"], "speed must be a number"),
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


# --- the general rule: every number of the schema has a physical range, and every range is enforced -----


def _numeric_leaves(obj, prefix=()):
    """(path, pydantic FieldInfo or None, python type) of every number of the configuration section
    ``obj`` (an instance: its values give the tuples' lengths), tuple elements included (path items:
    field names and tuple indices)."""
    import typing

    hints = typing.get_type_hints(type(obj), include_extras=True)
    for f in dataclasses.fields(obj):
        yield from _leaves_of(hints[f.name], getattr(obj, f.name), prefix + (f.name,))


def _leaves_of(hint, value, path):
    import typing

    from robot.schema import _annotated, _strip_optional

    base, info = _annotated(hint)
    base = _strip_optional(base)
    if dataclasses.is_dataclass(base):
        if value is not None:
            yield from _numeric_leaves(value, path)
    elif typing.get_origin(base) is tuple:
        args = typing.get_args(base)
        items = [args[0]] * len(value or ()) if len(args) == 2 and args[1] is Ellipsis else list(args)
        for k, (item, v) in enumerate(zip(items, value or (), strict=False)):
            yield from _leaves_of(item, v, path + (k,))
    elif base in (int, float):
        yield path, info, base


def _bounds(info) -> dict:
    return {
        k: getattr(m, k)
        for m in (info.metadata if info else [])
        for k in ("gt", "ge", "lt", "le")
        if getattr(m, k, None) is not None
    }


#: the composed default, once (composing conf/ takes Hydra most of a second; each case edits a copy)
COMPOSED = composed()
NUMBERS = list(_numeric_leaves(study_from_config(COMPOSED)))


def test_every_number_of_the_schema_has_a_range():
    assert len(NUMBERS) > 150
    unbounded = [".".join(map(str, p)) for p, info, _ in NUMBERS if not _bounds(info)]
    assert unbounded == []


def _set(data: dict, path: tuple, value) -> None:
    for key in path[:-1]:
        data = data[key]
    data[path[-1]] = value


def _past(bounds: dict, kind: type) -> list:
    """Values just outside each bound."""
    step = 1 if kind is int else None
    out = []
    for k, b in bounds.items():
        d = step or 1e-6 * max(1.0, abs(b))
        out.append({"gt": b, "ge": b - d, "lt": b, "le": b + d}[k])
    return out


@pytest.mark.parametrize("path, info, kind", NUMBERS, ids=[".".join(map(str, p)) for p, _, _ in NUMBERS])
def test_every_range_is_enforced_with_the_parameters_name(path, info, kind):
    name = ".".join(f"[{k}]" if isinstance(k, int) else k for k in path).replace(".[", "[")
    for value in _past(_bounds(info), kind):
        data = copy.deepcopy(COMPOSED)
        _set(data, path, value)
        with pytest.raises(ConfigError) as err:
            study_from_config(data)
        assert name in str(err.value), (name, value, str(err.value))


def test_the_report_stages_read_the_three_gait_parameters(tmp_path):
    """The reports compare runs by gamma, phi and T only: the pattern and the gallop's lead are not a
    parameter a one-at-a-time sweep varies."""
    from omegaconf import OmegaConf

    from pipeline.stages import report_config
    from pipeline.study.params import composed

    path = tmp_path / "params.yaml"
    OmegaConf.save(OmegaConf.create(composed()), path)
    numbers, _ = report_config(str(path))
    assert numbers == {"duty_factor": 0.22, "phase_shift": 0.5, "stride_duration": 0.22}


def test_a_study_of_ones_own_is_conf_composed_with_overrides_and_validated(tmp_path, capsys):
    """``python -m pipeline.study.params --out F key=value ...``: F is the study's configuration with the
    overrides (and nothing else changed), a stage reads it like params.yaml; an unknown key or a value
    out of range is a clear error and writes nothing; params.yaml itself is never written with overrides."""
    from omegaconf import OmegaConf

    from pipeline.study.config import study_from_config
    from pipeline.study.params import composed, main

    out = tmp_path / "mine.yaml"
    main(["--out", str(out), "controller.mpc.period_ticks=8", "speed=1.5"])
    mine = OmegaConf.to_container(OmegaConf.load(out), resolve=True)
    base = composed()
    assert mine["controller"]["mpc"]["period_ticks"] == 8 and mine["speed"] == 1.5
    mine["controller"]["mpc"]["period_ticks"], mine["speed"] = base["controller"]["mpc"]["period_ticks"], base["speed"]
    assert mine == base
    assert study_from_config(OmegaConf.load(out)).controller.mpc.period_ticks == 8
    for bad, says in (("controller.mpc.period_tick=8", "period_tick"), ("controller.mpc.period_ticks=0", "[1, 100]")):
        target = tmp_path / "bad.yaml"
        with pytest.raises(SystemExit) as e:
            main(["--out", str(target), bad])
        assert says in str(e.value) and not target.exists()
    with pytest.raises(SystemExit):  # argparse's error: overrides need an --out of their own
        main(["controller.mpc.period_ticks=8"])
    assert "overrides write a study of one's own" in capsys.readouterr().err
