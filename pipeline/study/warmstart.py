"""Warm starts shared by the runs of a study: every run whose configuration agrees up to the end of the
hold (``pipeline.sim.simulate.prefix_spec``: the same speed, controller, robot, scene and protocol up to
the hold; any gait under test) continues from one saved state of the run at that tick, instead of
simulating the stand, the ramp and the hold again.  The result is the same bitwise as a cold start's
(tested); only the simulated time per run falls.

    <folder>/<key>.snapshot     zlib-compressed pickle of the run at the end of its hold (``snapshot``)

``key`` is the hash of the prefix spec, of the code that computes a run (``RESULT_CODE``, as run folders)
and of the versions of the libraries that step it, so a snapshot of other code or another MuJoCo is never
used.  The folder is a cache: it may be deleted at any time (the next run writes its snapshot again), and
it is not an output of any stage.  Processes that need one snapshot at the same time compute it once (a
file lock); a snapshot file that cannot be read is computed again.
"""

from __future__ import annotations

import fcntl
import hashlib
import os
import zlib
from collections import OrderedDict
from pathlib import Path

import mujoco
import numpy as np
import piqp

from pipeline import ROOT
from pipeline.sim.simulate import RunSpec, prefix_spec, snapshot
from pipeline.study.runs import spec_digest

#: the default cache folder (git-ignored; not a DVC output)
WARM_DIR = ROOT / "data" / "sim" / "warm_start"
_VERSIONS = f"mujoco {mujoco.__version__} piqp {piqp.__version__} numpy {np.__version__}"
_MEMO: OrderedDict[str, bytes] = OrderedDict()  # the last few snapshots this process read or made
_MEMO_SIZE = 4


def warm_key(spec: RunSpec) -> str:
    """The snapshot a run of ``spec`` continues from: equal for runs that share their prefix."""
    text = spec_digest(prefix_spec(spec)) + _VERSIONS
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _read(path: Path) -> bytes | None:
    """The snapshot in ``path``, or None where the file cannot be read or fails zlib's checksum (a
    truncated or corrupted file: computed again)."""
    try:
        return zlib.decompress(path.read_bytes())
    except (OSError, zlib.error):
        return None


def warm_start(spec: RunSpec, folder: str | Path = WARM_DIR) -> bytes:
    """The snapshot ``spec``'s run continues from (``pipeline.sim.simulate.simulate(spec, start=...)``):
    read from ``folder``, or simulated and written there (atomically, once across processes)."""
    key = warm_key(spec)
    if key in _MEMO:
        _MEMO.move_to_end(key)
        return _MEMO[key]
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{key}.snapshot"
    with open(folder / f"{key}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # a second process waits for the first's snapshot
        data = _read(path) if path.exists() else None
        if data is None:
            data = snapshot(spec)
            tmp = folder / f".{key}.{os.getpid()}.tmp"
            tmp.write_bytes(zlib.compress(data, 1))
            os.replace(tmp, path)
    _MEMO[key] = data
    while len(_MEMO) > _MEMO_SIZE:
        _MEMO.popitem(last=False)
    return data
