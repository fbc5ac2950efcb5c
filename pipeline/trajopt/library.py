"""The trajectory library: every gait's energy-optimal stride at every speed, for every measure, each solve
a folder on disk so that an interrupted library resumes where it stopped.

    <out>/<measure>/<plant>/<gait>/<pass>_v<speed>_<key>/
        nodes.csv       per node: phase, t (s), q, v, a (Pinocchio's coordinates), u (N m, FR FL RR RL),
                        f (N, world frame, per foot)
        phases.csv      per phase: support, duration (s), the landing impulses (N s, per foot)
        meta.json       the problem, the first guess it came from, IPOPT's verdict
        timing.json     the solve's wall-clock time (kept out of the completeness marker and DVC's hashes)
        complete.json   the files' sizes and SHA-256 (``pipeline.study.runs.seal``)

``key`` hashes the problem, the pass, the first guess (the folder it was warm-started from, or the cold
guess), IPOPT's iteration limit and tolerance, and the trajectory code's bytes, so a folder is only ever
reused for the very same solve.  A folder read back is believed only when ``pipeline.study.runs.incomplete``
finds it whole, and its meta names the same key.  The independent checks and the exact COT (``evaluate``)
are recomputed from the nodes whenever a solve is written or read, so a change of the checks never needs a
solve again.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import shutil
import sys
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.study import MachineError
from pipeline.study.runs import incomplete, seal
from pipeline.study.trajectory import TrajectoryDesign
from pipeline.trajopt import check
from pipeline.trajopt.energy import MEASURES
from pipeline.trajopt.model import BASE, NQ
from pipeline.trajopt.problem import Stride, StrideProblem, Transcription
from robot.actuator import ActuatorSettings
from robot.constants import JOINTS, LEGS
from robot.schema import plain

CODE = Path(__file__).parent
TIMING = "timing.json"
ACCEPTED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


#: the modules whose bytes decide a solve's result (the rest of the package schedules and writes solves)
RESULT_MODULES = ("model.py", "schedule.py", "energy.py", "problem.py")


@functools.cache
def code_digest() -> str:
    """The bytes of the code that decides a solve's result: ``RESULT_MODULES``, the gait law and the URDF (read
    once per process, so that a library keeps one identity while it runs)."""
    h = hashlib.sha256()
    for name in RESULT_MODULES:
        h.update(name.encode() + (CODE / name).read_bytes())
    h.update((CODE.parent.parent / "controller" / "gait.py").read_bytes())
    h.update((CODE.parent.parent / "robot" / "a1.urdf").read_bytes())
    return h.hexdigest()


def problem_key(problem: StrideProblem, pass_: str, origin: str, design: TrajectoryDesign) -> str:
    """The solve's identity: its problem, pass, first guess and IPOPT's settings (a solve cut off at one
    iteration limit is not the solve of another), and the code that decides its result."""
    solver = {"max_iter": design.max_iter, "tol": design.tol}
    text = json.dumps(
        {"problem": plain(asdict(problem)), "pass": pass_, "origin": origin, "solver": solver}, sort_keys=True
    )
    return hashlib.sha256((text + code_digest()).encode()).hexdigest()[:10]


# -- one solve on disk ------------------------------------------------------------------------------------
_Q = [f"q_{n}" for n in BASE] + [f"q_{j}" for j in range(6, NQ)]


def _node_frame(stride: Stride) -> pd.DataFrame:
    cols: dict[str, np.ndarray] = {"phase": stride.phase_of_node, "t": stride.t}
    for name, arr in (("q", stride.q), ("v", stride.v), ("a", stride.a)):
        for i in range(NQ):
            cols[f"{name}{i}"] = arr[:, i]
    for j, joint in enumerate(JOINTS):
        cols[f"u_{joint}"] = stride.u[:, j]
    for k, leg in enumerate(LEGS):
        for c, axis in enumerate("xyz"):
            cols[f"f_{leg}_{axis}"] = stride.f[:, k, c]
    return pd.DataFrame(cols)


def _phase_frame(stride: Stride) -> pd.DataFrame:
    rows = []
    for k, phase in enumerate(stride.problem.phases):
        row = {"phase": k, "support": phase.name, "duration": stride.durations[k]}
        for i, leg in enumerate(LEGS):
            for c, axis in enumerate("xyz"):
                row[f"impulse_{leg}_{axis}"] = stride.impulses[k, i, c]
        rows.append(row)
    return pd.DataFrame(rows)


def evaluate(stride: Stride, design: TrajectoryDesign) -> dict:
    """The independent checks and the exact COT of every measure; ``accepted`` and, if not, why."""
    integ = check.integrate(stride)
    closure, speed_error = check.closure(stride)
    cone = check.contacts(stride)
    impact = check.impacts(stride)
    extra = check.terms(stride)
    reasons = []
    if stride.status not in ACCEPTED:
        reasons.append(f"IPOPT: {stride.status}")
    if integ.position > design.check_position:
        reasons.append(f"integration: trunk {integ.position * 1e3:.2f} mm off")
    if integ.angle > design.check_angle:
        reasons.append(f"integration: an angle {integ.angle:.3f} rad off")
    if integ.foot_height > design.check_foot:
        reasons.append(f"integration: a foot down {integ.foot_height * 1e3:.2f} mm off the ground")
    if cone > design.check_force:
        reasons.append(f"a ground force {cone:.3g} N outside the friction cone")
    if closure > 1e-6 or speed_error > 1e-6:
        reasons.append(f"the stride does not close ({closure:.2g}, speed off by {speed_error:.2g} m/s)")
    if impact > 1e-3:
        reasons.append(f"a landing's momentum is off by {impact:.2g} N s")
    if extra > design.check_terms:
        terms = "stance calf, landing velocity, planar or heading, swing profile, trunk floor, body clearance"
        reasons.append(f"the model's terms ({terms}) violated by {extra:.2g}")
    out = {
        "accepted": not reasons,
        "reason": "; ".join(reasons),
        "check_force_N": integ.force,
        "check_position_m": integ.position,
        "check_angle_rad": integ.angle,
        "check_velocity": integ.velocity,
        "check_foot_m": integ.foot_height,
        "check_cone_N": cone,
        "check_impact_Ns": impact,
        "check_terms": extra,
        "closure": closure,
    }
    for m in MEASURES:
        out[f"exact_{m}"] = check.exact_cot(stride, m)
    return out


def write_solve(stride: Stride, folder: Path, key: str, origin: str, design: TrajectoryDesign) -> dict:
    """Write one solve atomically (a temporary folder renamed into place); its meta with ``evaluate``'s."""
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = folder.parent / f".tmp-{folder.name}-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    meta = {
        "key": key,
        "origin": origin,
        "problem": plain(asdict(stride.problem)),
        "status": stride.status,
        "iterations": stride.iterations,
        "objective": stride.objective,
        "stride_duration": stride.stride_duration,
    }
    _node_frame(stride).to_csv(tmp / "nodes.csv", index=False)
    _phase_frame(stride).to_csv(tmp / "phases.csv", index=False)
    (tmp / "meta.json").write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n")
    seal(tmp)
    (tmp / TIMING).write_text(json.dumps({"solve_time_s": stride.solve_time}) + "\n")
    if folder.exists():
        shutil.rmtree(folder)
    os.replace(tmp, folder)
    return meta | evaluate(stride, design)


def read_solve(folder: Path, problem: StrideProblem, key: str, design: TrajectoryDesign) -> tuple[Stride, dict] | None:
    """A solve read back with ``evaluate``'s verdict, or None where the folder is not this solve's, whole and
    intact."""
    if incomplete(folder):
        return None
    meta = json.loads((folder / "meta.json").read_text())
    if meta.get("key") != key:
        return None
    nodes = pd.read_csv(folder / "nodes.csv")
    phases = pd.read_csv(folder / "phases.csv")
    n, count = problem.nodes, len(problem.phases)
    if len(nodes) != n * count or len(phases) != count:
        raise MachineError(f"{folder}: {len(nodes)} nodes and {len(phases)} phases, expected {n * count} and {count}")
    timing = folder / TIMING
    solve_time = json.loads(timing.read_text())["solve_time_s"] if timing.is_file() else float("nan")
    stride = Stride(
        problem=problem,
        durations=phases["duration"].to_numpy(),
        phase_of_node=nodes["phase"].to_numpy(),
        t=nodes["t"].to_numpy(),
        q=nodes[[f"q{i}" for i in range(NQ)]].to_numpy(),
        v=nodes[[f"v{i}" for i in range(NQ)]].to_numpy(),
        a=nodes[[f"a{i}" for i in range(NQ)]].to_numpy(),
        u=nodes[[f"u_{j}" for j in JOINTS]].to_numpy(),
        f=nodes[[f"f_{leg}_{x}" for leg in LEGS for x in "xyz"]].to_numpy().reshape(-1, 4, 3),
        impulses=phases[[f"impulse_{leg}_{x}" for leg in LEGS for x in "xyz"]].to_numpy().reshape(-1, 4, 3),
        status=meta["status"],
        success=meta["status"] in ACCEPTED,
        iterations=meta["iterations"],
        solve_time=solve_time,
        objective=meta["objective"],
    )
    return stride, meta | evaluate(stride, design)


def load(folder: Path, chain: Chain, design: TrajectoryDesign) -> tuple[Stride, dict]:
    """A solve of ``chain`` that the library's table names, read back and checked: whole and intact, and
    keyed as its problem (the chain's at the solve's speed and first guess), pass and origin key it."""
    why = incomplete(folder)
    if why:
        raise MachineError(f"{folder}: {why}")
    meta = json.loads((folder / "meta.json").read_text())
    problem = replace(chain.base, speed=float(meta["problem"]["speed"]), stride_guess=meta["problem"]["stride_guess"])
    key = problem_key(problem, folder.name.split("_v")[0], meta["origin"], design)
    found = read_solve(folder, problem, key, design)
    if found is None:
        raise MachineError(f"{folder}: not a solve of the {chain.gait}'s {chain.measure} chain with this code")
    return found


# -- a chain of solves -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Chain:
    """One gait's strides over the speeds for one measure on one plant."""

    gait: str
    measure: str
    plant: str  # "realistic" (the study's actuator), "ideal", or "anchor" (the anchor's model)
    speeds: tuple[float, ...]
    base: StrideProblem  # at the first speed


def chains(
    design: TrajectoryDesign, actuator: ActuatorSettings, ideal: ActuatorSettings, failure_height: float
) -> list[Chain]:
    """Every chain of the library, the anchor's model and the smoothing check, longest first.
    ``failure_height`` (m) is the study's fall test's trunk height (``protocol.failure.min_height``): the
    library's strides keep the trunk ``design.trunk_margin`` above it, so that none is a fall by that test."""
    trunk_min = failure_height + design.trunk_margin

    def problem(name: str, measure: str, act: ActuatorSettings, speed: float, **changes) -> StrideProblem:
        return replace(problem_defaults(design.sequences[name], measure, act, speed, design), **changes)

    out = []
    for measure in design.measures:
        for name in design.gaits:
            base = problem(
                name, measure, actuator, design.speeds[0], trunk_min=trunk_min, body_clearance=design.body_clearance
            )
            out.append(Chain(name, measure, "realistic", design.speeds, base))
    a = design.anchor
    for name in a.gaits:
        base = problem(
            name, "cot", ideal, a.speeds[0],
            clearance=a.clearance, clearance_share=a.clearance_share, swing_profile=False, pitch_limit=a.pitch,
            trunk_min=a.trunk_min,
            phase_min=a.phase_min,
            stance_calf=tuple(a.stance_calf), planar=True,
            landing_velocity=(a.landing_horizontal, *a.landing_vertical),
        )  # fmt: skip
        out.append(Chain(name, "cot", "anchor", a.speeds, base))
    out.sort(key=lambda c: -len(c.base.phases) * len(c.speeds))
    return out


def problem_defaults(g, measure: str, act: ActuatorSettings, speed: float, design: TrajectoryDesign) -> StrideProblem:
    return StrideProblem(
        gait=g.gait,
        speed=speed,
        measure=measure,
        actuator=act,
        friction=design.friction,
        nodes=design.nodes,
        smoothing=design.smoothing,
        friction_smoothing=design.friction_smoothing,
        clearance=design.clearance,
        swing_profile=design.swing_profile,
        phase_min=design.phase_min,
        phase_max=design.phase_max,
        flight_min=design.flight_min,
        max_step=design.max_step,
        stride_guess=g.stride_guess,
        pitch_limit=design.pitch_limit,
    )


def _best(metas: list[tuple[Stride, dict]], measure: str) -> tuple[Stride, dict] | None:
    ok = [sm for sm in metas if sm is not None and sm[1]["accepted"]]
    return min(ok, key=lambda sm: sm[1][f"exact_{measure}"]) if ok else None


def walk_chain(speeds, cold_guesses, cold_every_speed: bool, one, measure: str) -> tuple[dict, dict]:
    """The order of a chain's solves and where each starts, ``one(pass, speed, origin, start, guess)``
    solving one (a (stride, meta) or None where it is not solved, and its folder).  Up the speeds: the cold
    guesses at the slowest (and at every speed with ``cold_every_speed``), each further speed from the
    cheapest accepted stride below; then down, each speed from the cheapest accepted stride above.
    Returns the solves and their folders by (pass, speed): "up" (at the slowest, the cheaper cold try),
    "cold<j>" (the other cold tries), "down"."""
    results: dict[tuple[str, float], tuple[Stride, dict] | None] = {}
    folders: dict[tuple[str, float], Path] = {}

    def cheapest(speed: float, passes) -> tuple[str, float] | None:
        keys = [k for k in results if k[1] == speed and k[0] in passes]
        best = _best([results[k] for k in keys], measure)
        return next(k for k in keys if results[k] is best) if best is not None else None

    below: tuple[str, float] | None = None
    for i, speed in enumerate(speeds):
        first = i == 0 or below is None
        tries = []
        if first or cold_every_speed:
            tries = [one("cold", speed, f"cold x{guess:g}", None, guess) for guess in cold_guesses]
        if first:
            pick = _best([t[0] for t in tries], measure)
            sm, folder = (pick, next(f for s, f in tries if s is pick)) if pick else tries[0]
        else:
            sm, folder = one("up", speed, folders[below].name, results[below][0], None)
            if sm is None:  # collecting, and this speed is not solved yet: neither are those above it
                break
        for j, (other, where_) in enumerate(tries):  # the other cold tries, in the table too
            if other is not sm:
                results[(f"cold{j}", speed)], folders[(f"cold{j}", speed)] = other, where_
        results[("up", speed)], folders[("up", speed)] = sm, folder
        below = cheapest(speed, {"up", *(f"cold{j}" for j in range(len(tries)))}) or below
    for i in range(len(speeds) - 2, -1, -1):
        speed, above = speeds[i], speeds[i + 1]
        origin = cheapest(above, {"up", "down", *(f"cold{j}" for j in range(len(cold_guesses)))})
        if origin is None:
            continue
        sm, folder = one("down", speed, folders[origin].name, results[origin][0], None)
        results[("down", speed)], folders[("down", speed)] = sm, folder
    return results, folders


def solve_chain(chain: Chain, design: TrajectoryDesign, out: Path, log=print, collect: bool = False) -> list[dict]:
    """Solve (or read back) one chain: the up pass, the down pass; per speed the meta of both passes.
    ``collect``: solve nothing, only read back what has been solved (a solve missing, and those that
    would start from it, are left out)."""
    where = out / chain.measure / chain.plant / chain.gait
    tr: Transcription | None = None
    planned = planned_solves(len(chain.speeds), len(design.cold_guesses), design.cold_every_speed)
    seen = solved = 0  # solves read back or solved, and solved here
    solving_s = 0.0  # the wall-clock seconds of those solved here

    def one(pass_: str, speed: float, origin_name: str, start: Stride | None, guess: float | None):
        nonlocal tr, seen, solved, solving_s
        seen += 1
        problem = (
            replace(chain.base, speed=speed)
            if guess is None
            else replace(chain.base, speed=speed, stride_guess=chain.base.stride_guess * guess)
        )
        key = problem_key(problem, pass_, origin_name, design)
        folder = where / f"{pass_}_v{speed:.2f}_{key}"
        found = read_solve(folder, problem, key, design)
        if found is not None:
            return found, folder
        if collect:
            return None, folder
        if tr is None:
            tr = Transcription(problem)
        tr.at_speed(speed)
        tr.problem = problem
        if start is None:
            tr.guess()
        else:
            tr.warm(start)
        stride = tr.solve(max_iter=design.max_iter, tol=design.tol)
        stride.problem = problem
        meta = write_solve(stride, folder, key, origin_name, design)
        solved += 1
        solving_s += stride.solve_time
        verdict = "accepted" if meta["accepted"] else f"rejected ({meta['reason']})"
        log(
            f"  {chain.gait} {chain.measure} {chain.plant} {pass_} {speed:.2f} m/s: {verdict}, "
            f"{chain.measure} {meta[f'exact_{chain.measure}']:.3f}, {stride.iterations} it, {stride.solve_time:.0f} s "
            f"[{chain_progress(seen, planned, solved, solving_s)}]"
        )
        return (stride, meta), folder

    results, folders = walk_chain(chain.speeds, design.cold_guesses, design.cold_every_speed, one, chain.measure)
    rows = []
    for (pass_, speed), sm in sorted(results.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        if sm is None:
            continue
        stride, meta = sm
        rows.append(_row(chain, pass_, speed, stride, meta, folders[(pass_, speed)], out))
    return rows


def _row(chain: Chain, pass_: str, speed: float, stride: Stride, meta: dict, folder: Path, out: Path) -> dict:
    durations = stride.durations
    row = {
        "gait": chain.gait,
        "measure": chain.measure,
        "plant": chain.plant,
        "speed": speed,
        "pass": "cold" if pass_.startswith("cold") else pass_,
        "folder": str(folder.relative_to(out)),
        "status": meta["status"],
        "accepted": meta["accepted"],
        "reason": meta["reason"],
        "iterations": meta["iterations"],
        "stride_duration": stride.stride_duration,
        "phases": " ".join(p.name for p in stride.problem.phases),
        "durations": " ".join(f"{d:.4f}" for d in durations),
    }
    for leg, name in enumerate(LEGS):
        down = sum(d for d, p in zip(durations, stride.problem.phases, strict=True) if p.support[leg])
        row[f"duty_{name}"] = down / stride.stride_duration
    for k in (
        "check_position_m",
        "check_angle_rad",
        "check_velocity",
        "check_foot_m",
        "check_force_N",
        "check_cone_N",
        "check_impact_Ns",
    ):
        row[k] = meta[k]
    for m in MEASURES:
        row[m] = meta[f"exact_{m}"]
    row["objective"] = meta["objective"]
    return row


def pick(rows: pd.DataFrame) -> pd.DataFrame:
    """Per (gait, measure, plant, speed) the cheaper accepted pass by its own measure; a speed with
    none accepted keeps its up pass, with its reason."""
    out = []
    for _, group in rows.groupby(["gait", "measure", "plant", "speed"], sort=True):
        ok = group[group["accepted"]]
        if len(ok):
            best = ok.loc[ok.apply(lambda r: r[r["measure"]], axis=1).idxmin()]
        else:
            best = group.iloc[0]
        out.append(best)
    return pd.DataFrame(out).reset_index(drop=True)


def planned_solves(speeds: int, cold_guesses: int, cold_every_speed: bool) -> int:
    """The solves ``walk_chain`` asks for over ``speeds`` speeds when every speed has an accepted stride:
    the cold guesses (at every speed, or at the slowest), one up and one down per further speed.  A speed
    without an accepted stride below it adds cold tries; one without one above it drops a down solve."""
    return cold_guesses * (speeds if cold_every_speed else 1) + 2 * (speeds - 1)


def chain_progress(seen: int, planned: int, solved: int, solving_s: float) -> str:
    """One chain's place in its solves: ``seen`` of ``planned`` reached (read back or solved), and the time
    to go at the mean wall-clock time of the ``solved`` ones solved in this process (``solving_s`` s)."""
    left = max(planned - seen, 0)
    eta = f"~{solving_s / solved * left / 60:.0f} min to go" if solved else "time to go unknown"
    return f"{seen}/{planned} of the chain, {left} left, {eta}"


def progress_line(done: int, failed: int, total: int, started: float) -> str:
    elapsed = time.perf_counter() - started
    left = total - done
    eta = elapsed / done * left if done else float("nan")
    return (
        f"[trajopt] chains {done}/{total} done ({failed} with a rejected stride), {left} left, "
        f"~{eta / 60:.0f} min to go"
    )


def _log(line: str) -> None:
    print(line, flush=True, file=sys.stdout)
