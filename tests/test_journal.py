"""The optimiser's journal shared by several processes (pipeline/optimise/search.py): two optimisers on one
study at once account for every trial; a killed process's trials are failed as stale and their points asked
again; a live trial elsewhere is left alone until its heartbeat stops; a record cut off by a killed write is
dropped, and a line that is not a record is one error naming the file and the line."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import optuna
import pytest
from optuna.trial import TrialState

from pipeline.optimise.search import Dimension, JournalError, SharedJournalStorage, minimise, open_study

ROOT = Path(__file__).resolve().parents[1]
SPACE = (Dimension("x", 0.0, 1.0, 0.01),)


def value(x: float) -> float:
    return (x - 0.3) ** 2


def evaluate(points):
    return [(value(p["x"]), -1.0) for p in points]


# a process running the toy study: its objective sleeps, so that two such processes overlap
WORKER = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from pipeline.optimise.search import Dimension, minimise, open_study
    path, trials, seed, sleep = Path(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
    def evaluate(points):
        print("evaluating", flush=True)
        time.sleep(sleep)
        return [((p["x"] - 0.3) ** 2, -1.0) for p in points]
    study = open_study(path, "toy", seed, heartbeat_s=0.2, grace_s=5.0)
    print("ready", flush=True)
    go = path.with_suffix(".go")  # a start barrier: processes started together run together
    while not go.exists() and len(sys.argv) > 5:
        time.sleep(0.05)
    minimise(study, (Dimension("x", 0.0, 1.0, 0.01),), evaluate, trials, batch=2)
    """
)


def _worker(path: Path, trials: int, seed: int, sleep: float, barrier: bool = False) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-c", WORKER, str(path), str(trials), str(seed), str(sleep), *(["wait"] if barrier else [])],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _states(path: Path) -> dict[TrialState, list]:
    study = open_study(path, "toy", 0)
    out: dict[TrialState, list] = {}
    for t in study.trials:
        out.setdefault(t.state, []).append(t)
    return out


def test_two_optimisers_on_one_journal_account_for_every_trial(tmp_path):
    path = tmp_path / "s.journal"
    # one study is one seed (the study's name carries it): both processes open it with the same one
    procs = [_worker(path, 12, 1, 0.3, barrier=True) for _ in range(2)]
    for p in procs:
        assert p.stdout.readline().strip() == "ready"
    path.with_suffix(".go").touch()
    for p in procs:
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
    states = _states(path)
    assert set(states) == {TrialState.COMPLETE}  # nothing left under way, nothing failed
    done = states[TrialState.COMPLETE]
    # both stop at the study's 12 trials (a batch may be asked by both at once: at most one batch over)
    assert 12 <= len(done) <= 14
    assert all(t.value == pytest.approx(value(t.params["x"])) for t in done)  # each value its own point's
    owners = {t.system_attrs["owner"] for t in done}
    assert len(owners) == 2  # both processes ran trials
    # each point once, though both samplers began from one seed: the start point given once, the samplers
    # seeded apart once they saw each other
    points = [t.params["x"] for t in done]
    assert len(set(points)) >= len(points) - 2  # at most the first batch, asked by both at one moment


def test_a_killed_optimisers_trials_are_asked_again(tmp_path):
    path = tmp_path / "s.journal"
    proc = _worker(path, 6, 1, 30.0)  # killed in its first evaluation
    assert [proc.stdout.readline().strip() for _ in range(2)] == ["ready", "evaluating"]
    proc.kill()
    proc.wait()
    running = _states(path)[TrialState.RUNNING]
    points = sorted(t.params["x"] for t in running)
    assert len(running) == 2
    study = open_study(path, "toy", 1)
    minimise(study, SPACE, evaluate, trials=6, batch=2)
    states = _states(path)
    assert TrialState.RUNNING not in states and len(states[TrialState.FAIL]) == 2
    complete = states[TrialState.COMPLETE]
    assert len(complete) == 6
    # the killed trials' points were the first ones run again
    assert sorted(t.params["x"] for t in complete[:2]) == points


def _trial_of_another_host(path: Path, heartbeat_age: float) -> int:
    storage = SharedJournalStorage(path)
    study = optuna.create_study(study_name="toy", storage=storage)
    trial = study.ask({"x": optuna.distributions.FloatDistribution(0.0, 1.0, step=0.01)})
    storage.set_trial_system_attr(trial._trial_id, "owner", "another-host:12:abcd1234")
    storage.set_trial_system_attr(trial._trial_id, "heartbeat", time.time() - heartbeat_age)
    return trial.number


@pytest.mark.filterwarnings("ignore:Heartbeat of storage")
def test_a_live_trial_of_another_host_is_waited_for_and_a_silent_one_failed(tmp_path):
    live, silent = tmp_path / "live.journal", tmp_path / "silent.journal"
    _trial_of_another_host(live, heartbeat_age=0.0)
    _trial_of_another_host(silent, heartbeat_age=100.0)
    storage = SharedJournalStorage(live, grace_s=60.0)
    study = optuna.load_study(study_name="toy", storage=storage)
    assert storage._get_stale_trial_ids(study._study_id) == []
    # two trials wanted, one under way elsewhere: this process runs one and then waits for the other
    storage.heartbeat_s = 0.05
    import threading

    threading.Timer(0.5, lambda: study.tell(0, 0.5)).start()  # the other host finishes its trial
    minimise(study, SPACE, evaluate, trials=2, batch=2)
    assert [t.state for t in study.trials] == [TrialState.COMPLETE, TrialState.COMPLETE]
    study = open_study(silent, "toy", 0, grace_s=60.0)
    minimise(study, SPACE, evaluate, trials=2, batch=2)
    assert [t.state for t in study.trials][0] == TrialState.FAIL
    assert len(study.get_trials(states=(TrialState.COMPLETE,))) == 2


def test_a_record_cut_off_by_a_killed_write_is_dropped(tmp_path, capsys):
    path = tmp_path / "s.journal"
    minimise(open_study(path, "toy", 1), SPACE, evaluate, trials=4, batch=2)
    whole = path.read_bytes()
    path.write_bytes(whole + b'{"op_code": 5, "worker_id": "x", "trial_id": 3, "sta')
    study = open_study(path, "toy", 1)
    assert "a record cut off by a killed write dropped" in capsys.readouterr().out
    assert path.read_bytes() == whole and len(study.trials) == 4
    minimise(study, SPACE, evaluate, trials=6, batch=2)  # and the study goes on
    assert len(open_study(path, "toy", 1).get_trials(states=(TrialState.COMPLETE,))) == 6


def test_a_cut_off_record_is_dropped_before_the_next_append(tmp_path, capsys):
    # a process killed mid-write while another goes on: the next append must not be glued onto the fragment
    path = tmp_path / "s.journal"
    study = open_study(path, "toy", 1)
    minimise(study, SPACE, evaluate, trials=2, batch=2)
    whole = path.read_bytes()
    with open(path, "ab") as f:
        f.write(b'{"op_code": 5, "worker_id": "x", "tri')
    minimise(study, SPACE, evaluate, trials=4, batch=2)  # the live process appends on
    assert "a record cut off by a killed write dropped" in capsys.readouterr().out
    assert path.read_bytes().startswith(whole) and b'"tri{' not in path.read_bytes()
    assert len(open_study(path, "toy", 1).get_trials(states=(TrialState.COMPLETE,))) == 4


def test_the_heartbeat_must_fit_the_grace_period(tmp_path):
    with pytest.raises(ValueError, match="must be under half the grace period"):
        SharedJournalStorage(tmp_path / "s.journal", heartbeat_s=40.0, grace_s=60.0)


@pytest.mark.parametrize(
    "garbage, reason", [(b"not json at all\n", "not a journal record"), (b'{"no": "op"}\n', "no op_code")]
)
def test_a_line_that_is_not_a_record_names_the_file_and_the_line(tmp_path, garbage, reason):
    path = tmp_path / "s.journal"
    minimise(open_study(path, "toy", 1), SPACE, evaluate, trials=2, batch=2)
    lines = path.read_bytes().splitlines(keepends=True)
    path.write_bytes(b"".join(lines[:2]) + garbage + b"".join(lines[2:]))
    with pytest.raises(JournalError) as err:
        open_study(path, "toy", 1)
    message = str(err.value)
    assert message.startswith(f"journal {path} line 3: ") and reason in message and "\n" not in message
    assert json.loads(lines[0])  # the file was not touched
    assert path.read_bytes().count(garbage) == 1


def test_the_optimiser_command_names_a_broken_journal_in_one_line(tmp_path):
    journal = tmp_path / "studies.journal"
    journal.write_bytes(b'{"op_code": 0}\ngarbage\n')
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline.optimise.gaits", "--speed", "1.0", "--trials", "2", "--out", str(tmp_path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 3, proc.stderr
    assert proc.stderr.strip().splitlines() == [
        f"machine error: journal {journal} line 2: not a journal record (Expecting value: line 1 column 1 (char 0))"
    ]
