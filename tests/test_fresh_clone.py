"""A fresh clone's first ``./run repro`` writes the committed ``dvc.lock`` and every committed report and
table byte for byte: the committed numbers are what the code computes from nothing.  The whole default
pipeline, about 45 minutes on 2 cores: ``./run test-fresh-clone`` (and ``.ci/run``) runs it."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.fresh_clone
def test_a_fresh_clones_repro_writes_the_committed_lock_and_reports(tmp_path):
    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "-q", "--no-local", str(ROOT), str(clone)], check=True)
    # the environment built from the same requirements.lock (./run checks that it is that lock's); the
    # clone's own code is what runs (python -m from the clone), with empty caches: nothing computed before
    (clone / ".venv").symlink_to(ROOT / ".venv")
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "VIRTUAL_ENV")}
    proc = subprocess.run(["./run", "repro"], cwd=clone, capture_output=True, text=True, env=env, timeout=5400)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    status = subprocess.run(
        ["git", "status", "--porcelain"], cwd=clone, capture_output=True, text=True, check=True
    ).stdout
    diff = subprocess.run(["git", "diff", "--stat"], cwd=clone, capture_output=True, text=True).stdout
    assert status == "", f"the fresh clone's repro changed committed files:\n{status}\n{diff}"
