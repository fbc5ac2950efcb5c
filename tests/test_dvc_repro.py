"""dvc repro on a tiny configuration, in a temporary copy of the repository (the integration tier)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from pipeline.study.params import ROOT, composed

TINY = ["sweep=tiny"]  # conf/sweep/tiny.yaml: the tiny study, one word


def _tiny_copy(path: Path, env: dict) -> Path:
    """A git repository at ``path`` with the project's tracked files and the tiny configuration."""
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    for name in files:
        src = ROOT / name
        if src.is_file():
            (path / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, path / name)
    OmegaConf.save(OmegaConf.create(composed(TINY)), path / "params.yaml")
    (path / ".venv").symlink_to(ROOT / ".venv")  # the stages run the project's environment
    for cmd in (
        ["git", "init", "-q"],
        ["git", "add", "-A"],
        ["git", "-c", "user.email=t@t", "-c", "user.name=t", "commit", "-qm", "copy"],
    ):
        subprocess.run(cmd, cwd=path, check=True, env=env)
    return path


@pytest.mark.integration
def test_dvc_repro_tiny(tmp_path):
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    copy = _tiny_copy(tmp_path / "repo", env)
    proc = subprocess.run(["dvc", "repro"], cwd=copy, capture_output=True, text=True, env=env, timeout=1500)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    for out in (
        "reports/figures/fig3_cot.png",
        "reports/figures/fig4_power.png",
        "reports/claims.md",
        "reports/metrics.json",
        "data/sim/paper/runs.csv",
        "dvc.lock",
    ):
        assert (copy / out).exists(), out
    assert json.loads((copy / "reports/metrics.json").read_text())["runs"] == 3
    again = subprocess.run(["dvc", "repro"], cwd=copy, capture_output=True, text=True, env=env, timeout=600)
    assert again.returncode == 0 and "didn't change" in again.stdout + again.stderr
    # deterministic outputs: a second copy, simulated from nothing, writes the same dvc.lock (every output's
    # hash), though its runs' wall times and its recordings' bytes differ
    other = _tiny_copy(tmp_path / "other", env)
    proc = subprocess.run(["dvc", "repro"], cwd=other, capture_output=True, text=True, env=env, timeout=1500)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert (other / "dvc.lock").read_text() == (copy / "dvc.lock").read_text()


def _git(copy: Path, env: dict, *args: str) -> str:
    return subprocess.run(["git", *args], cwd=copy, capture_output=True, text=True, env=env, check=True).stdout


@pytest.mark.integration
def test_a_tiny_experiment_and_the_way_back(tmp_path):
    """An experiment with `dvc exp run -S`, then the README's way back (docs/reproducibility.md): the
    committed state again, byte for byte, nothing to reproduce, and the experiment's results still in the
    cache (applied again, nothing to run)."""
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    copy = _tiny_copy(tmp_path / "repo", env)
    proc = subprocess.run(["dvc", "repro"], cwd=copy, capture_output=True, text=True, env=env, timeout=1500)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    _git(copy, env, "add", "-A")
    _git(copy, env, "-c", "user.email=t@t", "-c", "user.name=t", "commit", "-qm", "the default's results")
    committed = {name: (copy / name).read_bytes() for name in _git(copy, env, "ls-files").split()}
    # the experiment: the copy's default (the tiny study) with longer recordings of each run
    experiment = ["dvc", "exp", "run", "-S", "sweep=tiny", "-S", "protocol.record_strides=5"]
    proc = subprocess.run(experiment, cwd=copy, capture_output=True, text=True, env=env, timeout=1500)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    changed = _git(copy, env, "status", "--porcelain")
    assert "params.yaml" in changed and "dvc.lock" in changed
    # the way back, as the docs give it
    recipe = next(
        line.strip()
        for line in (ROOT / "docs" / "reproducibility.md").read_text().splitlines()
        if "git checkout --" in line
    )
    proc = subprocess.run(recipe, shell=True, cwd=copy, capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert _git(copy, env, "status", "--porcelain") == ""
    assert {name: (copy / name).read_bytes() for name in committed} == committed
    again = subprocess.run(["dvc", "repro"], cwd=copy, capture_output=True, text=True, env=env, timeout=600)
    assert (
        again.returncode == 0 and "didn't change" in again.stdout + again.stderr and "Running stage" not in again.stdout
    )
    # nothing computed was deleted: the experiment's outputs come back from the cache, with nothing to run
    names = subprocess.run(["dvc", "exp", "list", "--name-only"], cwd=copy, capture_output=True, text=True, env=env)
    (name,) = names.stdout.split()
    # the recipe in docs/reproducibility.md: exp apply (which also asks for the gait map's outputs, never
    # computed here), then the default pipeline's outputs from the cache
    subprocess.run(["dvc", "exp", "apply", name], cwd=copy, capture_output=True, text=True, env=env, timeout=600)
    proc = subprocess.run(
        ["dvc", "checkout", "--allow-missing", "dvc.yaml"], cwd=copy, capture_output=True, text=True, env=env
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert (
        "protocol.record_strides=5" in "".join(experiment) and "record_strides: 5" in (copy / "params.yaml").read_text()
    )
    status = subprocess.run(["dvc", "status", "dvc.yaml"], cwd=copy, capture_output=True, text=True, env=env)
    assert "up to date" in status.stdout, status.stdout[-3000:]
