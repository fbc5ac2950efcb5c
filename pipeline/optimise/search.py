"""The optimiser, independent of the simulator: minimise an objective over a box with a feasibility
constraint, in batches, with Optuna.

Why Optuna's TPE sampler, driven from a stage (``pipeline.stages.optimise``) rather than the Hydra Optuna
sweeper: the sweeper 1.3 pins optuna < 3 and runs one Hydra job per trial (a process start and a
configuration composition per run), while a batch of trials here is one call of the sweep's worker pool;
TPE takes a constraint (CMA-ES does not), so a failed or unfaithful run is a violation, not a made-up
cost.

The study lives in a journal file (``JournalFileBackend``, appended under its lock): a killed optimisation
resumes where it stopped, and several processes (two shells, the tasks of a cluster array) may run one
study at once.  Each trial under way carries its owner (host, process) and a heartbeat, written every
``HEARTBEAT_S`` seconds while it is evaluated (Optuna's ``BaseHeartbeat`` on the journal storage).  A
trial under way whose owner is a dead process of this host, or whose heartbeat is older than
``GRACE_S``, is stale: Optuna's ``fail_stale_trials`` fails it and its point is asked again.  The live
trials of other processes are left alone and counted as pending, so that processes sharing a study stop at
its number of trials together.  A journal is checked before it is read (``check_journal``): a record cut
off by a killed write is dropped, a line that is not a record is an error naming the file and the line.

The objective is a batch function ``evaluate([params, ...]) -> [(value, violation), ...]``: ``value`` the
cost (any finite number for an infeasible point), ``violation`` <= 0 when the point is feasible; or, per
point, an ``Outcome``, which may also say that the trial was pruned while it ran (with its intermediate
values).  A pruned trial counts towards the number of trials: pruning saves time per trial, not trials.
"""

from __future__ import annotations

import json
import logging
import os
import socket
import threading
import time
import uuid
import warnings
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import optuna
from optuna.exceptions import UpdateFinishedTrialError
from optuna.storages import JournalStorage, fail_stale_trials
from optuna.storages._heartbeat import BaseHeartbeat  # the documented base of a heartbeat storage
from optuna.storages.journal import JournalFileBackend, JournalFileSymlinkLock
from optuna.trial import FrozenTrial, TrialState

from pipeline.study import MachineError


@dataclass(frozen=True)
class Outcome:
    """What a point's evaluation gave: its ``value`` and ``violation`` (as the 2-tuple), or, ``pruned``,
    a trial stopped before its end, told to Optuna as pruned with ``steps`` ((step, value) pairs) as its
    intermediate values and ``note`` (why) as its user attribute "pruned"; its ``violation``, where > 0,
    says that it was stopped as infeasible (TPE ranks it with the infeasible trials)."""

    value: float
    violation: float
    pruned: bool = False
    steps: tuple[tuple[int, float], ...] = ()
    note: str = ""


Evaluate = Callable[[list[dict]], list["tuple[float, float] | Outcome"]]

#: seconds between the heartbeats of a trial under way
HEARTBEAT_S = 10.0
#: seconds without a heartbeat after which a trial under way is stale (its owner gone)
GRACE_S = 60.0


def _host() -> str:
    """This host as its processes see it: the host name, its boot and this process id namespace (two
    containers of one host name have separate process ids; a reboot reuses them)."""
    try:
        boot = Path("/proc/sys/kernel/random/boot_id").read_text().strip()[:8]
        space = os.stat("/proc/self/ns/pid").st_ino
    except OSError:
        return socket.gethostname()
    return f"{socket.gethostname()}/{boot}/{space}"


#: this process's name in the journal: host, process id and a token (process ids are reused)
OWNER = f"{_host()}:{os.getpid()}:{uuid.uuid4().hex[:8]}"


class JournalError(MachineError):
    """A journal file that cannot be read as Optuna's journal (a fault of the disk or of a hand, not of
    the robot)."""


def _drop_cut_off_record(f, path) -> None:
    """In the journal file ``f`` (open "r+b", its append lock held, so no live write is under way): drop a
    last line without its end, a record cut off when its writer was killed, saying so.  Otherwise the
    next record would be glued onto it and the journal unreadable for every process."""
    size = f.seek(0, os.SEEK_END)
    if not size:
        return
    f.seek(size - 1)
    if f.read(1) == b"\n":
        return
    f.seek(0)
    cut = f.read().rfind(b"\n") + 1
    f.truncate(cut)
    f.flush()
    os.fsync(f.fileno())
    print(f"journal {path}: a record cut off by a killed write dropped ({size - cut} bytes)", flush=True)


def check_journal(path: Path) -> None:
    """Check every record of the journal ``path`` before Optuna replays it.  A last line without its end
    (``_drop_cut_off_record``) is dropped under the journal's lock; a trial it started is failed as stale
    and its point asked again.  Any other line that is not a JSON record with an integer ``op_code``
    raises ``JournalError`` naming the file and the line."""
    if not path.exists() or path.stat().st_size == 0:
        return
    if not path.read_bytes().endswith(b"\n"):
        lock = JournalFileSymlinkLock(str(path))
        lock.acquire()  # the lock of Optuna's appends
        try:
            with open(path, "r+b") as f:
                _drop_cut_off_record(f, path)
        finally:
            lock.release()
    for number, line in enumerate(path.read_bytes().splitlines(), start=1):
        try:
            record = json.loads(line)
        except (json.JSONDecodeError, UnicodeDecodeError) as err:
            raise JournalError(f"journal {path} line {number}: not a journal record ({err})") from None
        if not isinstance(record, dict) or not isinstance(record.get("op_code"), int):
            raise JournalError(f"journal {path} line {number}: not a journal record (no op_code)")


def _owner_is_dead(owner: str) -> bool:
    """Whether ``owner`` (``OWNER`` of some process) is a process of this host that no longer runs."""
    host, _, rest = owner.partition(":")
    pid_text, _, token = rest.partition(":")
    if host != _host() or not pid_text.isdigit():
        return False  # another host's process: its heartbeat decides
    if owner == OWNER:
        return False
    pid = int(pid_text)
    if pid == os.getpid():
        return True  # this process id, another token: a process before this one, gone
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        return False
    return False


class _Backend(JournalFileBackend):
    """Optuna's journal file, whose appends first drop a last record cut off by a killed write
    (``_drop_cut_off_record``, under the append lock)."""

    def append_logs(self, logs: list[dict]) -> None:
        lock = self._lock
        lock.acquire()
        try:
            with open(self._file_path, "r+b") as f:
                _drop_cut_off_record(f, self._file_path)
                text = "\n".join(json.dumps(log, separators=(",", ":")) for log in logs) + "\n"
                f.seek(0, os.SEEK_END)
                f.write(text.encode("utf-8"))
                f.flush()
                os.fsync(f.fileno())
        finally:
            lock.release()


class SharedJournalStorage(JournalStorage, BaseHeartbeat):
    """Optuna's journal storage with a heartbeat: a trial's heartbeat is a system attribute in the journal,
    so every process reading the journal sees it.  ``grace_s`` must leave room for two heartbeats and for
    the 30 s after which Optuna breaks a stalled process's append lock."""

    def __init__(self, path: Path, heartbeat_s: float = HEARTBEAT_S, grace_s: float = GRACE_S) -> None:
        if not 0 < heartbeat_s < grace_s / 2:
            raise ValueError(f"the heartbeat ({heartbeat_s} s) must be under half the grace period ({grace_s} s)")
        super().__init__(_Backend(str(path)))
        self.heartbeat_s, self.grace_s = heartbeat_s, grace_s

    def record_heartbeat(self, trial_id: int) -> None:
        self.set_trial_system_attr(trial_id, "heartbeat", time.time())

    def is_stale(self, trial: FrozenTrial, now: float) -> bool:
        owner = trial.system_attrs.get("owner")
        if owner is not None and _owner_is_dead(owner):
            return True
        start = trial.datetime_start.timestamp() if trial.datetime_start else 0.0
        return now - trial.system_attrs.get("heartbeat", start) > self.grace_s

    def _get_stale_trial_ids(self, study_id: int) -> list[int]:
        now = time.time()
        running = self.get_all_trials(study_id, deepcopy=False, states=(TrialState.RUNNING,))
        return [t._trial_id for t in running if self.is_stale(t, now)]

    def get_heartbeat_interval(self) -> int | None:
        return max(1, round(self.heartbeat_s))

    def get_heartbeat_stale_trial_callback(self) -> Callable[[optuna.Study, FrozenTrial], None] | None:
        def ask_again(study: optuna.Study, trial: FrozenTrial) -> None:
            if trial.params:
                study.enqueue_trial(trial.params)
            print(
                f"  trial {trial.number} of {study.study_name}: its process is gone or silent; its point is asked again"
            )

        return ask_again


@contextmanager
def _heartbeat(storage: SharedJournalStorage, trials: Sequence[optuna.Trial]) -> Iterator[None]:
    """Beat for ``trials`` every ``storage.heartbeat_s`` seconds while the block runs."""
    stop = threading.Event()
    failed: list[BaseException] = []

    def beat() -> None:
        while not stop.wait(storage.heartbeat_s):
            for t in trials:
                try:
                    storage.record_heartbeat(t._trial_id)
                except UpdateFinishedTrialError:
                    pass  # failed as stale by another process meanwhile; its tell says so
                except BaseException as err:  # the journal cannot be written: said after the batch
                    failed.append(err)
                    return

    thread = threading.Thread(target=beat, daemon=True, name="optuna-heartbeat")
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()
    if failed:
        err = failed[0]
        raise MachineError(f"the optimiser's journal cannot be written: {type(err).__name__}: {err}") from err


@dataclass(frozen=True)
class Dimension:
    name: str
    low: float
    high: float
    step: float | None = None  # a grid (e.g. whole control ticks), None: continuous
    integer: bool = False


def _suggest(trial: optuna.Trial, d: Dimension):
    if d.integer:
        return trial.suggest_int(d.name, int(d.low), int(d.high), step=int(d.step or 1))
    return trial.suggest_float(d.name, d.low, d.high, step=d.step)


def open_study(
    path: Path,
    name: str,
    seed: int,
    startup_trials: int = 10,
    heartbeat_s: float = HEARTBEAT_S,
    grace_s: float = GRACE_S,
) -> optuna.Study:
    """The study ``name`` in the journal file ``path`` (created, or loaded to resume), the journal checked
    first (``check_journal``)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    check_journal(path)
    storage = SharedJournalStorage(path, heartbeat_s, grace_s)
    optuna.logging.set_verbosity(logging.WARNING)
    # an existing study is loaded, not created with load_if_exists: that appends a creation record to the
    # journal on every opening, so a study read back would change its journal file
    created = False
    if name in {s.study_name for s in storage.get_all_studies()}:
        study = optuna.load_study(study_name=name, storage=storage)
    else:
        try:
            study = optuna.create_study(study_name=name, storage=storage, direction="minimize")
            created = True
        except optuna.exceptions.DuplicatedStudyError:  # another process created it meanwhile
            study = optuna.load_study(study_name=name, storage=storage)
    study._opened = _Opened(created, seed, startup_trials)
    # the violation is the trial's constraint (Trial.set_constraint): TPE ranks feasible trials first.  A
    # resumed study's sampler is seeded past the trials it holds, or its random start-up points would repeat
    # the first ones; the same journal and seed still give the same points.
    study.sampler = optuna.samplers.TPESampler(seed=seed + len(study.trials), n_startup_trials=startup_trials)
    return study


Progress = Callable[[int, int, float | None], None]  # (trials done, trials wanted, best feasible value)


@dataclass
class _Opened:
    """How this process opened its study: whether it created it (and so gives its start points), and the
    sampler's settings (to seed it apart when other processes share the study)."""

    created: bool
    seed: int
    startup_trials: int
    shared: bool = False


@contextmanager
def _quiet() -> Iterator[None]:
    # Optuna warns that a heartbeat storage is meant for Study.optimize (the heartbeat here is this
    # module's own, ``_heartbeat``) and that fail_stale_trials is experimental (stable since Optuna 2.9)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Heartbeat of storage")
        warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
        yield


def _ask(study: optuna.Study) -> optuna.Trial:
    with _quiet():
        trial = study.ask()
    study._storage.set_trial_system_attr(trial._trial_id, "owner", OWNER)
    study._storage.record_heartbeat(trial._trial_id)
    return trial


def minimise(
    study: optuna.Study,
    space: Sequence[Dimension],
    evaluate: Evaluate,
    trials: int,
    batch: int = 2,
    starts: Sequence[dict] = (),
    progress: Progress | None = None,
) -> optuna.Study:
    """Run ``study`` until it holds ``trials`` finished trials (complete or pruned): ``batch`` points asked
    at a time, evaluated together, told back; ``starts`` (the paper's default, the best point of a sweep)
    are the first points of a new study.  Trials under way in other live processes count as pending: this
    process waits for them rather than asking past the number wanted."""
    storage: SharedJournalStorage = study._storage
    opened = getattr(study, "_opened", _Opened(True, 0, 10))
    if not study.trials and not opened.created:
        time.sleep(1.0)  # a process that created the study at the same moment is giving its start points
    if not study.trials:  # the start points, given once: by the process that created the study
        for start in starts:
            study.enqueue_trial(start)
    while True:
        with _quiet():
            fail_stale_trials(study)  # trials of a killed process: failed, their points asked again
        complete = len(study.get_trials(deepcopy=False, states=FINISHED))
        if complete >= trials:
            return study
        running = study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
        if not opened.shared and any(t.system_attrs.get("owner") != OWNER for t in running):
            # another process runs this study: a sampler seeded as its own would propose its points
            opened.shared = True
            apart = opened.seed + len(study.trials) + int(OWNER.rsplit(":", 1)[-1], 16)
            study.sampler = optuna.samplers.TPESampler(seed=apart % 2**31, n_startup_trials=opened.startup_trials)
        pending = len(running)
        n = min(batch, trials - complete - pending)
        if n <= 0:  # the rest is under way in other processes
            time.sleep(storage.heartbeat_s / 2)
            continue
        asked = [_ask(study) for _ in range(n)]
        points = [{d.name: _suggest(t, d) for d in space} for t in asked]
        with _heartbeat(storage, asked):
            results = evaluate(points)
        told = 0
        for t, result in zip(asked, results, strict=True):
            out = result if isinstance(result, Outcome) else Outcome(*result)
            try:
                if out.pruned:
                    for step, value in out.steps:
                        t.report(float(value), int(step))
                    t.set_user_attr("pruned", out.note)
                    if out.violation > 0:
                        t.set_constraint("violation", float(out.violation))
                    frozen = study.tell(t, state=TrialState.PRUNED, skip_if_finished=True)
                else:
                    t.set_constraint("violation", float(out.violation))
                    frozen = study.tell(t, float(out.value), skip_if_finished=True)
            except (UpdateFinishedTrialError, ValueError):
                frozen = None
            if frozen is not None and frozen.state in FINISHED:
                told += 1
            else:
                # another process took this trial for stale (this one paused past the grace period) and
                # asked its point again: the result is dropped, the point's new trial counts
                print(f"  trial {t.number} of {study.study_name}: failed as stale by another process; not told")
        if progress is not None:
            best = best_feasible(study)
            progress(complete + told, trials, best[0][1] if best else None)


#: the states of a trial that ran to its end or was pruned: each counts towards a study's trials
FINISHED = (TrialState.COMPLETE, TrialState.PRUNED)


def best_feasible(study: optuna.Study, k: int = 1) -> list[tuple[dict, float]]:
    """The ``k`` best feasible finished trials as (params, value), best first; [] if there is none."""
    ok = [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)) if violation(t) <= 0.0]
    ok.sort(key=lambda t: t.value)
    return [(t.params, t.value) for t in ok[:k]]


def violation(trial: optuna.trial.FrozenTrial) -> float:
    """The trial's constraint violation (<= 0: feasible); a trial without one counts as infeasible."""
    return trial.constraints.get("violation", 1.0)
