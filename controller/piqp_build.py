"""PIQP, one build of it on every machine.

``import piqp`` loads the build for the widest instruction set the CPU has (AVX-512, AVX2 or neither), and
the builds round differently: the paper sweep simulated on a CPU with AVX-512 differed in its last bits
from the same sweep on one without (docs/reference_controller.md, "The same bits on another machine").
The controller's QPs use ``piqp`` from here: the AVX2 build wherever the CPU has AVX2 (every x86-64 CPU
since 2013-2015), the portable build elsewhere.  ``BUILD`` names the one loaded; a run records it.
"""

from __future__ import annotations

import importlib

from piqp import instruction_set

BUILD = "avx2" if instruction_set.avx2 else "portable"
piqp = importlib.import_module("piqp.piqp_python_avx2" if BUILD == "avx2" else "piqp.piqp_python")
