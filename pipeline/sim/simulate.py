"""Run one configuration: the run protocol in MuJoCo with the bounding controller, a per-tick log and
the run's metadata.

    result = simulate(RunSpec(...))      # in Python
    python -m pipeline.run speed=1.5 gait.stride_duration=0.26      # from the command line (Hydra)

The loop per control tick: the state after the last tick -> protocol phase and commanded speed ->
controller -> (one-tick command latency, as the authors' loop) -> physics sub-steps with the joint PD at
the physics rate -> measured contact forces -> failure checks -> log row.  A failing run is a result
(status "failed" with a reason), never an exception; so is an error MuJoCo raises.

A run may be watched while it records (``Watch``): every ``watch.period(spec)`` simulated seconds of the
recording the watch sees the run so far (``RunResult`` of the ticks simulated, its recorded strides
measured) and may end it; such a run is "stopped", with the watch's reason.  Watching reads the run and
never changes it: a watched run that is not stopped is the unwatched run, bitwise.
"""

from __future__ import annotations

import math
import pickle
import time as wallclock
from dataclasses import asdict, dataclass, field, replace
from functools import cache
from typing import Protocol as Interface

import mujoco
import numpy as np
import pandas as pd
from numba import njit

from controller.bounding import Controller, ControllerParams, joint_command
from controller.gait import Gait
from controller.protocol import PHASES, FailureMonitor, Protocol, ProtocolSettings
from pipeline.analysis.gait import CHECK_COLUMNS, STRIDE_COLUMNS, measure_gait, step_contacts, stride_checks
from pipeline.sim.log import log_frame, log_tick, new_log
from pipeline.sim.numerics import numerics
from pipeline.sim.plant import Plant
from robot.actuator import ActuatorSettings
from robot.constants import FOOT_RADIUS, MODEL_NAME, STAND_KD_LEG, STAND_KP_LEG, STAND_POSE
from robot.model import SceneSettings, build_mujoco_model, reset_to_stand
from robot.schema import integer, number, plain, section, validate


@njit(cache=True)
def sense(state: np.ndarray, physics: np.ndarray, threshold: float) -> tuple[float, float, float, float]:
    """What the loop reads this tick: the foot sensors (the last tick's mean normal force above
    ``threshold`` N: in contact) into the robot-state record ``state``, and (time s, trunk height m, the
    cosine of the trunk's tilt, forward speed m/s) for the failure checks."""
    s, p = state[0], physics[0]
    for leg in range(4):
        s.foot_contact[leg] = 1 if p.foot_normal_force[leg] > threshold else 0
    s.has_sensor = 1
    return s.time, s.position[2], s.rotation[2, 2], s.velocity[0]


TAIL_STRIDES = 0.5  # strides simulated after the recording ends (its last touchdown)
HELD = ("settle", "record")  # protocol phases in which the speed must be held
PHASE_INDEX = {p: i for i, p in enumerate(PHASES)}  # the log's phase code


@section
class SimSettings:
    timestep: number(gt=0.0, le=0.0005, unit="s") = 0.0005  # physics step
    control_dt: number(gt=0.0, le=0.02, unit="s") = 0.002  # control tick, a whole number of physics steps
    latency_ticks: integer(ge=0, le=10) = 1  # command latency in control ticks (authors' loop: 1)
    contact_threshold: number(gt=0.0, le=1000.0, unit="N") = 1.0  # normal force above which a foot is in contact
    # every body's mass and inertia times this in the simulated robot, not in the controller's model (the
    # sensitivity study's robot mass; 1: the A1 of robot/a1.urdf)
    mass_scale: number(ge=0.5, le=2.0) = 1.0

    def __post_init__(self) -> None:
        ratio = self.control_dt / self.timestep
        if abs(ratio - round(ratio)) > 1e-9 or not 1 <= round(ratio) <= 62:
            raise ValueError(
                f"control_dt {self.control_dt} s must be a whole number (1 to 62) of timestep {self.timestep} s"
            )

    @property
    def steps_per_tick(self) -> int:
        return round(self.control_dt / self.timestep)


#: the study's controller preset: what ``conf/config.yaml`` chooses for ``controller``
STUDY_CONTROLLER = "reference"


def _merged(base: dict, changes: dict) -> dict:
    return {k: _merged(v, changes[k]) if isinstance(v, dict) and k in changes else changes.get(k, v)
            for k, v in base.items()} | {k: v for k, v in changes.items() if k not in base}  # fmt: skip


@cache
def study_controller() -> ControllerParams:
    """The study's controller: ``ControllerParams``' defaults (the base every preset of ``conf/controller/``
    changes) with ``conf/controller/<STUDY_CONTROLLER>.yaml`` applied, validated as any configuration."""
    import yaml

    from pipeline import ROOT

    path = ROOT / "conf" / "controller" / f"{STUDY_CONTROLLER}.yaml"
    changes = yaml.safe_load(path.read_text()) or {}
    return validate(ControllerParams, _merged(plain(asdict(ControllerParams())), changes), "controller.")


@section
class RunSpec:
    """Everything one run needs.  Its defaults are the study's default run: the controller is the study's
    (``study_controller``), every other section the code's defaults, which are the study's."""

    speed: number(gt=0.0, lt=4.0, unit="m/s") = 0.5  # target forward speed
    gait: Gait = field(default_factory=Gait)  # the gait under test
    controller: ControllerParams = field(default_factory=study_controller)
    protocol: ProtocolSettings = field(default_factory=ProtocolSettings)
    sim: SimSettings = field(default_factory=SimSettings)
    scene: SceneSettings = field(default_factory=SceneSettings)
    actuator: ActuatorSettings = field(default_factory=ActuatorSettings)

    def __post_init__(self) -> None:
        for name, g in (("gait", self.gait), ("protocol.ramp_gait", self.protocol.ramp_gait)):
            try:
                g.periodic(self.sim.control_dt)
            except ValueError as err:
                raise ValueError(f"{name}: {err}") from None
        if self.gait.pattern != "bound" and self.controller.stance_law != "mpc":
            raise ValueError(
                f"gait.pattern {self.gait.pattern!r} needs controller.stance_law 'mpc' (controller=reference): "
                f"the {self.controller.stance_law!r} stance law is written for the bound's front and rear pairs"
            )


@dataclass
class RunResult:
    log: pd.DataFrame  # one row per control tick
    meta: dict
    strides: pd.DataFrame  # measured gait per recorded stride


class Watch(Interface):
    """What may end a run while it records (an optimiser's pruning rule, say): called every
    ``period(spec)`` simulated seconds of the recording with the run's spec and the run so far (its log
    from the settle phase on, its recorded strides, and in ``meta`` the robot's mass in kg and its
    actuator's summary); returns None to go on, or a JSON-able dict with a ``reason`` (text) to stop the
    run there.  The dict is kept as the run's ``meta["stopped"]``."""

    def period(self, spec: RunSpec) -> float: ...

    def __call__(self, spec: RunSpec, so_far: RunResult) -> dict | None: ...


def stand_command() -> np.ndarray:
    """The FixedStand joint command (a ``TICK`` record)."""
    return joint_command(np.zeros(12), STAND_POSE, np.zeros(12), np.tile(STAND_KP_LEG, 4), np.tile(STAND_KD_LEG, 4))


def max_run_time(spec: RunSpec, ramp_duration: float) -> float:
    """The simulated time a run may take before it counts as not finishing, s."""
    p, T, T0 = spec.protocol, spec.gait.stride_duration, spec.protocol.ramp_gait.stride_duration
    return (
        p.stand_time
        + ramp_duration
        + p.hold_time
        + (p.transition_strides + 1) * max(T, T0)
        + (p.settle_strides + p.record_strides + 3) * T
        + 2 * T0
    )


def prefix_spec(spec: RunSpec) -> RunSpec:
    """The part of ``spec`` that decides a run up to the end of its hold, when the gait under test is
    requested: ``spec`` with the gait under test, the stride counts and the push after the hold at their
    defaults.
    Runs whose prefix specs are equal share that part bitwise: one warm start (``snapshot``) serves them."""
    d = ProtocolSettings()
    protocol = replace(
        spec.protocol,
        transition_strides=d.transition_strides,
        settle_strides=d.settle_strides,
        record_strides=d.record_strides,
        push=d.push,
        push_duration=d.push_duration,
    )
    return replace(spec, gait=Gait(), protocol=protocol)


class _Run:
    """One run's loop and everything it carries from tick to tick: the plant (MuJoCo's model and data),
    the controller, the protocol, the failure monitor, the commands in flight and the log.  Picklable: a
    run stopped at the end of its hold is a warm start (``snapshot``) that ``simulate`` continues."""

    def __init__(self, spec: RunSpec, time_steps: bool = False) -> None:
        self.spec = spec
        self.prefix = prefix_spec(spec)
        dt = spec.sim.control_dt
        self.default = spec.protocol.ramp_gait.periodic(dt)
        model = build_mujoco_model(spec.scene.name, spec.sim.timestep, spec.scene.contact)
        if spec.sim.mass_scale != 1.0:
            model.body_mass[1:] *= spec.sim.mass_scale
            model.body_inertia[1:] *= spec.sim.mass_scale
            mujoco.mj_setConst(model, mujoco.MjData(model))
        self.plant = plant = Plant(
            model,
            actuator=spec.actuator,
            belt_speed=spec.scene.belt_speed,
            contact_threshold=spec.sim.contact_threshold,
        )
        plant.time_steps = time_steps
        self.status, self.reason = "ok", ""
        try:
            reset_to_stand(model, plant.data, plant.index)
        except mujoco.FatalError as err:
            self.status, self.reason = "failed", f"MuJoCo error: {err} at t = 0 (setting up the stand)"
        plant.start_belt()
        self.protocol = Protocol(spec.protocol, spec.speed)
        self.monitor = FailureMonitor(spec.protocol.failure, dt)
        self.controller: Controller | None = None
        self.stand = stand_command()  # the plant only reads commands: one serves every stand tick
        self.pending = [self.stand] * spec.sim.latency_ticks
        self.n_max = int(math.ceil(max_run_time(spec, self.protocol.ramp_duration) / dt)) + 1
        self.log = new_log(self.n_max)
        self.n = 0  # the next tick
        self.finished = self.status != "ok"
        self.state = plant.read_state()
        self.warm_start_s = 0.0  # simulated time this run was continued from (0: a cold start)
        self.watch: Watch | None = None  # set per simulation, never part of a warm start
        self.stopped: dict | None = None  # what the watch said when it stopped the run
        self.timing = dict.fromkeys(("physics", "qp", "mpc", "controller"), 0.0)  # s, wall time per part

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["log"] = self.log[: self.n].copy()
        state["watch"] = None
        return state

    def so_far(self, n: int) -> RunResult:
        """The run up to tick ``n`` (excluded) for a ``Watch``: the log from the settle phase on and the
        strides of the recording measured on it (``recorded_strides``)."""
        spec = self.spec
        log = self.log[:n]
        settle = np.flatnonzero(log["phase"] >= PHASE_INDEX["settle"])
        frame = log_frame(log[settle[0] :] if len(settle) else log[:0])
        strides = recorded_strides(frame, spec.sim, spec.gait.stride_duration, spec.gait.pattern)
        meta = {
            "total_mass_kg": float(self.plant.model.body_subtreemass[self.plant.index.trunk_body]),
            "actuator": plain(spec.actuator.summary()),
        }
        return RunResult(frame, meta, strides)

    def forget_clocks(self) -> None:
        """Zero the wall-clock timers (of the loop, the plant, the QP and the MPC)."""
        self.timing = dict.fromkeys(self.timing, 0.0)
        self.plant.step_time = self.plant.state_time = 0.0
        c = self.controller
        if c is not None:
            c.qp.solve_time = c.plan_time = 0.0
            if c.mpc is not None:
                c.mpc.solve_time = 0.0

    def adopt(self, spec: RunSpec) -> None:
        """Go on as ``spec`` (whose prefix spec must be this run's) from where this run stopped."""
        if prefix_spec(spec) != self.prefix:
            raise ValueError("a warm start serves only runs with its configuration up to the hold (prefix_spec)")
        self.spec = spec
        self.protocol.s = spec.protocol
        self.n_max = int(math.ceil(max_run_time(spec, self.protocol.ramp_duration) / spec.sim.control_dt)) + 1
        log = new_log(self.n_max)
        log[: self.n] = self.log[: self.n]
        self.log = log
        self.warm_start_s = float(self.plant.data.time)

    def advance(self, progress=None, stop_at_switch: bool = False) -> bool:
        """Run ticks to the end of the run, or (``stop_at_switch``) to the tick at which the gait under
        test is due; True when it stopped there.  At that tick the controller's QP solvers start afresh
        (cold and warm runs alike: PIQP's warm state cannot be carried over bitwise)."""
        if self.finished:
            return False
        spec, plant, protocol, monitor = self.spec, self.plant, self.protocol, self.monitor
        dt, default, stand, pending = spec.sim.control_dt, self.default, self.stand, self.pending
        log, n_max = self.log, self.n_max
        controller, state, status, reason = self.controller, self.state, self.status, self.reason
        threshold = spec.sim.contact_threshold
        latency = spec.sim.latency_ticks
        pushes = spec.protocol.push != (0.0, 0.0)
        perf = wallclock.perf_counter
        t_physics = t_qp = t_mpc = t_controller = 0.0
        watch, look_at = self.watch, math.inf  # the next look of the watch (s), set when the recording starts
        every = watch.period(spec) if watch is not None else math.inf
        stopped = False
        n = self.n
        for n in range(self.n, n_max):
            # the foot sensors: mean normal force over the physics steps of the last tick
            before, body_contact = plant.physics, plant.body_contact
            t, height, uprightness, forward_speed = sense(state, before, threshold)
            if protocol.switch_due(t):
                if stop_at_switch:
                    stopped = True
                    break
                if controller is not None:
                    controller.restart_solvers()
            stride_count = controller.stride_count if controller else 0
            switched = controller.gait_switched if controller else False
            phase = protocol.update(t, stride_count, switched)
            if phase == "done":
                # a short tail after the recording, so the last recorded stride's closing touchdown is seen
                if t >= protocol.phase_start + TAIL_STRIDES * spec.gait.stride_duration:
                    break
            v_cmd = protocol.speed(t)
            if phase == "stand":
                tick, decided = stand, False
            else:
                if controller is None:
                    start = t - spec.protocol.start_phase * default.stride_duration
                    controller = Controller(
                        spec.controller,
                        default,
                        dt,
                        start_time=start,
                        foot_plane_height=FOOT_RADIUS,
                        actuator=spec.actuator,
                    )
                if phase == "switch" and not controller.gait_switch_pending and not controller.gait_switched:
                    steps = spec.protocol.ramp_gait.transition_to(spec.gait, spec.protocol.transition_strides, dt)
                    controller.request_gait(steps, t)
                q0, m0 = controller.qp.solve_time, controller.plan_time
                c2 = perf()
                tick, decided = controller.step(state, t, v_cmd), True
                dq, dm = controller.qp.solve_time - q0, controller.plan_time - m0
                t_qp += dq
                t_mpc += dm
                t_controller += perf() - c2 - dq - dm
            if pushes:
                plant.push(*protocol.push_force(t))
            if latency:
                pending.append(tick)
                plant.apply(pending.pop(0))
            else:
                plant.apply(tick)
            c3 = perf()
            try:
                plant.advance(dt)
            except mujoco.FatalError as err:
                status, reason = "failed", f"MuJoCo error: {err} at t = {t:.3f} s ({phase})"
                break
            t_physics += perf() - c3
            log_tick(log, n, PHASE_INDEX[phase], state, plant.physics, tick, plant.belt_x, decided)
            why = monitor.check(
                height,
                uprightness,
                forward_speed,
                plant.finite,
                body_contact,
                controller.qp_failures_in_a_row if controller else 0,
                v_cmd,
                phase in HELD,
            )
            if why is None and n == n_max - 1:
                why = "did not finish its strides in the time allowed"
            if why is not None:
                status, reason = "failed", f"{why} at t = {t:.3f} s ({phase})"
                n += 1
                break
            if watch is not None and phase == "record":
                if look_at == math.inf:
                    look_at = t + every
                elif t >= look_at - 1e-9:
                    look_at += every
                    said = watch(spec, self.so_far(n + 1))
                    if said is not None:
                        self.stopped = said
                        status, reason = "stopped", f"{said['reason']} at t = {t:.3f} s ({phase})"
                        n += 1
                        break
            if progress is not None and n % 500 == 0:
                progress(t, phase)
            state = plant.state
        else:
            n = n_max
        self.n, self.controller, self.state, self.status, self.reason = n, controller, state, status, reason
        self.finished = not stopped
        for key, value in zip(self.timing, (t_physics, t_qp, t_mpc, t_controller), strict=True):
            self.timing[key] += value
        return stopped

    def result(self, wall0: float) -> RunResult:
        spec, plant, controller, timing = self.spec, self.plant, self.controller, self.timing
        log = log_frame(self.log[: self.n])
        strides = recorded_strides(log, spec.sim, spec.gait.stride_duration, spec.gait.pattern)
        stats = {}
        if len(strides):
            first, last = strides["t_start"].iloc[0], strides["t_end"].iloc[-1]
            window = log[(log["t"] >= first) & (log["t"] <= last)]
            stats = {
                "mean_speed": float((window["x"].iloc[-1] - window["x"].iloc[0]) / (last - first)),
                "height_mean_m": float(window["z"].mean()),
                "height_pp_m": float(window["z"].max() - window["z"].min()),
                "pitch_mean_rad": float(window["pitch"].mean()),
                "pitch_pp_rad": float(window["pitch"].max() - window["pitch"].min()),
            }
        meta = {
            "status": self.status,
            "reason": self.reason,
            "model": MODEL_NAME,
            "numerics": numerics(),
            "total_mass_kg": float(plant.model.body_subtreemass[plant.index.trunk_body]),
            # the actuator it ran with: its parameters are in "spec", what follows from them here
            "actuator": plain(spec.actuator.summary()),
            "sim_time_s": float(plant.data.time),
            "wall_time_s": wallclock.perf_counter() - wall0,
            # the simulated time this run continued from a warm start (0: simulated from the stand here)
            "warm_start_s": self.warm_start_s,
            "max_penetration_m": plant.max_penetration,
            "qp_solves": controller.qp.solves if controller else 0,
            "qp_failures": controller.qp.failures if controller else 0,
            "mpc_solves": controller.mpc.solves if controller and controller.mpc else 0,
            "mpc_failures": controller.mpc.failures if controller and controller.mpc else 0,
            "timing_s": {
                # the state after a tick is computed at the end of the plant's tick: timed there
                "physics": timing["physics"] - plant.state_time,
                "state and kinematics": plant.state_time,
                "force QP": timing["qp"],
                "MPC plans": timing["mpc"],
                "controller, rest": timing["controller"],
                **({"MuJoCo steps": plant.step_time} if plant.time_steps else {}),
            },
            "recorded_strides": len(strides),
            **stats,
            **({"stopped": self.stopped} if self.stopped is not None else {}),
            "spec": plain(asdict(spec)),
        }
        return RunResult(log, meta, strides)


def snapshot(spec: RunSpec) -> bytes:
    """A warm start for every run whose ``prefix_spec`` is ``spec``'s: the run simulated from the stand to
    the tick at which its gait under test is due (or to its failure before that), pickled."""
    run = _Run(prefix_spec(spec))
    run.advance(stop_at_switch=True)
    run.forget_clocks()  # the snapshot holds what was simulated, not how long it took: the same bytes each time
    return pickle.dumps(run, protocol=pickle.HIGHEST_PROTOCOL)


def simulate(
    spec: RunSpec,
    progress=None,
    time_steps: bool = False,
    start: bytes | None = None,
    watch: Watch | None = None,
) -> RunResult:
    """Run ``spec`` to the end of its recording or to its first failure, from the stand or, with
    ``start`` (a ``snapshot`` of a run with the same ``prefix_spec``), from the end of its hold; the
    result is the same bitwise.  ``time_steps`` (benchmarks): also time MuJoCo's steps alone
    (``meta["timing_s"]["MuJoCo steps"]``, part of "physics").  ``watch``: what may stop the run while it
    records (``Watch``)."""
    wall0 = wallclock.perf_counter()
    if start is None:
        run = _Run(spec, time_steps)
    else:
        run = pickle.loads(start)
        run.adopt(spec)
        run.plant.time_steps = time_steps
    if watch is not None and not watch.period(spec) > 0:
        raise ValueError(f"a watch's period must be positive, got {watch.period(spec)} s")
    run.watch = watch
    run.advance(progress)
    return run.result(wall0)


def recorded_strides(
    log: pd.DataFrame, sim: SimSettings, stride_duration: float, pattern: str = "bound"
) -> pd.DataFrame:
    """The measured gait (``pipeline.analysis.gait``: physics-step contacts) and the per-stride checks of
    the strides that open inside the recording window; a measured touchdown may fall up to a quarter stride
    either side of the scheduled boundary."""
    in_record = log["phase"] == PHASES.index("record")
    if not in_record.any():
        return pd.DataFrame(columns=STRIDE_COLUMNS + CHECK_COLUMNS)
    t_start = float(log.loc[in_record, "t"].iloc[0])
    after = log["phase"] == PHASES.index("done")
    t_end = float(log.loc[after, "t"].iloc[0]) if after.any() else float(log["t"].iloc[-1]) + 1.0
    margin = 0.25 * stride_duration
    window = log[(log["t"] >= t_start - margin) & (log["phase"] >= PHASES.index("settle"))]
    reference = "front" if pattern in ("bound", "pronk") else "FR"
    strides = measure_gait(*step_contacts(window, sim.steps_per_tick, sim.timestep), reference=reference)
    if len(strides):
        keep = (strides["t_start"] >= t_start - margin) & (strides["t_start"] < t_end - margin)
        strides = strides[keep].reset_index(drop=True)
    return pd.concat([strides, stride_checks(log, strides, FOOT_RADIUS)], axis=1)
