"""The pipeline, by stage of the data flow: one run (``sim``), many runs (``study``), analysis on tables
(``analysis``), hardware logs (``hardware``), what a person reads (``report``), the DVC stages' command
lines (``stages``), and ``run`` (a single run or a Hydra multirun)."""

import os as _os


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


_pin_blas()
