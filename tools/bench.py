"""Benchmark: the closed loop against the physics alone, and the controller's cost per tick by part, as
ratios measured within one run.

    ./run bench            (python tools/bench.py [--runs N] [--calls N] [--sweep-runs N] [--warm-runs N]
                            [--paper-sweep])
    ./run bench --prune    (the gait map's searches with and without pruning: [GAIT@SPEED ...]
                            [--prune-trials N] [--prune-out DIR])

Prints per-call costs (median of repeated batches: MuJoCo's step of the standing A1, the Pinocchio
kinematics the compiled per-tick kinematics replaced, the leg FK/IK), then a few closed-loop runs (a
short bound at 0.5 m/s, after one uncounted warm-up run) with MuJoCo's steps timed inside the loop, so
that "physics alone" is the physics of the same bounding motion, and the ratios' median over the runs;
then the sweep's throughput on 2 workers against 1 (cold runs), and a sample of the paper's grid run cold
and from warm starts (``--paper-sweep``: the whole 186-run grid): wall times, simulated time per run, and
whether the two give the same bytes.
Machines are shared and noisy: compare ratios from one run, not absolute times across runs.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

# before mujoco (which loads numpy) and the controller (numba): pipeline pins OpenBLAS and keys numba's cache
import pipeline  # noqa: F401

# isort: split
import mujoco

from controller.kinematics import ChainKinematics, FootKinematics
from controller.protocol import ProtocolSettings
from pipeline.sim.simulate import RunSpec, simulate
from robot.constants import STAND_POSE_LEG
from robot.legs import leg_fk, leg_ik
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
    parser.add_argument("--runs", type=int, default=3, help="closed-loop runs (the ratios' median is printed)")
    parser.add_argument("--sweep-runs", type=int, default=16, help="runs of the 1-vs-2-worker sweep (0: skip)")
    parser.add_argument("--sweep-rounds", type=int, default=3, help="pairs of 1- and 2-worker sweeps")
    parser.add_argument("--controller", default=None, help="a conf/controller preset (default: the study's)")
    parser.add_argument("--warm-runs", type=int, default=8, help="runs per speed of the cold-vs-warm sweep (0: skip)")
    parser.add_argument(
        "--paper-sweep", action="store_true", help="also time the paper's 186-run grid, 2 workers, cold and warm"
    )
    parser.add_argument(
        "--prune",
        nargs="*",
        metavar="GAIT@SPEED",
        help="only the gait map's searches with and without pruning, e.g. bound@0.5 trot@1.5 (none given: the "
        "bound and the trot at 0.5, 1.5 and 2.5 m/s)",
    )
    parser.add_argument("--prune-trials", type=int, default=None, help="trials per timing parameter (the map's)")
    parser.add_argument("--prune-out", default=None, help="keep the searches' folders there (default: temporary)")
    args = parser.parse_args(argv)
    if args.prune is not None:
        searches = args.prune or [f"{g}@{v}" for g in ("bound", "trot") for v in (0.5, 1.5, 2.5)]
        pruned_and_not(searches, args.prune_trials, args.prune_out)
        return

    model = build_mujoco_model()
    data = mujoco.MjData(model)
    index = MujocoIndex.from_model(model)
    reset_to_stand(model, data, index)
    for _ in range(2000):
        mujoco.mj_step(model, data)
    dt = model.opt.timestep
    substeps = round(0.002 / dt)

    t_step = per_call(lambda: mujoco.mj_step(model, data), args.calls)
    pin_model = build_pinocchio_model()
    kin = FootKinematics(pin_model)
    chain = ChainKinematics(pin_model)
    chain.state(data.qpos, data.qvel)  # compiled on first use
    t_pin = per_call(lambda: kin.update(*kin.state_map.mujoco_to_pinocchio(data.qpos, data.qvel)), args.calls)
    t_chain = per_call(lambda: chain.state(data.qpos, data.qvel), args.calls)
    p = leg_fk(STAND_POSE_LEG, 1)
    t_fk = per_call(lambda: leg_fk(STAND_POSE_LEG, 1), args.calls)
    t_ik = per_call(lambda: leg_ik(p, 1), args.calls)
    print(f"physics step {dt * 1e3:.2f} ms, control tick 2 ms = {substeps} physics steps")
    print(
        f"  MuJoCo mj_step (standing A1)                  {t_step * 1e6:8.2f} us   {1 / t_step:10.0f} steps/s"
        f"   {1 / t_step * dt:6.1f} x real time"
    )
    print(f"  Pinocchio: state conversion + foot kinematics {t_pin * 1e6:8.2f} us   (the reference, tests)")
    print(f"  compiled state + kinematics (ChainKinematics) {t_chain * 1e6:8.2f} us   (the loop's)")
    print(f"  closed-form leg FK                            {t_fk * 1e6:8.2f} us")
    print(f"  closed-form leg IK                            {t_ik * 1e6:8.2f} us")
    # closed loop: the bounding controller driving the plant (a short bound at 0.5 m/s), a few times: the
    # ratios are taken within each run (the machines are shared), their median printed last
    # the study's controller (conf/: the reference controller), or --controller's preset
    from pipeline.study.config import study_from_config
    from pipeline.study.params import composed

    study = study_from_config(composed([f"controller={args.controller}"] if args.controller else []))
    protocol = ProtocolSettings(hold_time=1.0, settle_strides=5, record_strides=10)
    spec = study.run_spec(speed=0.5, protocol=protocol)
    print(f"closed loop: the study's controller (stance law {spec.controller.stance_law!r})")
    # a first, uncounted run: the one-off costs (compiled code loaded from its cache, first touch of
    # memory) are not the loop's per-tick cost
    simulate(spec)
    ratios = []
    for run in range(args.runs):
        ratios.append(closed_loop(spec, run, standing_step=t_step))
    print(f"ratios, median of {args.runs} runs (each measured within one run):")
    names = (
        ("controller / physics", "controller per tick (state + QP + MPC + rest) / MuJoCo steps per tick", ""),
        ("closed / physics", "closed-loop throughput / physics-only throughput (same motion)", ">= 0.25"),
        ("controller / plant", "controller per tick / plant per tick (steps + physics-rate accounting)", ""),
        ("closed / plant", "closed-loop throughput / plant-only throughput", ""),
        ("closed / standing", "closed-loop throughput / mj_step of the standing A1", ""),
    )
    for key, text, target in names:
        value = statistics.median(r[key] for r in ratios)
        verdict = ""
        if target:  # judged on the unrounded median: 0.246 prints as 0.25 but misses ">= 0.25"
            verdict = f"   (target: {target}: {'met' if value >= float(target.split()[-1]) else 'missed'})"
        print(f"  {text:74s} = {value:5.3f}" + verdict)
    if args.sweep_runs:
        sweep_scaling(args.sweep_runs, args.sweep_rounds)
    if args.warm_runs:
        specs = paper_grid_specs()
        per_speed = len(specs) // 3
        step = max(1, per_speed // args.warm_runs)
        sample = [sp for k in range(3) for sp in specs[k * per_speed : (k + 1) * per_speed : step][: args.warm_runs]]
        cold_and_warm(sample, f"a sample of the paper's grid ({args.warm_runs} runs per speed)")
    if args.paper_sweep:
        cold_and_warm(paper_grid_specs(), "the paper's grid", target_min=4.0)


def closed_loop(spec: RunSpec, run: int, standing_step: float) -> dict[str, float]:
    """One closed-loop run with MuJoCo's steps timed: its cost per control tick by part, and ratios."""
    result = simulate(spec, time_steps=True)
    meta = result.meta
    dt = spec.sim.timestep
    ticks = meta["sim_time_s"] / spec.sim.control_dt
    timing = {k: v / ticks for k, v in meta["timing_s"].items()}  # s per tick
    total = meta["wall_time_s"] / ticks
    steps = timing["MuJoCo steps"]
    controller = timing["state and kinematics"] + timing["force QP"] + timing["MPC plans"] + timing["controller, rest"]
    loop = total - timing["physics"] - controller
    print(
        f"closed loop, run {run + 1} ({meta['status']}, {meta['sim_time_s']:.1f} s simulated at {spec.speed} m/s): "
        f"{meta['sim_time_s'] / meta['wall_time_s']:5.1f} x real time, {total * 1e6:6.1f} us per 2 ms tick"
    )
    rows = (
        ("physics: MuJoCo steps", steps),
        ("physics: plant calls and accounting (work, sensors)", timing["physics"] - steps),
        ("controller: state and kinematics", timing["state and kinematics"]),
        ("controller: force QP (PIQP), every tick", timing["force QP"]),
        (f"controller: MPC plans ({meta['mpc_solves']} solves)", timing["MPC plans"]),
        ("controller: rest", timing["controller, rest"]),
        ("loop: log row, failure checks, protocol", loop),
    )
    for name, seconds in rows:
        print(f"    {name:44s} {seconds * 1e6:7.1f} us/tick")
    substeps = round(spec.sim.control_dt / dt)
    return {
        "controller / physics": controller / steps,
        "closed / physics": steps / total,
        "controller / plant": controller / timing["physics"],
        "closed / plant": timing["physics"] / total,
        "closed / standing": substeps * standing_step / total,
    }


def sweep_scaling(n: int, rounds: int = 3) -> None:
    """The same runs with 1 and with 2 worker processes: sweep throughput ratio.  Each run simulates
    about 9 s (20 recorded strides), so that the pool's fixed costs weigh as little as in a real sweep.
    ``rounds`` pairs of sweeps, in alternating order (1-2, 2-1, ...) so that a slow spell of the shared
    machine falls on both; the median of the pairs' ratios is printed."""
    import tempfile

    from controller.gait import Gait
    from pipeline.study.sweep import run_many

    protocol = ProtocolSettings(hold_time=0.5, transition_strides=2, settle_strides=2, record_strides=20)
    from pipeline.study.config import study_from_config
    from pipeline.study.params import composed

    study = study_from_config(composed())
    specs = [study.run_spec(speed=0.5, gait=Gait(0.20 + 0.01 * i, 0.5, 0.22), protocol=protocol) for i in range(n)]

    def sweep(workers: int) -> float:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            run_many(specs, tmp, workers=workers, log="none", quiet=True, warm=False)
            return time.perf_counter() - t0

    ratios = []
    for r in range(rounds):
        order = (1, 2) if r % 2 == 0 else (2, 1)
        times = {workers: sweep(workers) for workers in order}
        ratios.append(times[1] / times[2])
        print(
            f"sweep of {n} runs, pair {r + 1}: 1 worker {times[1]:.1f} s, 2 workers {times[2]:.1f} s: {ratios[-1]:.2f}"
        )
    print(
        f"  throughput 2 workers / 1 worker, median of {rounds} pairs          = {statistics.median(ratios):.2f}"
        "   (target: >= 1.8)"
    )


def paper_grid_specs() -> list[RunSpec]:
    """The paper's own grid (gamma 0.14-0.70, phi 0.30-0.70, T 0.14-0.40 s, steps 0.02, at 0.5, 1.5 and
    2.5 m/s: 186 runs) with the study's controller and protocol, speed by speed."""
    from pipeline.study.config import GAIT_PARAMETERS, grid_specs, study_from_config
    from pipeline.study.design import Grid
    from pipeline.study.params import composed

    study = study_from_config(composed())
    grids = dict(
        zip(GAIT_PARAMETERS, (Grid(0.14, 0.70, 0.02), Grid(0.30, 0.70, 0.02), Grid(0.14, 0.40, 0.02)), strict=True)
    )
    return grid_specs(study.run_spec(), grids, [0.5, 1.5, 2.5], "bench")


def cold_and_warm(specs: list[RunSpec], what: str, target_min: float | None = None) -> None:
    """``specs`` on 2 workers from the stand (cold) and from warm starts (``pipeline.study.warmstart``,
    an empty snapshot folder: the snapshots' own cost counted), in one benchmark: wall times, simulated
    time per run, and whether every run's strides and energy files are the same bytes."""
    import tempfile
    from pathlib import Path

    from pipeline.study.runs import read_meta
    from pipeline.study.sweep import run_many

    with tempfile.TemporaryDirectory() as tmp:
        out = {}
        walls = {}
        for mode in ("cold", "warm"):
            t0 = time.perf_counter()
            warm = Path(tmp) / "snapshots" if mode == "warm" else False
            names = run_many(specs, Path(tmp) / mode, workers=2, log="none", quiet=True, warm=warm)
            walls[mode] = time.perf_counter() - t0
            out[mode] = names
        simulated = {}
        for mode in ("cold", "warm"):
            metas = [read_meta(Path(tmp) / mode / n) for n in out[mode]]
            simulated[mode] = sum(m.get("sim_time_s", 0.0) - m.get("warm_start_s", 0.0) for m in metas) / len(metas)
        snapshots = len(list((Path(tmp) / "snapshots").glob("*.snapshot")))
        same, differ = 0, []
        for n in out["cold"]:
            a, b = Path(tmp) / "cold" / n, Path(tmp) / "warm" / n
            files = [f for f in ("strides.csv", "energy.csv") if (a / f).exists() or (b / f).exists()]
            status = read_meta(a)["status"], read_meta(b)["status"]
            equal = status[0] == status[1] and all(
                (a / f).exists() and (b / f).exists() and (a / f).read_bytes() == (b / f).read_bytes() for f in files
            )
            same += equal
            if not equal:
                differ.append(f"{n} ({status[0]} cold, {status[1]} warm)")
    n = len(out["cold"])  # distinct runs (a grid's default gait is in each of its lines: one run)
    print(f"{what}: {n} runs on 2 workers, cold (from the stand) and warm ({snapshots} snapshots made)")
    target = f"   (target: <= {target_min} min)" if target_min else ""
    print(
        f"  wall time        cold {walls['cold']:7.1f} s   warm {walls['warm']:7.1f} s   warm / cold = "
        f"{walls['warm'] / walls['cold']:.2f}{target}"
    )
    print(
        f"  simulated / run  cold {simulated['cold']:7.2f} s   warm {simulated['warm']:7.2f} s   saving "
        f"{1 - simulated['warm'] / simulated['cold']:.0%}   (target: >= 40 %)"
    )
    print(f"  runs with the same strides and energy bytes, cold and warm: {same} of {n}")
    for d in differ:
        print(f"    differs: {d}")


def pruned_and_not(searches: list[str], per_parameter: int | None, keep: str | None) -> None:
    """The gait map's searches (``pipeline.optimise.gaits.optimise`` at the map's configuration and seed)
    run twice, without pruning and with it (``gait_map.prune``), in one benchmark: per search the wall time,
    the simulated time, the trials pruned, and the best feasible single trial found; then the ratios."""
    import dataclasses
    import tempfile
    from pathlib import Path

    from pipeline.optimise.gaits import optimise, search_space
    from pipeline.optimise.search import best_feasible
    from pipeline.study.config import study_from_config
    from pipeline.study.params import composed
    from pipeline.study.runs import is_complete, read_meta
    from pipeline.study.warmstart import warm_start

    base = study_from_config(composed())
    design = base.gait_map
    if per_parameter:
        design = dataclasses.replace(design, trials_per_parameter=per_parameter)
    jobs = []
    for text in searches:
        gait, _, speed = text.partition("@")
        jobs.append((gait, float(speed)))

    def simulated(folder: Path) -> float:
        runs = [d for d in (folder / "runs").iterdir() if d.is_dir() and is_complete(d)] if folder.exists() else []
        return sum(read_meta(d).get("sim_time_s", 0.0) - read_meta(d).get("warm_start_s", 0.0) for d in runs)

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(keep or tmp)
        rows = []
        for gait, speed in jobs:
            budget = design.trials_per_parameter * len(search_space(design, gait))
            row = {"search": f"{gait} at {speed:g} m/s", "trials": budget}
            # the warm start both arms continue from, made before either is timed
            warm_start(base.gait_map_study(speed).run_spec(speed=speed))
            for prune in (False, True):
                cfg = dataclasses.replace(base, gait_map=dataclasses.replace(design, prune=prune))
                at = cfg.gait_map_study(speed)
                out = root / ("pruned" if prune else "unpruned") / f"{gait}_v{speed:g}"
                t0 = time.perf_counter()
                study, _, _ = optimise(at, speed, gait, out, budget, design.seed, workers=design.workers)
                arm = "pruned" if prune else "whole"
                row[f"{arm}_wall_s"] = time.perf_counter() - t0
                row[f"{arm}_sim_s"] = simulated(out)
                best = best_feasible(study)
                row[f"{arm}_best"] = best[0][1] if best else float("nan")
                row[f"{arm}_pruned"] = sum(t.state.name == "PRUNED" for t in study.trials)
            rows.append(row)
            print(
                f"  {row['search']:18s} {budget:3d} trials   whole {row['whole_wall_s']:6.0f} s, best "
                f"{row['whole_best']:.3f}   pruned {row['pruned_wall_s']:6.0f} s ({row['pruned_pruned']} pruned), "
                f"best {row['pruned_best']:.3f}   wall pruned / whole = "
                f"{row['pruned_wall_s'] / row['whole_wall_s']:.2f}",
                flush=True,
            )
    wall = sum(r["pruned_wall_s"] for r in rows) / sum(r["whole_wall_s"] for r in rows)
    sim = sum(r["pruned_sim_s"] for r in rows) / sum(r["whole_sim_s"] for r in rows)
    better = sum(r["pruned_best"] <= r["whole_best"] * 1.01 for r in rows)
    print(f"the gait map's searches, {len(rows)} of them, seed {design.seed}, {design.workers} workers:")
    print(f"  wall time, pruned / whole                       = {wall:.2f}")
    print(f"  simulated time, pruned / whole                  = {sim:.2f}")
    print(f"  searches whose pruned best is within 1 % of the whole search's or better: {better} of {len(rows)}")


if __name__ == "__main__":
    main()
