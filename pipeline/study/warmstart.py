"""Warm starts shared by the runs of a study: every run whose configuration agrees up to the end of the
hold (``pipeline.sim.simulate.prefix_spec``: the same speed, controller, robot, scene and protocol up to
the hold; any gait under test) continues from one saved state of the run at that tick, instead of
simulating the stand, the ramp and the hold again.  The result is the same bitwise as a cold start's
(tested); only the simulated time per run falls.

    <folder>/<key>.snapshot     the run at the end of its hold (``snapshot``): a pickle, zlib-compressed,
                                signed with this clone's key (``MAGIC``, HMAC-SHA256, the bytes)

A pickle runs code when it is loaded, and the folder may be shared (a cluster's file system) or written by
someone else: a snapshot is unpickled only after its HMAC under this clone's secret key
(``.cache/warm_start.key``, 32 random bytes, readable by its owner only, made on first use) checks out.
A file without a valid signature is never loaded: it is computed again and replaced, with one line on
stderr naming it.  Numba's cache (``.cache/numba/``) is inside the clone; submitit's pickles are written
in the job folders this clone's sweep makes (``<out>/.submitit``) and read by its own jobs.

``key`` is the hash of the prefix spec, of the code that computes a run (``RESULT_CODE``, as run folders)
and of the versions of the libraries that step it, so a snapshot of other code or another MuJoCo is never
used.  The folder is a cache: it may be deleted at any time (the next run writes its snapshot again), and
it is not an output of any stage.  Processes that need one snapshot at the same time compute it once (a
file lock); a snapshot file that cannot be read or is not signed by this clone is computed again.
"""

from __future__ import annotations

import fcntl
import hashlib
import hmac
import os
import pickle
import secrets
import sys
import zlib
from collections import OrderedDict
from pathlib import Path

import mujoco
import numpy as np
import piqp

from pipeline import ROOT
from pipeline.sim.simulate import RunSpec, prefix_spec, snapshot
from pipeline.study import private_folder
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


#: the secret that signs this clone's snapshots
KEY_FILE = ROOT / ".cache" / "warm_start.key"
#: a signed snapshot's first bytes: this tag, then the HMAC-SHA256 of the compressed pickle under the key
MAGIC = b"gait-warm-start-1\n"


def _key(path: Path = KEY_FILE) -> bytes:
    """This clone's signing key, made (atomically, mode 0600) when there is none."""
    private_folder(path.parent)
    try:
        key = path.read_bytes()
    except FileNotFoundError:
        tmp = path.with_name(f".{path.name}.{os.getpid()}")
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "wb") as f:
            f.write(secrets.token_bytes(32))
        try:
            os.link(tmp, path)  # the first process's key wins; the others read it
        except FileExistsError:
            pass
        tmp.unlink()
        key = path.read_bytes()
    if len(key) != 32:
        raise OSError(f"{path}: not a warm-start key (32 bytes expected, {len(key)} found); delete it to make one")
    return key


def _signed(compressed: bytes) -> bytes:
    return MAGIC + hmac.new(_key(), compressed, hashlib.sha256).digest() + compressed


def _read(path: Path) -> bytes | None:
    """The snapshot in ``path``, or None where the file cannot be read, is not signed by this clone's key
    (planted, from another clone, or changed), fails zlib's checksum (truncated or corrupted) or, signed,
    does not unpickle to a run's state (a cache corrupted before it was signed): each is computed again.
    Only a signed file is unpickled."""
    try:
        raw = path.read_bytes()
    except OSError:
        return None
    head = len(MAGIC) + 32
    tag, compressed = raw[len(MAGIC) : head], raw[head:]
    if not raw.startswith(MAGIC) or not hmac.compare_digest(tag, hmac.new(_key(), compressed, hashlib.sha256).digest()):
        print(f"warm start {path}: not signed by this clone's key, never loaded; computed again", file=sys.stderr)
        return None
    try:
        data = zlib.decompress(compressed)
    except zlib.error:
        return None
    try:  # signed by this clone, and still a run state this code can continue (a corrupt cache otherwise)
        loads = hasattr(pickle.loads(data), "adopt")
    except Exception as err:
        loads, why = False, f"{type(err).__name__}: {err}"
    else:
        why = "not a run's state"
    if not loads:
        print(f"warm start {path}: signed but does not load ({why}); computed again", file=sys.stderr)
        return None
    return data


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
            tmp.write_bytes(_signed(zlib.compress(data, 1)))
            os.replace(tmp, path)
    _MEMO[key] = data
    while len(_MEMO) > _MEMO_SIZE:
        _MEMO.popitem(last=False)
    return data
