"""The machine-dependent choices of the numerical libraries in effect in this process, as a run records
them (meta.json's ``numerics``): PIQP's build (``controller.piqp_build``) and numpy's OpenBLAS kernel and
thread count (pinned by ``pipeline``'s import, unless numpy was loaded first), and whether numba's compiled
kernels come from this code version's cache (``pipeline._key_numba_cache``).  Two runs of one
configuration give the same bits only where these agree (docs/reference_controller.md, "The same bits on
another machine")."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import threadpoolctl

from controller.piqp_build import BUILD


@cache
def _openblas() -> str:
    """numpy's OpenBLAS (the one in ``numpy.libs``) as 'OpenBLAS <kernel>, <n> thread(s)', as threadpoolctl
    reports it, or 'unknown' where it cannot be asked."""
    libs = (Path(np.__file__).parent.parent / "numpy.libs").resolve()
    found = [
        info
        for info in threadpoolctl.threadpool_info()
        if info.get("internal_api") == "openblas" and Path(info.get("filepath") or "").resolve().parent == libs
    ]
    if not found:
        return "unknown"
    info = min(found, key=lambda entry: entry["filepath"])
    kernel, n = info.get("architecture"), info.get("num_threads")
    if not kernel or n is None:
        return "unknown"
    return f"OpenBLAS {kernel}, {n} thread{'s' if n != 1 else ''}"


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
