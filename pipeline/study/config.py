"""The study's configuration: one schema, the code's dataclasses (``robot.schema``), from the composed
Hydra/OmegaConf config (``conf/`` or ``params.yaml``) to validated objects.

``StudyConfig`` mirrors ``params.yaml``: the run's sections (``RunSpec``: speed, gait, controller, sim,
scene, actuator, protocol) plus the study's (robot, sweep, treadmill, energetics, run).  pydantic checks
every value against the type and range its dataclass declares; unknown keys are errors; a missing key
takes the dataclass default.  ``ConfigError`` names the parameter by its full path, its allowed range
and unit, and what was given.
"""

from __future__ import annotations

import dataclasses
from dataclasses import field
from pathlib import Path
from typing import Any, Literal

from omegaconf import DictConfig, OmegaConf
from pydantic import TypeAdapter, ValidationError

from controller.bounding import ControllerParams
from controller.gait import LEAD_LIMITS, Gait
from controller.protocol import ProtocolSettings
from pipeline.analysis.energetics import EnergySettings
from pipeline.analysis.faithful import FaithfulCriteria
from pipeline.analysis.sweeps import GAIT_PARAMETERS
from pipeline.sim.simulate import RunSpec, SimSettings
from pipeline.study.design import Grid, Speed, SweepSpec
from pipeline.study.replicates import ReplicateDesign
from pipeline.study.trajectory import TrajectoryDesign
from robot.actuator import ActuatorSettings
from robot.constants import MODEL_NAME
from robot.model import SceneSettings
from robot.schema import ConfigError, describe, integer, number, section

__all__ = ["ConfigError", "StudyConfig", "spec_from_config", "study_from_config", "sweep_specs_from_config"]


@section
class RobotChoice:
    name: Literal["a1_xacro_gazebo"] = MODEL_NAME  # the only model in robot/ (robot/a1.urdf)


@section
class RunOptions:
    out_dir: str = "data/sim/runs"  # where a run writes its folder
    # the per-tick log kept: true (all phases), "record" (settle and record), false / "none"
    save_log: bool | Literal["all", "record", "none"] = True
    record: bool = False  # also write a Rerun recording of the run (recording.rrd in its folder)
    rerun: bool = False  # simulate again even if the run's folder is complete (else it is read back)

    @property
    def log(self) -> str:
        return "all" if self.save_log is True else ("none" if self.save_log is False else self.save_log)


@section
class TreadmillSpec:
    """The paper's hardware tests (section IV.C) simulated: a treadmill at ``speed``, the gait parameters
    varied one at a time, on the A1's actuator (conf/actuator/a1.yaml) with the noise of the robot's
    reported torque (conf/config.yaml sets it).  Steps of 0.04 (the ground sweep's 0.02 would double the
    cost)."""

    speed: Speed = 0.5
    duty_factor: Grid | None = Grid(0.14, 0.70, 0.04)
    phase_shift: Grid | None = Grid(0.30, 0.70, 0.04)
    stride_duration: Grid | None = Grid(0.14, 0.38, 0.04)
    workers: integer(ge=1, le=512) = 2
    actuator: ActuatorSettings = field(default_factory=lambda: ActuatorSettings(torque_noise=0.2))


@section
class IdealPlantStudy:
    """The paper's plant: the joints as ideal torque sources (conf/actuator/ideal.yaml, composed in by
    conf/config.yaml), under which the paper's reproduction also runs (``StudyConfig.plant_study``)."""

    actuator: ActuatorSettings = field(
        default_factory=lambda: ActuatorSettings(
            rotor_inertia=0.0, coulomb_friction=0.0, viscous_damping=0.0, voltage_limit=False
        )
    )


#: the plants a study runs on: name -> what it is (``StudyConfig.plant_study``)
PLANTS: dict[str, str] = {
    "realistic": "the A1's actuator: rotor inertia, joint friction, the motor's voltage limit (conf/actuator/a1.yaml)",
    "ideal": "ideal torque sources within 33.5 N m, the paper's plant (conf/actuator/ideal.yaml)",
}


@section
class PaperLawStudy:
    """The paper's stance law over the paper's grid (``controller``: conf/controller/paper.yaml, composed
    in by conf/config.yaml), ramped to speed on the authors' own gait (``ramp_gait``: their code's
    gamma 0.4, phi 0.5, T 0.26 s; on the study's gamma 0.22 it falls during the ramp).  ``CHANGES``: the
    documented changes measured one at a time, on the grid of ``changes_step``."""

    controller: ControllerParams = field(default_factory=ControllerParams)
    ramp_gait: Gait = field(default_factory=lambda: Gait(0.40, 0.50, 0.26))
    changes_step: number(gt=0.0, le=0.2) = 0.04  # grid step of the changes' sweeps (within the paper's ranges)


#: the smallest changes to the paper's law, each measured on its own (``PaperLawStudy``): name ->
#: (what it changes, ControllerParams fields replaced)
PAPER_LAW_CHANGES: dict[str, tuple[str, dict]] = {
    "weight": ("b_d's gravity g / support: the stance carries the flights' weight",
               {"authors.gravity_over_support": True}),
    "hip rate": ("eq. 2's rate fed into the hip's desired velocity", {"pd.hip_height_feedforward": True}),
    "alpha 0.05": ("QP regularisation alpha 0.05 (the pair's internal force no longer free)", {"qp.alpha": 0.05}),
}  # fmt: skip


@section
class GaitCheck:
    """Other gaits on the study's controller, ``strides`` recorded each at ``speed``: a check that the
    controller is gait-general (the gait map builds on it)."""

    speed: Speed = 1.0
    gaits: tuple[Gait, ...] = (
        Gait(0.35, 0.50, 0.24, "pronk"),
        Gait(0.40, 0.50, 0.30, "trot"),
        Gait(0.50, 0.50, 0.30, "pace"),
        Gait(0.22, 0.50, 0.22, "gallop", 0.08),
        Gait(0.60, 0.50, 0.40, "walk", 0.25),
    )


#: the patterns the gait map searches, and the timing parameters a search box can hold
Pattern = Literal["bound", "pronk", "trot", "pace", "gallop", "walk"]
SearchParameter = Literal["duty_factor", "phase_shift", "lead", "stride_ticks"]
BoxBound = number(ge=0.0, le=1000.0)
#: the grid of each parameter of a search (the stride duration in whole control ticks)
SEARCH_STEPS = {"duty_factor": 0.01, "phase_shift": 0.01, "lead": 0.01, "stride_ticks": 1}


@section
class GaitMapDesign:
    """The gait map (pipeline/optimise/gaitmap.py, gaitmap/dvc.yaml): every gait of ``gaits`` optimised at
    every speed of ``speeds`` (``trials_per_parameter`` Optuna trials per timing parameter: 45 for the
    bound's gamma, phi, T; 60 for the gallop's gamma, phi, lead, T; 30 for the others' gamma, T), the
    ``confirm`` best points re-run with the replicates, and the bound's slices (``slice_points`` squared
    runs per plane) at ``slice_speeds``: 0.25 to 3 m/s in steps of 0.25.  On 2 cores a trial of the
    full protocol (30 recorded strides) took about 2.5 s; the screens of ``screen_strides`` record a third
    of those strides (``./run bench --prune`` times a few searches)."""

    speeds: tuple[Speed, ...] = (0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.0)
    gaits: tuple[Pattern, ...] = (
        "bound",
        "pronk",
        "trot",
        "pace",
        "gallop",
        "walk",
    )
    trials_per_parameter: integer(ge=2, le=1000) = 15
    seed: integer(ge=0, le=2**31 - 1) = 0
    # The strides a single run of the map records (the searches' trials, the polish, slices, edge probes
    # and local checks: runs that only rank points); None: the protocol's ``record_strides``.  The
    # replicates that choose and report each optimum record the full protocol either way.  10 strides rank a
    # search's points as 30 do and cut its time to about 0.76, but the bound's screened searches kept
    # optima 1.2 % dearer at the median speed (docs/gait_map.md, "Screening"): off by default, for quick
    # maps.  Use an even count, so that a stride-to-stride alternation does not pick one side.
    screen_strides: integer(ge=2, le=1000) | None = None
    # Pruning (pipeline/optimise/prune.py): a search's run is stopped once its recorded strides prove that
    # it cannot be faithful, or that its median COT cannot come among the ``confirm`` best of the search's
    # finished trials; it looks every ``prune_every`` recorded strides.  A pruned trial counts as a trial.
    prune: bool = True
    prune_every: integer(ge=1, le=30) = 3
    # What the searches minimise, on which plant (``PLANTS``): the median per-stride COT of a run under
    # ``measure`` (``pipeline.analysis.energetics.MEASURES``: "cot_electrical", what the battery pays;
    # "cot", the paper's eq. 3; "cot_positive").  Every optimum is also evaluated under the other measures
    # and, with ``other_plant``, on the other plant (its replicates run again there).
    measure: Literal["cot", "cot_positive", "cot_electrical"] = "cot_electrical"
    plant: Literal["realistic", "ideal"] = "realistic"
    other_plant: bool = True
    # The swing-clearance policy: every gait's every swing steps this high (m; the step's acceleration and
    # speed limits off), so that no gait saves or pays for its foot clearance; None: the controller's own
    # law (``controller.swing``: 8 cm lowered with the square of a short swing's time, which gave the
    # bound 0.9-2.9 cm and the trot 8 cm).
    clearance: number(ge=0.0, le=0.15, unit="m") | None = 0.03
    # the ``confirm`` best feasible points of each search (by their single runs) re-run with the
    # replicates (``ReplicateDesign``); the optimum is the lowest replicate mean among those whose
    # replicates are all faithful
    confirm: integer(ge=1, le=10) = 3
    # The local check of every optimum: re-run at its trial's own start phase, its value must be the
    # trial's; its neighbours (each timing parameter +- ``neighbour_step``, the stride +- ``neighbour_stride``
    # of itself, at least a tick), single runs at that start phase: none faithful may be cheaper than the
    # optimum's run by more than the optimum's replicate half-width.
    neighbour_step: number(gt=0.0, le=0.2) = 0.03
    neighbour_stride: number(gt=0.0, le=0.5) = 0.04
    # The polish of every optimum: from the kept point, at most ``polish_steps`` steps of greedy descent over
    # its neighbours (single runs at the trials' start phase, the cheapest faithful one taken while cheaper),
    # the end point then re-run with the replicates and kept if its replicate mean is lower (0: no polish).
    polish_steps: integer(ge=0, le=50) = 8
    # The search's own noise: the searches of ``noise_gaits`` at ``noise_speeds`` (those the map has) run
    # again from each of ``noise_seeds`` with the same starts and budget, each optimum chosen by its
    # replicates as the map's; the spread of their replicate means is the search's noise.
    noise_seeds: tuple[integer(ge=0, le=2**31 - 1), ...] = (1, 2)
    noise_speeds: tuple[Speed, ...] = (0.5, 1.5, 2.5)
    noise_gaits: tuple[Pattern, ...] = ("bound", "trot")
    # The hip reference: at every speed the two cheapest gaits' optima run again with a level hip
    # reference (eq. 2 without its dip: controller.slip a1 = a2 = 0), whether their order holds.
    hip_check: bool = True
    slice_speeds: tuple[Speed, ...] = (0.5, 1.5, 2.5)
    slice_points: integer(ge=3, le=21) = 5
    workers: integer(ge=1, le=512) = 2
    # The optimiser against dense grids (pipeline/optimise/gridcheck.py, stage optimiser_check): each gait of
    # ``check_gaits`` at each of ``check_speeds``, a grid of at least ``check_points`` single runs over its
    # search box, then the map's optimiser from ``check_seeds`` seeds, ``check_budget`` trials each, its
    # selection by replicates made every ``check_every`` trials.
    check_gaits: tuple[Pattern, ...] = ("bound", "trot")
    check_speeds: tuple[Speed, ...] = (0.5, 2.5)
    check_points: integer(ge=4, le=100000) = 1000
    check_seeds: integer(ge=1, le=100) = 3
    check_budget: integer(ge=2, le=10000) = 120
    check_every: integer(ge=1, le=10000) = 10
    # from ``top_ramp_from`` m/s up the map ramps to speed on ``top_ramp_gait`` instead of the study's ramp
    # gait (``StudyConfig.gait_map_study``): the study's (gamma 0.22, T 0.22 s) reaches the A1's 21 rad/s
    # joint speed limit near 2.6 m/s and at 3 m/s gets through 4 of the replicates' 5 start phases; this
    # one got through all 5, and every gait's 3 m/s optimum of the last map was faithful after it at all 5
    # (README, "The energy-optimal gait per speed")
    top_ramp_from: Speed = 3.0
    top_ramp_gait: Gait = field(default_factory=lambda: Gait(0.20, 0.50, 0.18))
    # Each gait's search box: per timing parameter (low, high), the stride in whole control ticks (2 ms),
    # on the grid of ``SEARCH_STEPS``.  The trot's and pace's duty factor 0.14-0.80 and the trot's stride to
    # 0.60 s: narrower boxes held optima on their edges with cheaper runs past them.  The gallop's lead
    # from 0.04 of T: twice the faithful test's phase tolerance, so that its left and right feet measurably
    # land apart.  The walk (lateral sequence, phi 0.5): a duty factor above 0.5, so three feet carry the
    # trunk part of the stride; its rear feet's lead 0.10-0.40 of T (0.25: a beat every quarter stride;
    # towards 0 it becomes a trot, towards 0.5 a pace); strides of 0.2-0.8 s.
    boxes: dict[Pattern, dict[SearchParameter, tuple[BoxBound, BoxBound]]] = field(
        default_factory=lambda: {
            "bound": {"duty_factor": (0.14, 0.70), "phase_shift": (0.20, 0.80), "stride_ticks": (70, 220)},
            "pronk": {"duty_factor": (0.20, 0.60), "stride_ticks": (70, 220)},
            "trot": {"duty_factor": (0.14, 0.80), "stride_ticks": (70, 300)},
            "pace": {"duty_factor": (0.14, 0.80), "stride_ticks": (70, 220)},
            "gallop": {"duty_factor": (0.14, 0.70), "phase_shift": (0.20, 0.80), "lead": (0.04, 0.30),
                       "stride_ticks": (70, 220)},
            "walk": {"duty_factor": (0.52, 0.85), "lead": (0.10, 0.40), "stride_ticks": (100, 400)},
        }
    )  # fmt: skip
    # the bound's slices around its optimum: half-widths per parameter (the stride in ticks)
    slice_half_width: dict[SearchParameter, BoxBound] = field(
        default_factory=lambda: {"duty_factor": 0.06, "phase_shift": 0.10, "stride_ticks": 20}
    )
    # An optimum's parameter is on its box's edge within ``edge_band`` of the parameter's range (at least
    # one grid step); past an edge, ``edge_probes`` runs, each a further ``edge_step`` of the range beyond
    # the box, within ``probe_limits``: what a gait of its kind can be and the faithful test can tell apart
    # (a stride of 0.08-0.8 s; a pair on the ground 5-95 % of it; phi short of the pronk and of the same
    # bound a stride later; a lead of 0.04-0.49 T).  A probe must also be a gait of its kind
    # (``controller.gait.Gait``: a gallop's lead at most 0.30 T, a walk's duty factor above 0.5).
    edge_band: number(gt=0.0, le=0.5) = 0.02
    edge_step: number(gt=0.0, le=0.5) = 0.08
    edge_probes: integer(ge=0, le=10) = 3
    probe_limits: dict[SearchParameter, tuple[BoxBound, BoxBound]] = field(
        default_factory=lambda: {"duty_factor": (0.05, 0.95), "phase_shift": (0.02, 0.98), "lead": (0.04, 0.49),
                                 "stride_ticks": (40, 400)}
    )  # fmt: skip

    def __post_init__(self) -> None:
        for gait, box in self.boxes.items():
            if "duty_factor" not in box or "stride_ticks" not in box:
                raise ValueError(f"boxes.{gait} must have duty_factor and stride_ticks")
            if (gait in LEAD_LIMITS) != ("lead" in box):
                raise ValueError(f"boxes.{gait}: a lead is the gallop's and the walk's parameter, and theirs only")
            if "lead" in box and not box["lead"][1] <= LEAD_LIMITS[gait][1]:
                raise ValueError(f"boxes.{gait}.lead must end at {LEAD_LIMITS[gait][1]:g} at most, got {box['lead']}")
            for name, (low, high) in box.items():
                limit = self.probe_limits.get(name)
                if not low < high:
                    raise ValueError(f"boxes.{gait}.{name} must be (low, high) with low < high, got ({low}, {high})")
                if limit is not None and not limit[0] <= low < high <= limit[1]:
                    raise ValueError(f"boxes.{gait}.{name} must lie within probe_limits.{name} {limit}, "
                                     f"got ({low}, {high})")  # fmt: skip
        missing = sorted({g for g in self.gaits} - set(self.boxes))
        if missing:
            raise ValueError(f"boxes has no search box for {', '.join(missing)}")

    def ramps_on_top_gait(self, speed: float) -> bool:
        """Whether the map's runs at ``speed`` (m/s) ramp to speed on ``top_ramp_gait``."""
        return speed >= self.top_ramp_from - 1e-9


@section
class StudyConfig:
    """Everything ``params.yaml`` holds."""

    speed: Speed = 0.5  # target forward speed of a single run
    robot: RobotChoice = field(default_factory=RobotChoice)
    gait: Gait = field(default_factory=Gait)
    controller: ControllerParams = field(default_factory=ControllerParams)
    sim: SimSettings = field(default_factory=SimSettings)
    scene: SceneSettings = field(default_factory=SceneSettings)
    actuator: ActuatorSettings = field(default_factory=ActuatorSettings)
    protocol: ProtocolSettings = field(default_factory=ProtocolSettings)
    sweep: SweepSpec = field(default_factory=SweepSpec)
    treadmill: TreadmillSpec = field(default_factory=TreadmillSpec)
    energetics: EnergySettings = field(default_factory=EnergySettings)
    faithful: FaithfulCriteria = field(default_factory=FaithfulCriteria)
    paper_law: PaperLawStudy = field(default_factory=PaperLawStudy)
    ideal_plant: IdealPlantStudy = field(default_factory=IdealPlantStudy)
    gait_check: GaitCheck = field(default_factory=GaitCheck)
    replicates: ReplicateDesign = field(default_factory=ReplicateDesign)
    gait_map: GaitMapDesign = field(default_factory=GaitMapDesign)
    trajopt: TrajectoryDesign = field(default_factory=TrajectoryDesign)
    run: RunOptions = field(default_factory=RunOptions)

    def plant_study(self, plant: str) -> StudyConfig:
        """This configuration on ``plant`` (a key of ``PLANTS``): "realistic" is the configuration's own
        actuator, "ideal" the paper's ideal torque sources (``ideal_plant.actuator``)."""
        if plant not in PLANTS:
            raise ConfigError(f"plant must be one of {', '.join(PLANTS)}, got {plant!r}")
        return self if plant == "realistic" else dataclasses.replace(self, actuator=self.ideal_plant.actuator)

    def paper_law_study(self, change: str | None = None) -> StudyConfig:
        """This configuration with the paper's law as its controller and the authors' ramp gait, on the
        paper's plant (ideal torque sources: the law is reproduced as the paper ran it); with ``change`` (a
        key of ``PAPER_LAW_CHANGES``) that change made to the law."""
        controller = self.paper_law.controller
        if change is not None:
            for path, value in PAPER_LAW_CHANGES[change][1].items():
                controller = replace_path(controller, path.split("."), value)
        protocol = dataclasses.replace(self.protocol, ramp_gait=self.paper_law.ramp_gait)
        return dataclasses.replace(self.plant_study("ideal"), controller=controller, protocol=protocol)

    def gait_map_study(self, speed: float, plant: str | None = None) -> StudyConfig:
        """This configuration at ``speed`` as the gait map and its optimiser run it: on ``plant`` (None:
        ``gait_map.plant``), every swing stepping ``gait_map.clearance`` high where that is set, and from
        ``gait_map.top_ramp_from`` up ramped to speed on ``gait_map.top_ramp_gait``."""
        design = self.gait_map
        study = self.plant_study(plant or design.plant)
        protocol = study.protocol
        if design.ramps_on_top_gait(speed):
            protocol = dataclasses.replace(protocol, ramp_gait=design.top_ramp_gait)
        controller = study.controller
        if design.clearance is not None:
            swing = dataclasses.replace(
                controller.swing, step_height=design.clearance, step_speed=None, step_acceleration=None
            )
            controller = dataclasses.replace(controller, swing=swing)
        return dataclasses.replace(study, speed=speed, protocol=protocol, controller=controller)

    def run_spec(self, **changes: Any) -> RunSpec:
        """The ``RunSpec`` of a single run of this configuration (``changes``: fields replaced)."""
        names = [f.name for f in dataclasses.fields(RunSpec)]
        values = {n: getattr(self, n) for n in names} | changes
        try:
            return RunSpec(**values)
        except ValidationError as err:
            raise ConfigError(one_line(describe(err, RunSpec))) from None


_ADAPTER = TypeAdapter(StudyConfig)


def replace_path(obj: Any, path: list[str], value: Any) -> Any:
    """``obj`` (nested dataclasses) with the field at ``path`` replaced by ``value``."""
    if len(path) == 1:
        return dataclasses.replace(obj, **{path[0]: value})
    return dataclasses.replace(obj, **{path[0]: replace_path(getattr(obj, path[0]), path[1:], value)})


# --- entry points -----------------------------------------------------------------------------------------


def _container(cfg: Any) -> dict:
    if isinstance(cfg, DictConfig):
        cfg = OmegaConf.to_container(cfg, resolve=True)
    if not isinstance(cfg, dict):
        raise ConfigError(f"the configuration must be a mapping of sections, got {cfg!r}")
    return cfg


def one_line(message: str) -> str:
    """A message of one line: a pydantic dump nested in it ("gait: 1 validation error for PeriodicGait /
    Value error, stride_duration ... [type=...] / For further information ...") reduced to its sentence."""
    import re

    message = re.sub(
        r"\d+ validation errors? for \w+\s+(?:Value error, )?(.*?)\s*\[type=[^\]]*\]"
        r"(?:\s*For further information visit \S+)?",
        r"\1",
        message,
        flags=re.S,
    )
    return " ".join(message.split())


#: the key of a params file that names the configuration schema it was written for (``schema_id``)
SCHEMA_KEY = "schema"


def _paths(data: Any, prefix: str = "") -> list[str]:
    if isinstance(data, dict):
        return [p for k, v in data.items() for p in _paths(v, f"{prefix}{k}.")] or [prefix]
    return [prefix]


def schema_paths() -> list[str]:
    """Every parameter's dotted path (``gait.duty_factor``), sorted."""
    from robot.schema import plain

    return sorted(p.rstrip(".") for p in _paths(plain(dataclasses.asdict(StudyConfig()))))


def schema_id() -> str:
    """The configuration schema's identity: a hash of every parameter's path (not of its value), written into
    params files, so that a file of an older or newer schema is refused instead of being filled in with
    today's defaults."""
    import hashlib

    from robot.schema import plain

    paths = sorted(_paths(plain(dataclasses.asdict(StudyConfig()))))
    return "schema-" + hashlib.sha256("\n".join(paths).encode()).hexdigest()[:12]  # a string in any YAML


def load_params(path: str | Path) -> StudyConfig:
    """The validated ``StudyConfig`` of a params file (params.yaml, or one ``./run params --out`` wrote); a
    ``ConfigError`` of one line where the file is missing, not YAML (its line), empty, of another schema or
    holds a bad value."""
    from pipeline.study import read_params_file

    path = Path(path)
    data = read_params_file(path)
    found, expected = data.get(SCHEMA_KEY), schema_id()
    if found != expected:
        said = f"schema {found}" if found is not None else "no schema key"
        raise ConfigError(
            f"params file {path} has {said}, this code's configuration schema is {expected}: it was written by "
            "another version of the code (./run params rewrites params.yaml from conf/; ./run params --out "
            f"{path.name} with your overrides rewrites yours)"
        )
    missing = missing_settings(data)
    if missing:
        sections = sorted({m.split(".")[0] for m in missing} - set(data))
        what = f"the section {sections[0]}" if sections else missing[0]
        more = len(sections) - 1 if sections else len(missing) - 1
        raise ConfigError(
            f"params file {path} lacks {what}{f' and {more} more' if more else ''}: a params file holds every "
            "setting, or the code's "
            f"defaults would fill in what it does not say (./run params --out {path.name} writes a complete one)"
        )
    return study_from_config(data)


def missing_settings(data: dict) -> list[str]:
    """The settings of the schema that the params file's ``data`` does not hold (dotted paths, sorted).  A
    setting the file holds as a section where the default is empty, or as empty where the default is a
    section (a grid switched off), counts as held."""
    held = [p.rstrip(".") for p in _paths({k: v for k, v in data.items() if k not in ("hydra", SCHEMA_KEY)})]
    held_set = set(held)
    out = []
    for p in schema_paths():
        if p in held_set or any(q.startswith(p + ".") or p.startswith(q + ".") for q in held):
            continue
        out.append(p)
    return out


def study_from_config(cfg: Any) -> StudyConfig:
    """The validated ``StudyConfig`` of a composed configuration (Hydra's cfg, params.yaml, a dict)."""
    data = {k: v for k, v in _container(cfg).items() if k not in ("hydra", SCHEMA_KEY)}
    try:
        return _ADAPTER.validate_python(data)
    except ValidationError as err:
        raise ConfigError(one_line(describe(err, StudyConfig))) from None


def spec_from_config(cfg: Any) -> RunSpec:
    """The validated ``RunSpec`` of a composed configuration."""
    return study_from_config(cfg).run_spec()


def grid_specs(base: RunSpec, grids: dict[str, Grid | None], speeds: list[float], where: str) -> list[RunSpec]:
    """One-at-a-time designs: at each of ``speeds``, each gait parameter of ``grids`` through its values
    with the others at ``base``'s gait; every value checked (``where`` names the section in messages)."""
    specs = []
    for v in speeds:
        for param in GAIT_PARAMETERS:
            grid = grids.get(param)
            if grid is None:
                continue
            for x in grid.values:
                try:
                    gait = dataclasses.replace(base.gait, **{param: x})
                    specs.append(dataclasses.replace(base, speed=v, gait=gait))
                except ValidationError as err:
                    raise ConfigError(one_line(describe(err, RunSpec, prefix=f"{where}.{param} value {x}: "))) from None
    return specs


def sweep_specs_from_config(cfg: Any) -> list[RunSpec]:
    """The one-at-a-time design of ``cfg.sweep`` around the configuration's gait, every value checked."""
    study = study_from_config(cfg)
    sweep = study.sweep
    grids = {p: getattr(sweep, p) for p in GAIT_PARAMETERS}
    return grid_specs(study.run_spec(), grids, list(sweep.speeds), "sweep")
