"""The cluster path on a real SLURM: a single-node cluster (``tools/slurm_cluster.sh``: MUNGE, slurmdbd on
MariaDB, slurmctld, slurmd) started for this module and stopped after it.  The sweep stage's job array gives
the local sweep's bytes; a job cancelled with ``scancel`` keeps nothing of its run, stops the sweep with one
line naming it, and the same command resumes to the local bytes; a Hydra multirun with
``hydra/launcher=cluster`` and an optimiser's batch run on it.  ``./run test-slurm`` (and ``.ci/run``) runs
this tier; it is skipped, saying why, where SLURM's packages are not installed or the daemons cannot run as
root."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
from omegaconf import OmegaConf

from pipeline.study.params import composed
from pipeline.study.runs import TIMING, is_complete

pytestmark = pytest.mark.slurm

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "tools" / "slurm_cluster.sh"
DAEMONS = ("munged", "mariadbd", "mariadb", "slurmdbd", "slurmctld", "slurmd", "sbatch", "sacct", "scancel", "squeue")
# the tiny study on ideal torque sources (as the end-to-end tests): the cluster path is under test here
SHORT = ["sweep=tiny", "actuator=ideal"]


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    missing = [d for d in DAEMONS if not shutil.which(d)]
    if missing:
        pytest.skip(f"no SLURM on this machine ({', '.join(missing)} missing; ./run test-slurm installs it as root)")
    if os.geteuid() != 0:
        pytest.skip("the single-node cluster's daemons run as root, and this user is not")
    folder = tmp_path_factory.mktemp("slurm")
    try:
        started = subprocess.run([SCRIPT, "start", folder], capture_output=True, text=True, timeout=300)
        assert started.returncode == 0, f"the cluster did not start: {started.stderr[-3000:]}"
        with pytest.MonkeyPatch.context() as env:
            env.setenv("SLURM_CONF", str(folder / "slurm.conf"))
            yield folder
    finally:
        subprocess.run([SCRIPT, "stop", folder], capture_output=True, timeout=300)


def states() -> dict[str, str]:
    """The accounting's state of every job and array task so far (sacct): id -> state.  A job's result
    reaches its submitter just before the job ends, so the states are read once none is pending or running
    (within half a minute)."""
    for _ in range(60):
        out = subprocess.run(
            ["sacct", "-X", "-n", "-P", "-o", "JobID,State"], capture_output=True, text=True, check=True
        ).stdout
        seen = dict(line.split("|", 1) for line in out.splitlines() if line)
        if not {"PENDING", "RUNNING", "COMPLETING"} & set(seen.values()):
            break
        time.sleep(0.5)
    return seen


def folder_bytes(path: Path) -> dict[str, bytes]:
    """Every file of a sweep's output (tables and run folders) but the run clocks and submitit's logs; the
    run table's paths (relative to the working folder) with the output folder's own name taken out."""
    own = f"/{path.name}/".encode()
    return {
        str(p.relative_to(path)): p.read_bytes().replace(own, b"/OUT/")
        for p in sorted(path.rglob("*"))
        if p.is_file() and p.name != TIMING and ".submitit" not in p.parts
    }


def stage(params: Path, out: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "pipeline.stages.sweep", "--params", str(params), "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=1200,
    )


def test_the_sweep_stage_as_a_job_array_gives_the_local_sweep(cluster, tmp_path):
    before = set(states())
    tables = {}
    for launcher in ("local", "slurm"):
        params = tmp_path / f"{launcher}.yaml"
        OmegaConf.save(OmegaConf.create(composed([*SHORT, f"sweep.launcher={launcher}"])), params)
        proc = stage(params, tmp_path / launcher)
        assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
        tables[launcher] = folder_bytes(tmp_path / launcher)
    assert tables["slurm"] == tables["local"]
    seen = {k: v for k, v in states().items() if k not in before}
    print("jobs:", seen)
    assert seen and set(seen.values()) == {"COMPLETED"}
    assert any("_" in job for job in seen)  # array tasks
    assert (tmp_path / "slurm" / "runs" / ".submitit").is_dir() or any((tmp_path / "slurm").rglob(".submitit"))


def _cancel_a_running_task(cancelled: list[str]) -> None:
    """scancel the first array task seen running (within a minute)."""
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        out = subprocess.run(["squeue", "-h", "-t", "R", "-o", "%i"], capture_output=True, text=True).stdout.split()
        tasks = [t for t in out if "_" in t and "[" not in t]
        if tasks:
            subprocess.run(["scancel", tasks[0]], check=True)
            cancelled.append(tasks[0])
            return
        time.sleep(0.5)


def test_a_cancelled_job_keeps_nothing_stops_the_sweep_and_resumes(cluster, tmp_path):
    # the tiny sweep's three runs, long enough (about ten seconds each) for scancel to find one running
    longer = [*SHORT, "protocol.record_strides=30"]
    for launcher in ("local", "slurm"):
        OmegaConf.save(
            OmegaConf.create(composed([*longer, f"sweep.launcher={launcher}"])), tmp_path / f"{launcher}.yaml"
        )
    assert stage(tmp_path / "local.yaml", tmp_path / "local").returncode == 0
    cancelled: list[str] = []
    canceller = threading.Thread(target=_cancel_a_running_task, args=(cancelled,))
    canceller.start()
    proc = stage(tmp_path / "slurm.yaml", tmp_path / "slurm")
    canceller.join()
    assert len(cancelled) == 1
    print("cancelled:", cancelled[0], "->", proc.stderr.strip())
    assert proc.returncode == 3 and "Traceback" not in proc.stderr
    message = proc.stderr.strip().splitlines()[-1]  # after the progress bar
    assert message.startswith("machine error: 1 of 3 cluster jobs died, nothing of their runs kept")
    assert f"job {cancelled[0]} died: CANCELLED" in message and "2 of 3 runs complete" in message
    assert "  lost: " in proc.stdout
    runs = tmp_path / "slurm" / "runs"
    complete = [p for p in runs.iterdir() if is_complete(p)]
    assert len(complete) == 2 and not [p for p in runs.iterdir() if not p.name.startswith(".") and p not in complete]
    assert not (tmp_path / "slurm" / "runs.csv").exists()  # no table of a sweep that stopped
    assert states()[cancelled[0]].startswith("CANCELLED")
    # the same command again: only the lost run is submitted, and the sweep is the local one
    before = set(states())
    proc = stage(tmp_path / "slurm.yaml", tmp_path / "slurm")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "3 runs, 2 already done, 1 to run" in proc.stdout
    assert len(set(states()) - before) == 1
    assert folder_bytes(tmp_path / "slurm") == folder_bytes(tmp_path / "local")


def test_a_hydra_multirun_on_the_cluster_launcher(cluster, tmp_path):
    out = tmp_path / "runs"
    cmd = [sys.executable, "-m", "pipeline.run", "-m", "hydra/launcher=cluster", "gait.duty_factor=0.22,0.24"]
    cmd += [f"run.out_dir={out}", "run.save_log=false", *SHORT[1:], f"hydra.sweep.dir={tmp_path / 'hydra'}"]
    cmd += ["protocol.hold_time=0.4", "protocol.transition_strides=2", "protocol.settle_strides=2"]
    cmd += ["protocol.record_strides=4"]
    before = set(states())
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    runs = pd.read_csv(tmp_path / "hydra" / "runs.csv")
    assert sorted(runs["duty_factor"]) == [0.22, 0.24] and (runs["sim_status"] == "ok").all()
    new = {k: v for k, v in states().items() if k not in before}
    print("multirun jobs:", new)
    assert len(new) == 2 and set(new.values()) == {"COMPLETED"}


def test_an_optimiser_batch_on_the_cluster(cluster, tmp_path):
    cmd = [sys.executable, "-m", "pipeline.optimise.gaits", "--speed", "0.5", "--trials", "2", "--confirm", "1"]
    cmd += ["--out", str(tmp_path), *SHORT[1:], "sweep.launcher=slurm", "replicates.count=2"]
    cmd += ["protocol.hold_time=0.4", "protocol.transition_strides=2", "protocol.settle_strides=2"]
    cmd += ["protocol.record_strides=4", "gait_map.workers=2"]
    before = set(states())
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert (tmp_path / "optimum_bound_v0.5.csv").exists(), proc.stdout[-2000:]
    new = {k: v for k, v in states().items() if k not in before}
    print("optimiser jobs:", new)
    assert new and set(new.values()) == {"COMPLETED"}
