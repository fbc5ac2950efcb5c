"""The machine-dependent choices of the numerical libraries in effect in this process, as a run records
them (meta.json's ``numerics``): PIQP's build (``controller.piqp_build``) and numpy's OpenBLAS kernel and
thread count (pinned by ``pipeline``'s import, unless numpy was loaded first), and whether numba's compiled
kernels come from this code version's cache (``pipeline._key_numba_cache``).  Two runs of one
configuration give the same bits only where these agree (docs/reference_controller.md, "The same bits on
another machine")."""

from __future__ import annotations

import ctypes
from functools import cache
from pathlib import Path

import numpy as np

from controller.piqp_build import BUILD


@cache
def _openblas() -> str:
    """numpy's OpenBLAS as 'OpenBLAS <kernel>, <n> thread(s)', or 'unknown' where it cannot be asked."""
    libs = sorted((Path(np.__file__).parent.parent / "numpy.libs").glob("libscipy_openblas*.so"))
    if not libs:
        return "unknown"
    try:
        lib = ctypes.CDLL(str(libs[0]))
        suffix = "64_" if hasattr(lib, "scipy_openblas_get_corename64_") else ""
        corename = getattr(lib, f"scipy_openblas_get_corename{suffix}")
        threads = getattr(lib, f"scipy_openblas_get_num_threads{suffix}")
    except (OSError, AttributeError):
        return "unknown"
    corename.restype = ctypes.c_char_p
    n = int(threads())
    return f"OpenBLAS {corename().decode()}, {n} thread{'s' if n != 1 else ''}"


def _numba_cache() -> str:
    """'per code digest' where numba's cache is this code version's folder, else the folder it uses (a
    process that imported numba before ``pipeline`` may run kernels compiled from older sources)."""
    import numba

    from pipeline import ROOT, code_digest

    folder = numba.config.CACHE_DIR
    if folder and Path(folder) == ROOT / ".cache" / "numba" / code_digest()[:16]:
        return "per code digest"
    return folder or "beside the sources"


def numerics() -> dict:
    """{"qp_build": ..., "blas": ..., "numba_cache": ...} of this process."""
    return {"qp_build": BUILD, "blas": _openblas(), "numba_cache": _numba_cache()}
