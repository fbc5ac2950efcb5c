"""Configuration: from the composed Hydra/OmegaConf config (``conf/``, or ``params.yaml``) to a validated
``RunSpec``, with errors that name the parameter, the allowed values and what was given.

Every section maps onto a dataclass of the code (``ControllerParams``, ``ProtocolSettings``, ...): a key
the dataclass does not have is an error (a typo is never silently ignored), a missing key takes the
dataclass default, and the dataclasses' own checks run with the parameter's full name in the message.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Mapping
from typing import Any

from omegaconf import DictConfig, OmegaConf

from controller.bounding import ControllerParams
from controller.gait import BoundingGait, GaitParameterError
from controller.protocol import FailureCriteria, ProtocolSettings
from pipeline.energetics import EnergySettings
from pipeline.plant import ActuatorSettings
from pipeline.simulate import RunSpec, SimSettings
from robot.constants import MODEL_NAME
from robot.model import SCENES, ContactSettings

#: Allowed ranges of the study's parameters: (low, high, inclusive?) with units.
SPEED_RANGE = (0.0, 4.0)  # m/s, exclusive low
DUTY_RANGE = (0.0, 1.0)  # exclusive
PHASE_RANGE = (0.0, 1.0)  # exclusive
STRIDE_RANGE = (0.05, 2.0)  # s


class ConfigError(ValueError):
    """A configuration value that is unknown, of the wrong type or out of range."""


def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _coerce(value: Any, hint: Any, path: str) -> Any:
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if value is None:
            return None
        return _coerce(value, args[0], path)
    if dataclasses.is_dataclass(hint):
        return from_mapping(hint, value, path)
    if origin is tuple:
        args = typing.get_args(hint)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{path} must be a list of {len(args)} numbers, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0], f"{path}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(f"{path} must have {len(args)} values, got {len(value)}: {list(value)!r}")
        return tuple(_coerce(v, a, f"{path}[{i}]") for i, (v, a) in enumerate(zip(value, args, strict=True)))
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path} must be true or false, got {value!r}")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path} must be an integer, got {value!r}")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{path} must be a number, got {value!r}")
        if not math.isfinite(float(value)):
            raise ConfigError(f"{path} must be finite, got {value!r}")
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path} must be a string, got {value!r}")
        return value
    return value


def from_mapping(cls: type, mapping: Any, path: str) -> Any:
    """Instance of dataclass ``cls`` from ``mapping`` (keys checked, values typed); ``path`` names the
    section in messages (e.g. ``controller.qp``)."""
    if mapping is None:
        mapping = {}
    if isinstance(mapping, DictConfig):
        mapping = OmegaConf.to_container(mapping, resolve=True)
    if not isinstance(mapping, Mapping):
        raise ConfigError(f"{path} must be a mapping of parameters, got {mapping!r}")
    hints = _hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(mapping) - set(names))
    if unknown:
        raise ConfigError(f"unknown parameter {path}.{unknown[0]}; {path} has: {', '.join(names)}")
    kwargs = {k: _coerce(v, hints[k], f"{path}.{k}") for k, v in mapping.items()}
    try:
        return cls(**kwargs)
    except (ValueError, TypeError) as err:
        raise ConfigError(f"{path}: {err}") from None


def _check_range(path: str, value: float, low: float, high: float, unit: str, low_open: bool = True) -> None:
    ok = (value > low if low_open else value >= low) and value < high
    if not ok:
        bracket = "(" if low_open else "["
        units = f" {unit}" if unit else ""
        raise ConfigError(f"{path} must be in {bracket}{low:g}, {high:g}){units}, got {value:g}")


def gait_from(mapping: Any, path: str) -> BoundingGait:
    g = dict(OmegaConf.to_container(mapping, resolve=True) if isinstance(mapping, DictConfig) else mapping or {})
    allowed = ("duty_factor", "phase_shift", "stride_duration")
    unknown = sorted(set(g) - set(allowed))
    if unknown:
        raise ConfigError(f"unknown parameter {path}.{unknown[0]}; {path} has: {', '.join(allowed)}")
    missing = [k for k in allowed if k not in g]
    if missing:
        raise ConfigError(f"{path}.{missing[0]} is missing")
    for key in allowed:
        g[key] = _coerce(g[key], float, f"{path}.{key}")
    _check_range(f"{path}.duty_factor", g["duty_factor"], *DUTY_RANGE, "")
    _check_range(f"{path}.phase_shift", g["phase_shift"], *PHASE_RANGE, "")
    _check_range(f"{path}.stride_duration", g["stride_duration"], *STRIDE_RANGE, "s", low_open=False)
    try:
        return BoundingGait(**g)
    except GaitParameterError as err:
        raise ConfigError(f"{path}: {err}") from None


def energy_settings_from_config(cfg: Any) -> EnergySettings:
    if not isinstance(cfg, DictConfig):
        cfg = OmegaConf.create(cfg)
    return from_mapping(EnergySettings, cfg.get("energetics"), "energetics")


def sweep_specs_from_config(cfg: Any) -> list[RunSpec]:
    """The one-at-a-time design of ``cfg.sweep`` around the configuration's gait, every value checked."""
    if not isinstance(cfg, DictConfig):
        cfg = OmegaConf.create(cfg)
    base = spec_from_config(cfg)
    sweep = cfg.get("sweep")
    if sweep is None:
        raise ConfigError("sweep is missing (choose one: sweep=paper or sweep=tiny)")
    speeds = [_coerce(v, float, f"sweep.speeds[{i}]") for i, v in enumerate(sweep.speeds)]
    for i, v in enumerate(speeds):
        _check_range(f"sweep.speeds[{i}]", v, *SPEED_RANGE, "m/s")
    grids = {}
    for param in ("duty_factor", "phase_shift", "stride_duration"):
        g = sweep.get(param)
        if g is None:
            continue
        start, stop, step = (_coerce(g.get(k), float, f"sweep.{param}.{k}") for k in ("start", "stop", "step"))
        if step <= 0 or stop < start:
            raise ConfigError(f"sweep.{param} needs start <= stop and step > 0, got {start}, {stop}, {step}")
        n = round((stop - start) / step)
        grids[param] = [round(start + step * i, 6) for i in range(n + 1)]
    specs = []
    for v in speeds:
        for param, values in grids.items():
            for x in values:
                g = {**dataclasses.asdict(base.gait), param: x}
                gait = gait_from(g, f"sweep.{param} value {x}")
                try:
                    gait.periodic(base.sim.control_dt)
                except GaitParameterError as err:
                    raise ConfigError(f"sweep.{param}: {err}") from None
                specs.append(dataclasses.replace(base, speed=v, gait=gait))
    return specs


def spec_from_config(cfg: Any) -> RunSpec:
    """The validated ``RunSpec`` of a composed configuration (Hydra's cfg or params.yaml)."""
    if not isinstance(cfg, DictConfig):
        cfg = OmegaConf.create(cfg)
    known = {
        "speed",
        "gait",
        "controller",
        "sim",
        "scene",
        "protocol",
        "robot",
        "run",
        "sweep",
        "actuator",
        "energetics",
        "treadmill",
    }
    unknown = sorted(set(cfg.keys()) - known)
    if unknown:
        raise ConfigError(f"unknown parameter {unknown[0]}; the configuration has: {', '.join(sorted(known))}")
    if "speed" not in cfg:
        raise ConfigError("speed is missing")
    speed = _coerce(cfg.speed, float, "speed")
    _check_range("speed", speed, *SPEED_RANGE, "m/s")

    robot = cfg.get("robot") or {}
    if robot.get("name", MODEL_NAME) != MODEL_NAME:
        raise ConfigError(f"robot.name must be {MODEL_NAME!r} (the only model in robot/), got {robot.get('name')!r}")

    protocol_cfg = dict(OmegaConf.to_container(cfg.get("protocol") or OmegaConf.create({}), resolve=True))
    ramp_gait = protocol_cfg.pop("ramp_gait", None)
    failure = protocol_cfg.pop("failure", None)
    scene_cfg = dict(OmegaConf.to_container(cfg.get("scene") or OmegaConf.create({}), resolve=True))
    scene_name = scene_cfg.pop("name", "flat")
    if scene_name not in SCENES:
        raise ConfigError(f"scene.name must be one of {list(SCENES)}, got {scene_name!r}")
    contact = scene_cfg.pop("contact", None)
    belt_speed = _coerce(scene_cfg.pop("belt_speed", 0.0), float, "scene.belt_speed")
    if scene_cfg:
        raise ConfigError(f"unknown parameter scene.{sorted(scene_cfg)[0]}; scene has: name, belt_speed, contact")
    if belt_speed < 0 or belt_speed > 4.0 or (belt_speed and scene_name != "treadmill"):
        raise ConfigError(f"scene.belt_speed must be in [0, 4) m/s and needs scene=treadmill, got {belt_speed}")

    sim = from_mapping(
        SimSettings,
        {
            **(OmegaConf.to_container(cfg.sim, resolve=True) if "sim" in cfg else {}),
            "scene": scene_name,
            "belt_speed": belt_speed,
        },
        "sim",
    )
    if not 0.0 < sim.timestep <= 0.0005:
        raise ConfigError(f"sim.timestep must be in (0, 0.0005] s, got {sim.timestep}")
    ratio = sim.control_dt / sim.timestep
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise ConfigError(
            f"sim.control_dt must be a whole number of sim.timestep ({sim.timestep} s), got {sim.control_dt}"
        )
    if sim.latency_ticks < 0 or sim.latency_ticks > 10:
        raise ConfigError(f"sim.latency_ticks must be in [0, 10], got {sim.latency_ticks}")

    gait = gait_from(cfg.get("gait"), "gait")
    ramp = gait_from(ramp_gait, "protocol.ramp_gait") if ramp_gait is not None else gait
    for path, g in (("gait", gait), ("protocol.ramp_gait", ramp)):
        try:
            g.periodic(sim.control_dt)
        except GaitParameterError as err:
            raise ConfigError(f"{path}: {err}") from None
    protocol = from_mapping(ProtocolSettings, protocol_cfg, "protocol")
    if protocol.record_strides < 1:
        raise ConfigError(f"protocol.record_strides must be >= 1, got {protocol.record_strides}")
    return RunSpec(
        speed=speed,
        gait=gait,
        default_gait=ramp,
        controller=from_mapping(ControllerParams, cfg.get("controller"), "controller"),
        protocol=protocol,
        failure=from_mapping(FailureCriteria, failure, "protocol.failure"),
        sim=sim,
        contact=from_mapping(ContactSettings, contact, "scene.contact"),
        actuator=from_mapping(ActuatorSettings, cfg.get("actuator"), "actuator"),
    )
