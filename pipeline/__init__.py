"""The pipeline, by stage of the data flow: one run (``sim``), many runs (``study``), analysis on tables
(``analysis``), hardware logs (``hardware``), what a person reads (``report``), the DVC stages' command
lines (``stages``), and ``run`` (a single run or a Hydra multirun)."""

import hashlib as _hashlib
import os as _os
from pathlib import Path as _Path

ROOT = _Path(__file__).resolve().parents[1]
#: The code that decides a run's numbers: a change here gives every run a new name (``pipeline.study.runs``),
#: so a resumed sweep never reuses results of older code, and a new numba cache (``_key_numba_cache``).
#: Every module that compiles with numba lies in it (``tests/test_numerics.py``).
RESULT_CODE = ("robot", "controller", "pipeline/__init__.py", "pipeline/sim", "pipeline/analysis")
_CODE_DIGEST: str | None = None


def code_digest() -> str:
    """SHA-256 (hex) of the paths and bytes of ``RESULT_CODE``'s Python and URDF files, in sorted order."""
    global _CODE_DIGEST
    if _CODE_DIGEST is None:
        h = _hashlib.sha256()
        for entry in RESULT_CODE:
            path = ROOT / entry
            files = sorted(path.rglob("*.py")) + sorted(path.rglob("*.urdf")) if path.is_dir() else [path]
            for f in files:
                h.update(str(f.relative_to(ROOT)).encode())
                h.update(f.read_bytes())
        _CODE_DIGEST = h.hexdigest()
    return _CODE_DIGEST


def _pin_blas() -> None:
    """numpy's and scipy's OpenBLAS, one kernel and one thread in every process of the pipeline: OpenBLAS
    picks its kernels and its thread count by the machine, and both change a run's last bits (the trot's
    and gallop's MPC products cross its threading threshold) and, where a sweep runs a worker per core, its
    speed (BLAS threads fighting the other workers for the cores).  Set here, before anything loads numpy;
    a process that imported numpy first keeps the machine's choice, and its runs record it (meta.json's
    ``numerics``).  The Haswell kernels need AVX2 and FMA; a CPU without them keeps OpenBLAS's own choice."""
    _os.environ["OPENBLAS_NUM_THREADS"] = "1"
    try:
        with open("/proc/cpuinfo") as f:
            flags = next((line.split(":", 1)[1].split() for line in f if line.startswith("flags")), [])
    except OSError:
        flags = []
    if "avx2" in flags and "fma" in flags:
        _os.environ["OPENBLAS_CORETYPE"] = "Haswell"


def _key_numba_cache() -> None:
    """numba's on-disk cache (``njit(cache=True)``) in ``.cache/numba/<code digest>/``, one folder per
    version of ``RESULT_CODE``.  numba's own cache, beside each source file, checks only that file's
    timestamp: a kernel keeps the callees from other files that it was compiled with.  An edit to
    ``controller/swing.py`` left the closed loop's swing as it was (``controller.bounding``'s cached tick
    had the old ``swing_leg`` compiled in) while the run's name said new code.  A folder per code digest
    cannot serve another version's machine code.  Set before anything imports numba; the first run of new
    code compiles afresh (about 1.5 min per process).  The folder is a cache, safe to delete."""
    _os.environ["NUMBA_CACHE_DIR"] = str(ROOT / ".cache" / "numba" / code_digest()[:16])


_pin_blas()
_key_numba_cache()
