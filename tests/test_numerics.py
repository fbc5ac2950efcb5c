"""The machine-dependent choices of the numerical libraries are pinned: the MPC's Gram product against an
independent computation, PIQP's build, OpenBLAS's kernel and threads in a pipeline process, and a run's
bits independent of the BLAS thread count, numba's compiled code kept per version of the code
(controller.piqp_build, pipeline._pin_blas, pipeline._key_numba_cache, pipeline.sim.numerics)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from controller.piqp_build import BUILD, piqp
from controller.srb import weighted_gram

ROOT = Path(__file__).resolve().parents[1]


def _cpu_has(*flags: str) -> bool:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return False
    line = next((ln for ln in text.splitlines() if ln.startswith("flags")), "")
    return all(f in line.split() for f in flags)


def test_weighted_gram_is_rt_w_r_and_rt_w_e():
    rng = np.random.default_rng(7)
    rows = rng.normal(size=(60, 14))
    rows[rng.random(rows.shape) < 0.4] = 0.0  # the MPC's responses are sparse (causal)
    weights = rng.uniform(0.0, 5.0, size=60)
    weights[::5] = 0.0  # outputs without a reference in a step
    error = rng.normal(size=60)
    P, q = weighted_gram(rows, weights, error)
    full = rows.T @ np.diag(weights) @ rows
    np.testing.assert_allclose(P, np.triu(full), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(q, rows.T @ (weights * error), rtol=1e-12, atol=1e-12)
    # rows of zero weight change nothing, to the bit
    P2, q2 = weighted_gram(rows[weights > 0], weights[weights > 0], error[weights > 0])
    assert np.array_equal(P, P2) and np.array_equal(q, q2)


def test_piqp_is_one_build_and_solves():
    from piqp import instruction_set

    assert BUILD == ("avx2" if instruction_set.avx2 else "portable")
    assert piqp.__name__ == ("piqp.piqp_python_avx2" if instruction_set.avx2 else "piqp.piqp_python")
    # min 1/2 |x|^2 - sum x  s.t.  x_0 <= 0.5: x = (0.5, 1)
    solver = piqp.DenseSolver()
    solver.setup(np.eye(2), -np.ones(2), None, None, np.array([[1.0, 0.0]]), None, np.array([0.5]))
    assert solver.solve() == piqp.PIQP_SOLVED
    np.testing.assert_allclose(solver.result.x, [0.5, 1.0], atol=1e-6)


def _python(code: str, **env: str) -> str:
    """Run ``code`` in a fresh interpreter of this environment, at the project root; its stdout."""
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, env={**os.environ, **env}, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout.strip().splitlines()[-1]


def test_a_pipeline_process_pins_openblas_whatever_the_environment_asks():
    code = "import pipeline; from pipeline.sim.numerics import numerics; print(numerics()['blas'])"
    blas = _python(code, OPENBLAS_CORETYPE="Prescott", OPENBLAS_NUM_THREADS="3")
    if blas == "unknown":
        pytest.skip("numpy's OpenBLAS cannot be asked here")
    assert blas.endswith(", 1 thread")
    if _cpu_has("avx2", "fma"):
        assert blas == "OpenBLAS Haswell, 1 thread"


_TROT = """
{first}
import hashlib, json, pickle
from controller.gait import Gait
from controller.protocol import ProtocolSettings
from pipeline.sim.simulate import simulate
from pipeline.study.config import study_from_config
from pipeline.study.params import composed

study = study_from_config(composed())
gait = Gait(pattern="trot", duty_factor=0.40, phase_shift=0.5, stride_duration=0.3)
spec = study.run_spec(speed=1.0, gait=gait, protocol=ProtocolSettings(settle_strides=2, record_strides=3))
r = simulate(spec)
digest = hashlib.sha256(pickle.dumps((r.log.to_numpy(), r.strides.to_numpy()))).hexdigest()
print(json.dumps({{"status": r.meta["status"], "numerics": r.meta["numerics"], "digest": digest}}))
"""


@pytest.mark.integration
def test_a_trots_bits_do_not_depend_on_the_blas_threads():
    """The trot's MPC products crossed OpenBLAS's threading threshold, so its last bits followed the thread
    count (this short trot's log differed between 1 and 2 threads before the products were written out);
    a process that loads numpy and scipy's BLAS before the pipeline keeps 2 threads."""
    pinned = json.loads(_python(_TROT.format(first="import pipeline")))
    threaded = json.loads(_python(_TROT.format(first="import numpy, scipy.linalg"), OPENBLAS_NUM_THREADS="2"))
    assert pinned["status"] == threaded["status"] == "ok"
    assert pinned["numerics"]["blas"].endswith(", 1 thread")
    assert threaded["numerics"]["blas"].endswith(", 2 threads")
    assert pinned["digest"] == threaded["digest"]


def test_numba_compiles_into_a_folder_per_version_of_the_result_code():
    """numba's own cache checks only the caller's file: an edit to controller/swing.py did not reach the
    closed loop's cached tick (controller.bounding) until the cache went.  A pipeline process keys it by the
    digest of the code that computes a run, whatever NUMBA_CACHE_DIR the environment had."""
    import pipeline

    code = (
        "import pipeline, numba; from pipeline.sim.numerics import numerics; "
        "print(numba.config.CACHE_DIR, numerics()['numba_cache'])"
    )
    folder, origin = _python(code, NUMBA_CACHE_DIR="/tmp/elsewhere").split(" ", 1)
    assert Path(folder) == ROOT / ".cache" / "numba" / pipeline.code_digest()[:16]
    assert origin == "per code digest"
    # a process that loaded numba first keeps numba's choice, and says so
    code = "import numba, pipeline; from pipeline.sim.numerics import numerics; print(numerics()['numba_cache'])"
    assert _python(code, NUMBA_CACHE_DIR="/tmp/elsewhere") == "/tmp/elsewhere"


def test_every_module_that_numba_compiles_is_in_the_result_code():
    """So a change to any compiled law renames the runs and gets its own numba cache."""
    import pipeline

    covered = [ROOT / entry for entry in pipeline.RESULT_CODE]
    compiled = []
    for folder in ("robot", "controller", "pipeline", "tools"):
        for f in sorted((ROOT / folder).rglob("*.py")):
            if re.search(r"^\s*(from numba import|import numba)", f.read_text(), re.MULTILINE):
                compiled.append(f)
    assert len(compiled) >= 10, compiled
    outside = [str(f.relative_to(ROOT)) for f in compiled if not any(f == c or c in f.parents for c in covered)]
    assert outside == []


def test_the_code_digest_follows_every_file_of_the_result_code(tmp_path, monkeypatch):
    """The digest (run names, warm starts, numba's folder) changes with a file's bytes and with a new file."""
    import pipeline

    for entry in ("controller", "pipeline/sim", "robot"):
        (tmp_path / entry).mkdir(parents=True)
    (tmp_path / "pipeline" / "analysis").mkdir()
    (tmp_path / "pipeline" / "__init__.py").write_text("")
    (tmp_path / "controller" / "swing.py").write_text("a = 1\n")
    monkeypatch.setattr(pipeline, "ROOT", tmp_path)
    digests = []
    for change in (None, "a = 2\n", "new"):
        if change == "new":
            (tmp_path / "controller" / "extra.py").write_text("")
        elif change:
            (tmp_path / "controller" / "swing.py").write_text(change)
        monkeypatch.setattr(pipeline, "_CODE_DIGEST", None)
        digests.append(pipeline.code_digest())
    assert len(set(digests)) == 3
