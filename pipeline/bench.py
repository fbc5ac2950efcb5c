"""Benchmark: physics alone against the controller's pieces, as ratios measured in one run.

    ./run bench            (python -m pipeline.bench [--seconds S])

Prints per-call costs (median of repeated batches) and the ratios that matter: MuJoCo steps per second for
the standing A1 at the physics step, the Pinocchio calls the controller makes per tick against one
control tick of physics.  Machines are shared and noisy: compare ratios from one run, not absolute times
across runs.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import mujoco

from controller.kinematics import FootKinematics, leg_fk, leg_ik
from controller.protocol import ProtocolSettings
from pipeline.simulate import RunSpec, simulate
from robot.constants import STAND_POSE_LEG
from robot.model import MujocoIndex, build_mujoco_model, build_pinocchio_model, reset_to_stand


def per_call(fn: Callable[[], object], calls: int, repeats: int = 5) -> float:
    """Median over ``repeats`` batches of the wall time per call, s."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        times.append((time.perf_counter() - t0) / calls)
    return statistics.median(times)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=4000, help="calls per timed batch")
    parser.add_argument("--sweep-runs", type=int, default=6, help="runs of the 1-vs-2-worker sweep (0: skip)")
    args = parser.parse_args(argv)

    model = build_mujoco_model()
    data = mujoco.MjData(model)
    index = MujocoIndex.from_model(model)
    reset_to_stand(model, data, index)
    for _ in range(2000):
        mujoco.mj_step(model, data)
    dt = model.opt.timestep
    substeps = round(0.002 / dt)

    t_step = per_call(lambda: mujoco.mj_step(model, data), args.calls)
    kin = FootKinematics(build_pinocchio_model())
    q, v = kin.state_map.mujoco_to_pinocchio(data.qpos, data.qvel)
    t_conv = per_call(lambda: kin.state_map.mujoco_to_pinocchio(data.qpos, data.qvel), args.calls)
    t_kin = per_call(lambda: kin.update(q, v), args.calls)
    p = leg_fk(STAND_POSE_LEG, 1)
    t_fk = per_call(lambda: leg_fk(STAND_POSE_LEG, 1), args.calls)
    t_ik = per_call(lambda: leg_ik(p, 1), args.calls)

    tick_physics = substeps * t_step
    tick_kin = t_conv + t_kin + 4 * t_ik
    print(f"physics step {dt * 1e3:.2f} ms, control tick 2 ms = {substeps} physics steps")
    print(
        f"  MuJoCo mj_step (standing A1)      {t_step * 1e6:8.2f} us   {1 / t_step:10.0f} steps/s"
        f"   {1 / t_step * dt:6.1f} x real time"
    )
    print(f"  state conversion MuJoCo->Pin      {t_conv * 1e6:8.2f} us")
    print(f"  FootKinematics.update (4 feet)    {t_kin * 1e6:8.2f} us")
    print(f"  closed-form leg FK                {t_fk * 1e6:8.2f} us")
    print(f"  closed-form leg IK                {t_ik * 1e6:8.2f} us")
    # closed loop: the bounding controller driving the plant (a short bound at 0.5 m/s)
    spec = RunSpec(speed=0.5, protocol=ProtocolSettings(hold_time=1.0, settle_strides=5, record_strides=10))
    result = simulate(spec)
    meta = result.meta
    ticks = meta["sim_time_s"] / spec.sim.control_dt
    closed_rtf = meta["sim_time_s"] / meta["wall_time_s"]
    physics_rtf = dt / t_step
    print(f"closed loop ({meta['status']}, {meta['sim_time_s']:.1f} s simulated at 0.5 m/s):")
    print(f"  {closed_rtf:6.1f} x real time   ({meta['wall_time_s'] / ticks * 1e6:7.1f} us per 2 ms tick)")
    for part, seconds in meta["timing_s"].items():
        print(f"    {part:22s} {seconds / ticks * 1e6:7.1f} us/tick")
    rest = (
        meta["timing_s"]["state and kinematics"] + meta["timing_s"]["force QP"] + meta["timing_s"]["controller, rest"]
    )
    print("ratios (same run):")
    print(f"  kinematics per tick (conv + update + 4 IK) / physics per tick = {tick_kin / tick_physics:.2f}")
    print(f"  closed-loop throughput / physics-only throughput            = {closed_rtf / physics_rtf:.2f}")
    print(
        f"  controller per tick (state + QP + rest) / physics per tick    = "
        f"{rest / meta['timing_s']['physics']:.2f}   (target: <= 1)"
    )
    if args.sweep_runs:
        sweep_scaling(args.sweep_runs)


def sweep_scaling(n: int) -> None:
    """The same short runs with 1 and with 2 worker processes: sweep throughput ratio."""
    import tempfile

    from controller.gait import BoundingGait
    from pipeline.sweep import run_many

    short = ProtocolSettings(hold_time=0.5, transition_strides=2, settle_strides=2, record_strides=6)
    specs = [RunSpec(speed=0.5, gait=BoundingGait(0.20 + 0.02 * i, 0.5, 0.22), protocol=short) for i in range(n)]
    times = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            run_many(specs, tmp, workers=workers, log="none", quiet=True)
            times[workers] = time.perf_counter() - t0
    print(f"sweep of {n} short runs: 1 worker {times[1]:.1f} s, 2 workers {times[2]:.1f} s")
    print(
        f"  throughput 2 workers / 1 worker                             = {times[1] / times[2]:.2f}   (target: >= 1.8)"
    )


if __name__ == "__main__":
    main()
