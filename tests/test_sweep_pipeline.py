"""A tiny end-to-end sweep: configuration -> runs -> aggregation -> figures -> claims; resume after an
interruption; the Hydra multirun path."""

from __future__ import annotations

import importlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest
from omegaconf import OmegaConf

from controller.bounding import ControllerParams
from pipeline.study.params import ROOT, composed

#: the impulse law (``ControllerParams``' defaults): the cheapest closed loop, for tests of the machinery
IMPULSE = ControllerParams()


def stages(argv: list[str]) -> None:
    """Run the stage ``argv[0]`` (``pipeline.stages.<name>``) with the rest as its arguments."""
    importlib.import_module(f"pipeline.stages.{argv[0]}").main(argv[1:])


# a short protocol on ideal torque sources: the pipeline's mechanics are under test here, and on the A1's
# actuator the speed takes longer than these strides to settle within the faithful test's 3 %
SHORT = [
    "sweep=tiny",
    "actuator=ideal",
    "protocol.hold_time=0.4",
    "protocol.transition_strides=2",
    "protocol.settle_strides=2",
    "protocol.record_strides=4",
]


def run_claims(params, sweep, out, metrics, hardware=None) -> None:
    args = ["claims", "--params", str(params), "--sweep", str(sweep), "--out", str(out), "--metrics", str(metrics)]
    stages(args + (["--hardware", str(hardware)] if hardware else []))


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    root = tmp_path_factory.mktemp("tiny")
    params = root / "params.yaml"
    OmegaConf.save(OmegaConf.create(composed(SHORT)), params)
    stages(["sweep", "--params", str(params), "--out", str(root / "sweep")])
    return root, params


def test_tiny_sweep_end_to_end(tiny):
    root, params = tiny
    runs = pd.read_csv(root / "sweep" / "runs.csv")
    strides = pd.read_csv(root / "sweep" / "strides.csv")
    assert len(runs) == 3  # gamma 0.22/0.24 and T 0.22/0.24 share the default run
    assert (runs["sim_status"] == "ok").all(), runs["reason"].tolist()
    assert runs["status"].isin(["faithful", "unfaithful"]).all()  # the verdict of each run
    assert {"median_cot", "measured_duty_factor", "measured_hip_height_rms"} <= set(runs)
    assert {"cot", "cot_positive", "cot_electrical", "duty_factor", "run", "cmd_stride_duration"} <= set(strides)
    assert strides.groupby("run").size().min() >= 4
    assert strides["cot"].between(0.2, 20).all()
    stages(["figures", "--params", str(params), "--sweep", str(root / "sweep"), "--out", str(root / "fig")])
    for name in ("fig3_cot.png", "fig4_power.png", "fig1_footfall.png"):
        assert (root / "fig" / name).stat().st_size > 10_000
    run_claims(params, root / "sweep", root / "claims.md", root / "metrics.json")
    text = (root / "claims.md").read_text()
    assert (
        "| speed (m/s) | parameter | paper | reference, A1 actuator: measured | reference, A1 actuator: verdict |"
        in text
    )
    assert "Rules (faithful runs only" in text
    metrics = json.loads((root / "metrics.json").read_text())
    assert metrics["runs"] == 3 == metrics["runs_faithful"] + metrics["runs_unfaithful"] + metrics["runs_failed"]
    best = metrics["v0.5"]["duty_factor"]["best_value"]
    # an optimum is only read from faithful runs
    assert best in (0.22, 0.24) if metrics["runs_faithful"] else best is None


def test_figures_without_sweep_tables_name_the_file(tiny, tmp_path):
    _, params = tiny
    with pytest.raises(SystemExit, match=r"runs\.csv is missing"):
        stages(["figures", "--params", str(params), "--sweep", str(tmp_path), "--out", str(tmp_path / "fig")])
    (tmp_path / "runs.csv").write_text("\n")
    (tmp_path / "strides.csv").write_text("\n")
    with pytest.raises(SystemExit, match=r"runs\.csv holds no runs"):
        stages(["figures", "--params", str(params), "--sweep", str(tmp_path), "--out", str(tmp_path / "fig")])


def test_same_configuration_same_numbers(tiny):
    root, params = tiny
    out = root / "again"
    stages(["sweep", "--params", str(params), "--out", str(out)])
    a = pd.read_csv(root / "sweep" / "strides.csv").sort_values(["run", "stride"]).reset_index(drop=True)
    b = pd.read_csv(out / "strides.csv").sort_values(["run", "stride"]).reset_index(drop=True)
    pd.testing.assert_frame_equal(a, b)


def test_sweep_stage_removes_runs_of_an_earlier_code(tiny):
    """A run folder whose name (digest) the finished sweep does not produce is stale: removed, and
    said; the sweep's own runs stay untouched."""
    root, params = tiny
    out = root / "prune"
    stages(["sweep", "--params", str(params), "--out", str(out)])
    current = sorted(p.name for p in (out / "runs").iterdir())
    stale = out / "runs" / (current[0][:-10] + "0123456789")
    shutil.copytree(out / "runs" / current[0], stale)
    older = out / "runs" / (current[0][:-10] + "9876543210")  # a folder of a code that wrote no marker
    shutil.copytree(out / "runs" / current[0], older)
    (older / "complete.json").unlink()
    mtimes = {n: (out / "runs" / n / "meta.json").stat().st_mtime for n in current}
    stages(["sweep", "--params", str(params), "--out", str(out)])
    assert not stale.exists() and not older.exists()
    assert sorted(p.name for p in (out / "runs").iterdir()) == current
    assert all((out / "runs" / n / "meta.json").stat().st_mtime == t for n, t in mtimes.items())


def test_resume_recomputes_only_unfinished_runs(tiny):
    root, params = tiny
    out = root / "resume"
    cmd = [sys.executable, "-m", "pipeline.stages.sweep", "--params", str(params), "--out", str(out)]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
    deadline = time.time() + 120
    runs_dir = out / "runs"
    while time.time() < deadline:
        done = [p for p in runs_dir.glob("v*") if (p / "meta.json").exists()] if runs_dir.exists() else []
        if done:
            break
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    finished = {p.name: (p / "meta.json").stat().st_mtime for p in runs_dir.glob("v*") if (p / "meta.json").exists()}
    assert 1 <= len(finished) < 3
    rerun = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stdout + rerun.stderr
    assert f"{len(finished)} already done, {3 - len(finished)} to run" in rerun.stdout
    for name, mtime in finished.items():
        assert (runs_dir / name / "meta.json").stat().st_mtime == mtime  # not recomputed
    assert len(pd.read_csv(out / "runs.csv")) == 3


def multirun(tmp_path, out, *overrides: str, timeout: int) -> None:
    """`pipeline.run -m` over duty factors 0.22 and 0.24 (short protocol), into ``out``; must succeed."""
    cmd = [sys.executable, "-m", "pipeline.run", "-m", *overrides, "gait.duty_factor=0.22,0.24"]
    cmd += [f"run.out_dir={out}", "run.save_log=false", *SHORT[1:], f"hydra.sweep.dir={tmp_path / 'hydra'}"]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]


@pytest.mark.integration
def test_hydra_multirun_then_aggregate(tmp_path):
    out = tmp_path / "runs"
    multirun(tmp_path, out, timeout=600)
    assert len([p for p in out.iterdir() if (p / "meta.json").exists()]) == 2
    stages(["aggregate", "--runs", str(out), "--out", str(tmp_path / "agg")])
    runs = pd.read_csv(tmp_path / "agg" / "runs.csv")
    assert sorted(runs["duty_factor"]) == [0.22, 0.24] and (runs["sim_status"] == "ok").all()
    # the multirun wrote the same table of its own runs into its folder
    own = pd.read_csv(tmp_path / "hydra" / "runs.csv")
    key = ["run"]
    pd.testing.assert_frame_equal(
        own.drop(columns="path").sort_values(key, ignore_index=True),
        runs.drop(columns="path").sort_values(key, ignore_index=True),
    )


@pytest.mark.integration
def test_cluster_launcher_path_locally(tmp_path):
    """The submitit launcher (the cluster path) run with submitit_local."""
    out = tmp_path / "runs"
    multirun(tmp_path, out, "hydra/launcher=local_submitit", timeout=900)
    metas = [json.loads((p / "meta.json").read_text()) for p in out.iterdir() if (p / "meta.json").exists()]
    assert len(metas) == 2 and all(m["status"] == "ok" for m in metas)


def test_treadmill_ingest_fig5_and_hardware_claims(tiny, tmp_path):
    root, _ = tiny
    params = tmp_path / "params.yaml"
    overrides = SHORT + [
        "treadmill.duty_factor.start=0.22",
        "treadmill.duty_factor.stop=0.26",
        "treadmill.phase_shift.start=0.50",
        "treadmill.phase_shift.stop=0.50",
        "treadmill.stride_duration.start=0.22",
        "treadmill.stride_duration.stop=0.22",
    ]
    OmegaConf.save(OmegaConf.create(composed(overrides)), params)
    stages(["treadmill", "--params", str(params), "--out", str(tmp_path / "tm")])
    logs = sorted(p for p in (tmp_path / "tm").iterdir() if p.is_dir())
    assert len(logs) == 2 and all((p / "tauM11.txt").exists() and (p / "run.yaml").exists() for p in logs)
    # a broken "real" log beside them: reported as invalid, not dropped
    raw = tmp_path / "raw"
    shutil.copytree(logs[0], raw / "broken")
    (raw / "broken" / "q4.txt").write_text("1.0\nnot-a-number\n")
    stages(["ingest", "--logs", str(raw), str(tmp_path / "tm"), "--out", str(tmp_path / "hw")])
    runs = pd.read_csv(tmp_path / "hw" / "runs.csv")
    assert runs["status"].isin(["faithful", "unfaithful"]).sum() == 2
    invalid = runs[runs["status"] == "invalid"]
    assert len(invalid) == 1 and "q4.txt:2: not a number" in invalid["reason"].iloc[0]
    strides = pd.read_csv(tmp_path / "hw" / "strides.csv")
    assert strides["cot"].between(0.2, 30).all() and (strides["source"] == "simulated").all()
    stages(["fig5", "--params", str(params), "--hardware", str(tmp_path / "hw"), "--out", str(tmp_path / "fig5.png")])
    assert (tmp_path / "fig5.png").stat().st_size > 10_000
    run_claims(params, root / "sweep", tmp_path / "claims.md", tmp_path / "m.json", hardware=tmp_path / "hw")
    text = (tmp_path / "claims.md").read_text()
    assert "Hardware claims (section IV.C)" in text and "1 log(s) did not validate" in text
    assert "Treadmill against ground simulation, both on the A1" in text


def test_a_worker_killed_by_a_signal_is_a_failed_run_and_the_sweep_goes_on(tmp_path, monkeypatch):
    """One run's worker process dies (SIGKILL, as a crash of native code would): that run is a failed run
    with the reason, the others finish."""
    import pipeline.study.sweep as sweep_module
    from controller.gait import Gait
    from controller.protocol import ProtocolSettings
    from pipeline.sim.simulate import RunSpec
    from pipeline.study.runs import read_meta

    real = sweep_module.simulate

    def deadly(spec, **kwargs):
        if spec.gait.duty_factor == 0.24:
            os.kill(os.getpid(), signal.SIGKILL)
        return real(spec, **kwargs)

    monkeypatch.setattr(sweep_module, "simulate", deadly)  # the workers are forked: they see it
    protocol = ProtocolSettings(hold_time=0.2, transition_strides=1, settle_strides=1, record_strides=2)
    specs = [RunSpec(gait=Gait(duty_factor=g), protocol=protocol, controller=IMPULSE) for g in (0.22, 0.24, 0.26)]
    names = sweep_module.run_many(specs, tmp_path, workers=2, log="none", quiet=True)
    metas = [read_meta(tmp_path / n) for n in names]
    assert [m["status"] for m in metas] == ["ok", "failed", "ok"]
    assert "worker process died" in metas[1]["reason"] and "SIGKILL" in metas[1]["reason"]
    assert not list(tmp_path.glob(".running-*"))


def test_a_mujoco_error_is_a_failed_run(monkeypatch):
    """MuJoCo's fatal error (here a starved arena) ends the run as failed with MuJoCo's message."""
    import pipeline.sim.simulate as sim
    from controller.protocol import ProtocolSettings
    from robot.model import build_mujoco_spec

    def starved(scene, timestep, contact):
        spec = build_mujoco_spec(scene, timestep, contact)
        spec.memory = 20000
        return spec.compile()

    monkeypatch.setattr(sim, "build_mujoco_model", starved)
    result = sim.simulate(
        sim.RunSpec(protocol=ProtocolSettings(hold_time=0.2, settle_strides=1, record_strides=1), controller=IMPULSE)
    )
    assert result.meta["status"] == "failed" and result.meta["reason"].startswith("MuJoCo error:")


def test_the_sweep_summary_counts_each_line_and_names_its_cheapest_faithful_run():
    import pandas as pd

    from controller.gait import Gait
    from pipeline.study.sweep import summary_table

    d = Gait()  # the default gait: gamma 0.22, phi 0.5, T 0.22 s
    rows = [
        (0.5, d.duty_factor, 0.5, d.stride_duration, "faithful", 2.0),  # the default: in every line
        (0.5, 0.30, 0.5, d.stride_duration, "faithful", 1.5),
        (0.5, 0.40, 0.5, d.stride_duration, "unfaithful", 1.0),  # cheaper but not faithful: not the lowest
        (0.5, 0.50, 0.5, d.stride_duration, "failed", None),
        (0.5, d.duty_factor, 0.4, d.stride_duration, "faithful", 2.5),
    ]
    columns = ["speed", "duty_factor", "phase_shift", "stride_duration", "status", "median_cot"]
    runs = pd.DataFrame(rows, columns=columns)
    text = summary_table(runs, d)
    lines = {line.split()[1]: line.split() for line in text.splitlines()[2:]}
    assert lines["duty_factor"][3:] == ["4", "2", "1", "1", "1.500", "0.30"]
    assert lines["phase_shift"][3:] == ["2", "2", "0", "0", "2.000", "0.50"]
    assert "stride_duration" not in lines  # only the default run: no line


@pytest.mark.integration
def test_a_sweep_through_submitit_is_the_same_sweep(tmp_path):
    """The SLURM code path (a submitit job array) on this machine, with submitit's local executor: the same
    run folders and numbers as the local worker pool; a finished sweep is read back, not submitted."""
    from controller.gait import Gait
    from controller.protocol import ProtocolSettings
    from pipeline.sim.simulate import RunSpec
    from pipeline.study.runs import read_energy, read_meta
    from pipeline.study.sweep import run_many

    protocol = ProtocolSettings(hold_time=0.2, transition_strides=1, settle_strides=1, record_strides=2)
    specs = [RunSpec(gait=Gait(duty_factor=g), protocol=protocol, controller=IMPULSE) for g in (0.22, 0.26)]
    local = run_many(specs, tmp_path / "local", workers=2, log="none", quiet=True)
    cluster = run_many(specs, tmp_path / "cluster", log="none", quiet=True, launcher="submitit_local")
    assert local == cluster
    for n in local:
        assert read_meta(tmp_path / "cluster" / n)["status"] == read_meta(tmp_path / "local" / n)["status"] == "ok"
        assert read_energy(tmp_path / "cluster" / n).equals(read_energy(tmp_path / "local" / n))
    assert list((tmp_path / "cluster" / ".submitit").iterdir())  # the jobs' logs
    again = run_many(specs, tmp_path / "cluster", log="none", quiet=True, launcher="submitit_local")
    assert again == cluster


def test_slurm_without_a_cluster_is_a_one_line_error(tmp_path, monkeypatch):
    import shutil
    import subprocess
    import sys

    from pipeline.sim.simulate import RunSpec
    from pipeline.study.config import ConfigError
    from pipeline.study.sweep import run_many

    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(ConfigError, match="sweep.launcher=slurm needs a SLURM cluster"):
        run_many([RunSpec()], tmp_path, quiet=True, launcher="slurm")
    monkeypatch.undo()
    if shutil.which("srun"):
        pytest.skip("this machine has SLURM")
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline.run", "-m", "hydra/launcher=cluster", "gait.phase_shift=0.4,0.5"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "configuration error: hydra/launcher=cluster needs a SLURM cluster, and this machine has no sbatch/srun "
        "on PATH (hydra/launcher=local_submitit runs the same jobs here)"
    ]


def test_the_sweep_s_workers_end_with_a_sweep_killed_outright(tmp_path):
    # a parent that starts a pool with the sweep's worker initializer, prints its worker's pid and is then
    # killed with SIGKILL (no handler of its own runs): the kernel must end the idle worker too
    script = (
        "import os, sys, time\n"
        "from concurrent.futures import ProcessPoolExecutor\n"
        "from pipeline.study.sweep import _leave_interrupts_to_the_sweep\n"
        "pool = ProcessPoolExecutor(1, initializer=_leave_interrupts_to_the_sweep)\n"
        "print(pool.submit(os.getpid).result(), flush=True)\n"
        "time.sleep(60)\n"
    )
    parent = subprocess.Popen([sys.executable, "-c", script], cwd=ROOT, stdout=subprocess.PIPE, text=True)
    worker = int(parent.stdout.readline())
    os.kill(worker, 0)  # alive while its sweep is
    parent.kill()
    parent.wait(timeout=10)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        try:
            os.kill(worker, 0)
        except ProcessLookupError:
            return
        try:  # reaped by init, or still a zombie child of nobody we can wait on
            if open(f"/proc/{worker}/stat").read().split()[2] == "Z":
                return
        except FileNotFoundError:
            return
        time.sleep(0.1)
    os.kill(worker, signal.SIGKILL)
    pytest.fail("the worker outlived its sweep by 10 s")
