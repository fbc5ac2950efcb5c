"""Run folders on resume: a folder is done only when its completeness marker lists every file at the size
written; a half-written, truncated or emptied file is found and the run recomputed; stale temporary
folders of dead processes are removed."""

from __future__ import annotations

import pandas as pd
import pytest

from pipeline.sim.simulate import RunResult
from pipeline.study.runs import MARKER, TIMING, incomplete, is_complete, read_meta, write_run
from pipeline.study.sweep import _remove_stale_temporaries


def written(tmp_path, wall=1.25):
    result = RunResult(
        log=pd.DataFrame(),
        meta={"status": "ok", "reason": "", "wall_time_s": wall, "timing_s": {"physics": wall / 2}},
        strides=pd.DataFrame({"t_start": [0.0, 0.2], "t_end": [0.2, 0.4]}),
    )
    energy = pd.DataFrame({"t_start": [0.0, 0.2], "cot": [1.5, 1.6]})
    return write_run(result, tmp_path, "run", log="none", energy=energy)


def test_a_written_run_is_complete(tmp_path):
    path = written(tmp_path)
    assert is_complete(path) and (path / MARKER).is_file()
    assert incomplete(tmp_path / "other") == "not run"


def test_the_clocks_are_kept_apart_so_a_run_folder_is_the_same_bytes_every_time(tmp_path):
    a, b = written(tmp_path / "a", wall=1.25), written(tmp_path / "b", wall=7.5)
    files = sorted(p.name for p in a.iterdir())
    assert files == sorted(p.name for p in b.iterdir()) and TIMING in files
    for name in files:  # all but the clocks the same bytes whatever the wall time
        assert ((a / name).read_bytes() == (b / name).read_bytes()) == (name != TIMING), name
    assert "wall_time_s" not in (a / "meta.json").read_text() and TIMING not in (a / MARKER).read_text()
    # read back with the clocks; without them (a DVC checkout: .dvcignore leaves them out) still complete
    assert read_meta(b)["wall_time_s"] == 7.5 and read_meta(b)["timing_s"] == {"physics": 3.75}
    (b / TIMING).unlink()
    assert is_complete(b) and read_meta(b) == {"status": "ok", "reason": ""}
    from pipeline.study.params import ROOT

    assert TIMING in (ROOT / ".dvcignore").read_text().split()


def test_truncated_emptied_or_missing_files_are_found(tmp_path):
    path = written(tmp_path)
    (path / "energy.csv").write_text((path / "energy.csv").read_text()[:-5])  # half a file
    assert "energy.csv is" in incomplete(path)
    path = written(tmp_path)
    (path / "meta.json").write_text("")
    assert "meta.json is 0 bytes" in incomplete(path)
    path = written(tmp_path)
    (path / "strides.csv").unlink()
    assert incomplete(path) == "strides.csv missing"
    path = written(tmp_path)
    (path / MARKER).unlink()  # a folder of an older code, or a write that stopped before its marker
    assert incomplete(path) == f"no {MARKER}"
    (path / MARKER).write_text("{")
    assert incomplete(path) == f"{MARKER} unreadable"
    # an older version's marker (sizes, no SHA-256) cannot vouch for the content: the folder is run again
    (path / MARKER).write_text('{"files": {"meta.json": 10}}\n')
    assert incomplete(path) == f"{MARKER} holds no SHA-256 of its files (written by an older version)"


def test_stale_temporaries_are_removed(tmp_path):
    stale = tmp_path / ".tmp-run-999999999"
    stale.mkdir()
    (stale / "meta.json").write_text("{}")
    import subprocess
    import sys

    done = written(tmp_path)
    (tmp_path / ".running-run").write_text("999999999")  # a killed sweep's marker of a run finished since
    (tmp_path / ".running-gone").write_text("999999999")  # ... of a run no sweep runs again
    worker = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        (tmp_path / ".running-busy").write_text(str(worker.pid))  # a live worker's (another sweep's)
        (tmp_path / f".tmp-busy-{worker.pid}").mkdir()
        _remove_stale_temporaries(tmp_path)
        left = sorted(p.name for p in tmp_path.iterdir() if p.name.startswith("."))
        assert left == [".running-busy", f".tmp-busy-{worker.pid}"] and is_complete(done)
    finally:
        worker.kill()
        worker.wait()


@pytest.mark.integration
def test_a_multirun_names_the_bad_job_runs_the_others_and_resumes(tmp_path):
    import subprocess
    import sys

    from pipeline.study.params import ROOT

    cmd = [
        sys.executable,
        "-m",
        "pipeline.run",
        "-m",
        "speed=0.5,fast",
        "protocol.hold_time=0.2",
        "protocol.settle_strides=1",
        "protocol.record_strides=3",
        f"run.out_dir={tmp_path / 'runs'}",
        "run.save_log=false",
        f"hydra.sweep.dir={tmp_path / 'hydra'}",
    ]
    first = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert "configuration error in job 1 (speed=fast" in first.stderr and "speed must be a number" in first.stderr
    runs = list((tmp_path / "runs").iterdir())
    assert len(runs) == 1 and is_complete(runs[0])
    again = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert "already done" in again.stdout  # resumed: the finished job is read back, not simulated
